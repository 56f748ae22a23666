//! Raw bindgen bindings to Debian's Open Dynamics Engine (docs/batting-scene.md §3). No logic lives here: the safe
//! wrapper in [`crate::physics::sim`] is the only code that calls into these functions.
#![allow(
    non_upper_case_globals,
    non_camel_case_types,
    non_snake_case,
    dead_code,
    clippy::all,
    unsafe_code,
    missing_docs
)]

include!(concat!(env!("OUT_DIR"), "/ode_bindings.rs"));

unsafe extern "C" {
    /// Installs ODE's error, debug and message handlers of `ode-wrapper/handlers.c`, which format
    /// each message and pass it to `activepi_ode_report` (in [`crate::physics::sim`]).
    pub fn activepi_install_ode_handlers();
}
