//! The batting basis as a configuration table (docs/batting-scene.md §3): Gaussian widths and the
//! centre grid per state dimension. The default is the paper's 110 functions; every other table
//! is given as a `[basis]` table in `config.toml` (`studies/batting/` holds the study's).

use std::f64::consts::{FRAC_PI_4, PI};

use serde::{Deserialize, Serialize};

use crate::environments::batting::NUM_ACTIONS;
use crate::experiments::config::checked::{invalid, InvalidParameter};
use crate::learning::basis::GaussianBasis;

/// The number of state coordinates (φ1, φ̇1, φ2, φ̇2).
const STATE_DIM: usize = 4;

/// At most this many Gaussian centres (a larger grid makes every fit a huge linear system).
pub const MAX_CENTRES: usize = 4096;

/// Gaussian width σ: one for every coordinate, or one per coordinate (φ1, φ̇1, φ2, φ̇2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Width {
    /// One σ for all four coordinates (the paper's 3π/2).
    Common(f64),
    /// σ_d per coordinate.
    PerDimension(Vec<f64>),
}

impl Width {
    fn values(&self) -> Vec<f64> {
        match self {
            Width::Common(s) => vec![*s],
            Width::PerDimension(v) => v.clone(),
        }
    }
}

/// The basis table `[basis]`: `sigma` and `grid` (the centre values per coordinate, last
/// coordinate varying fastest). Features: one Gaussian per centre and action, plus one constant
/// per action.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BasisConfig {
    /// σ, one value or one per coordinate.
    pub sigma: Width,
    /// The centre values along φ1, φ̇1, φ2 and φ̇2.
    pub grid: Vec<Vec<f64>>,
}

impl Default for BasisConfig {
    /// The paper's basis: centres on {−π/4, 0} × {−π, 0, π} × {−π/4, 0, π/4} × {−π, 0, π},
    /// σ = 3π/2: 54 Gaussians × 2 actions + 2 constants = 110 functions.
    fn default() -> Self {
        Self {
            sigma: Width::Common(1.5 * PI),
            grid: vec![vec![-FRAC_PI_4, 0.0], vec![-PI, 0.0, PI], vec![-FRAC_PI_4, 0.0, FRAC_PI_4], vec![-PI, 0.0, PI]],
        }
    }
}

impl BasisConfig {
    /// Checks the table: four non-empty axes of finite values, at most [`MAX_CENTRES`] centres,
    /// and one or four finite widths > 0.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        if self.grid.len() != STATE_DIM {
            return Err(invalid("basis.grid", format!("{} axes", self.grid.len()), "exactly 4 axes (φ1, φ̇1, φ2, φ̇2)"));
        }
        for (d, axis) in self.grid.iter().enumerate() {
            let key = format!("basis.grid.{}", d + 1);
            if axis.is_empty() {
                return Err(invalid(&key, "[]", "at least one finite centre value"));
            }
            if let Some(x) = axis.iter().find(|x| !x.is_finite()) {
                return Err(invalid(&key, x, "finite centre values"));
            }
        }
        let centres: usize = self.grid.iter().map(Vec::len).product();
        if centres > MAX_CENTRES {
            return Err(invalid("basis.grid", format!("{centres} centres"), &format!("at most {MAX_CENTRES} centres")));
        }
        let widths = self.sigma.values();
        if widths.len() != 1 && widths.len() != STATE_DIM {
            return Err(invalid(
                "basis.sigma",
                format!("{} values", widths.len()),
                "one number, or 4 (one per coordinate)",
            ));
        }
        if let Some(s) = widths.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
            return Err(invalid("basis.sigma", s, "finite numbers > 0"));
        }
        Ok(())
    }

    /// The basis this table describes, after [`BasisConfig::validate`].
    pub fn basis(&self) -> Result<GaussianBasis, InvalidParameter> {
        self.validate()?;
        GaussianBasis::grid_with_widths(&self.grid, &self.sigma.values(), NUM_ACTIONS)
            .map_err(|e| invalid("basis.grid", e, "a grid of finite centres on the 4 state coordinates"))
    }

    /// B, the number of basis functions: (centres + 1) × |A|.
    pub fn functions(&self) -> usize {
        (self.grid.iter().map(Vec::len).product::<usize>() + 1) * NUM_ACTIONS
    }
}
