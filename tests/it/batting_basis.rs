//! The batting basis as a configuration table: the default is the paper's 110 functions, and a
//! variant has the dimension its grid implies.

use std::f64::consts::{FRAC_PI_4, PI};

use activepi::environments::batting::BattingState;
use activepi::experiments::batting::basis::{BasisConfig, Width};
use activepi::learning::basis::{Basis, GaussianBasis};

fn features(basis: &GaussianBasis, s: [f64; 4], a: usize) -> Vec<f64> {
    let mut phi = vec![0.0; Basis::<BattingState>::len(basis)];
    basis.features(&BattingState(s), a, &mut phi);
    phi
}

#[test]
fn the_default_basis_is_the_papers_110_functions() {
    let basis = BasisConfig::default().basis().unwrap();
    assert_eq!(basis.num_centres(), 54);
    assert_eq!(Basis::<BattingState>::len(&basis), 110);
    assert_eq!(BasisConfig::default().functions(), 110);
    // The paper's centres written out (last coordinate fastest) with σ = 3π/2; the grid basis
    // multiplies per-axis factors, so the two agree to rounding.
    let mut centres = Vec::new();
    for a in [-FRAC_PI_4, 0.0] {
        for b in [-PI, 0.0, PI] {
            for c in [-FRAC_PI_4, 0.0, FRAC_PI_4] {
                for d in [-PI, 0.0, PI] {
                    centres.push(vec![a, b, c, d]);
                }
            }
        }
    }
    let explicit = GaussianBasis::new(centres, 1.5 * PI, 2).unwrap();
    for s in [[0.0; 4], [0.7, -2.0, 0.3, 5.0], [FRAC_PI_4, 10.0, -0.9, -28.0]] {
        for a in 0..2 {
            let (x, y) = (features(&basis, s, a), features(&explicit, s, a));
            for (p, q) in x.iter().zip(&y) {
                assert!((p - q).abs() <= 1e-13 * q.abs().max(1e-300), "{p} vs {q}");
            }
        }
    }
    let phi = features(&basis, [0.0; 4], 0);
    assert_eq!(phi[80], 1.0, "centre 40 is (0, 0, 0, 0)");
    assert_eq!(phi[108], 1.0);
    assert!(phi.iter().skip(1).step_by(2).all(|&x| x == 0.0), "action a2's features are zero");
}

#[test]
fn a_variant_basis_has_the_dimension_its_grid_implies() {
    let cfg = BasisConfig {
        sigma: Width::PerDimension(vec![0.2, 3.0, 0.3, 8.0]),
        grid: vec![vec![0.0, 0.4, 0.8], vec![-6.0, 0.0], vec![-0.8, 0.0, 0.8], vec![-25.0, -10.0, 0.0, 10.0]],
    };
    cfg.validate().unwrap();
    let basis = cfg.basis().unwrap();
    assert_eq!(basis.num_centres(), 3 * 2 * 3 * 4);
    assert_eq!(Basis::<BattingState>::len(&basis), (72 + 1) * 2);
    assert_eq!(cfg.functions(), 146);
    // Per-coordinate widths: the Gaussian at centre (0, -6, -0.8, -25) of a state one σ_d away
    // along each coordinate is exp(-4/2).
    let phi = features(&basis, [0.2, -3.0, -0.5, -17.0], 0);
    assert!((phi[0] - (-2.0f64).exp()).abs() < 1e-12, "{}", phi[0]);
}

#[test]
fn a_common_width_given_per_dimension_gives_the_same_basis_bit_for_bit() {
    let common = BasisConfig::default().basis().unwrap();
    let per = BasisConfig { sigma: Width::PerDimension(vec![1.5 * PI; 4]), ..BasisConfig::default() }.basis().unwrap();
    let s = [0.61, -3.3, 0.2, 7.9];
    assert_eq!(features(&common, s, 1), features(&per, s, 1));
}

#[test]
fn invalid_basis_tables_name_their_key() {
    let cases = [
        (BasisConfig { sigma: Width::Common(0.0), ..BasisConfig::default() }, "basis.sigma"),
        (BasisConfig { sigma: Width::PerDimension(vec![1.0, 2.0]), ..BasisConfig::default() }, "basis.sigma"),
        (
            BasisConfig { sigma: Width::PerDimension(vec![1.0, 2.0, f64::NAN, 1.0]), ..BasisConfig::default() },
            "basis.sigma",
        ),
        (BasisConfig { grid: vec![vec![0.0]; 3], ..BasisConfig::default() }, "basis.grid"),
        (BasisConfig { grid: vec![vec![0.0], vec![], vec![0.0], vec![0.0]], ..BasisConfig::default() }, "basis.grid.2"),
        (BasisConfig { grid: vec![(0..9).map(f64::from).collect(); 4], ..BasisConfig::default() }, "basis.grid"),
    ];
    for (cfg, key) in cases {
        let e = cfg.validate().expect_err("invalid");
        assert_eq!(e.param, key, "{e}");
    }
}
