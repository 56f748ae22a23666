//! The linked ODE is the double-precision build (docs/batting-scene.md §3; Debian's libode-dev is built with dDOUBLE).

use activepi::physics::sim::{reports_double_precision, CONTACT_MODE, REAL_BYTES};

#[test]
fn dreal_is_an_f64() {
    assert_eq!(REAL_BYTES, 8);
}

#[test]
fn the_library_reports_double_precision() {
    assert!(reports_double_precision());
}

#[test]
fn the_contact_mode_is_bounce_soft_cfm_approx1() {
    assert_eq!(CONTACT_MODE, 0x7014);
}
