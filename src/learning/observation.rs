//! Observations of an environment written outside this crate (a Gymnasium environment through
//! the Python package, docs/python.md §7.5): real vectors, checked, divided coordinate-wise by the
//! basis widths σ_d (so a Gaussian of per-coordinate widths is one of width 1 on the scaled
//! vector), and keyed by their exact bit pattern (docs/method.md §1.3: ψ̂ pools exactly equal
//! states).

use std::collections::HashMap;

use thiserror::Error;

use crate::learning::basis::{BasisError, GaussianBasis};
use crate::learning::environment::{State, Step};

/// One observation, scaled, with the key of its exact values.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    scaled: Vec<f64>,
    key: u64,
}

impl State for Observation {
    type Key = u64;
    fn key(&self) -> u64 {
        self.key
    }
}

impl AsRef<[f64]> for Observation {
    fn as_ref(&self) -> &[f64] {
        &self.scaled
    }
}

/// Why an observation is refused (the message follows the call that gave it: `env.step(1) …`).
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ObservationError {
    /// Not as many values as the basis has coordinates.
    #[error("returned an observation of {got} values; the basis centres have {expected}")]
    Dimension {
        /// Values given.
        got: usize,
        /// Coordinates of the basis.
        expected: usize,
    },
    /// A NaN or an infinity.
    #[error("returned a non-finite observation: coordinate {index} is {value} (obs = {values:?})")]
    NonFinite {
        /// The first such coordinate.
        index: usize,
        /// Its value.
        value: f64,
        /// The whole observation.
        values: Vec<f64>,
    },
    /// A reward that is NaN or infinite.
    #[error("returned a non-finite reward {0}")]
    Reward(f64),
    /// An episode truncated before the learner's N steps.
    #[error("truncated the episode before steps = {steps}; give steps <= the environment's time limit")]
    Truncated {
        /// N.
        steps: usize,
    },
}

/// The observations of one environment: the widths they are scaled by, and the keys given so far
/// (equal values, equal key).
#[derive(Clone, Debug)]
pub struct Observations {
    widths: Vec<f64>,
    keys: HashMap<Vec<u64>, u64>,
}

impl Observations {
    /// Observations scaled by `widths` (one per coordinate, as [`scaled_basis`] checked them).
    pub fn new(widths: Vec<f64>) -> Self {
        Self { widths, keys: HashMap::new() }
    }

    /// `values` as an observation: checked (the basis's dimension, finite), scaled and keyed.
    pub fn observe(&mut self, values: &[f64]) -> Result<Observation, ObservationError> {
        let scaled = self.scaled(values)?;
        let next = self.keys.len() as u64;
        let key = *self.keys.entry(values.iter().map(|x| x.to_bits()).collect()).or_insert(next);
        Ok(Observation { scaled, key })
    }

    /// `values` checked (the basis's dimension, finite) and divided by the widths.
    fn scaled(&self, values: &[f64]) -> Result<Vec<f64>, ObservationError> {
        if values.len() != self.widths.len() {
            return Err(ObservationError::Dimension { got: values.len(), expected: self.widths.len() });
        }
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(ObservationError::NonFinite { index, value, values: values.to_vec() });
        }
        Ok(values.iter().zip(&self.widths).map(|(x, w)| x / w).collect())
    }

    /// `values` as a state to evaluate a policy at: checked and scaled as
    /// [`Observations::observe`], keyed apart from every observation (it is never pooled).
    pub fn evaluate(&self, values: &[f64]) -> Result<Observation, ObservationError> {
        Ok(Observation { scaled: self.scaled(values)?, key: u64::MAX })
    }

    /// Step `step` (1-based) of an episode of `steps`, as a Gymnasium environment reports it:
    /// the observation `values` (as [`Observations::observe`]), a finite `reward`, and no
    /// truncation before the last step (the learner would then see a shorter episode than N).
    pub fn step(
        &mut self,
        values: &[f64],
        reward: f64,
        (terminated, truncated): (bool, bool),
        (step, steps): (usize, usize),
    ) -> Result<Step<Observation>, ObservationError> {
        let state = self.observe(values)?;
        if !reward.is_finite() {
            return Err(ObservationError::Reward(reward));
        }
        if truncated && !terminated && step < steps {
            return Err(ObservationError::Truncated { steps });
        }
        Ok(Step { state, reward, terminated })
    }

    /// The state an environment returns in place of one it could not observe: never looked at
    /// when the caller discards the run (it keys apart from every observation).
    pub fn placeholder(&self) -> Observation {
        Observation { scaled: vec![0.0; self.widths.len()], key: u64::MAX }
    }
}

/// The Gaussian basis `exp(−Σ_d (s_d − c_d)²/(2σ_d²))` of `centres` with per-coordinate `widths`
/// and |A| = `num_actions`, as a basis of width 1 on the [`Observations`] these widths scale.
/// Refuses no widths, a width that is not finite and > 0, and a centre of another dimension.
pub fn scaled_basis(centres: &[Vec<f64>], widths: &[f64], num_actions: usize) -> Result<GaussianBasis, BasisError> {
    if let Some((index, &value)) = widths.iter().enumerate().find(|(_, w)| !(w.is_finite() && **w > 0.0)) {
        return Err(BasisError::Width { index, value });
    }
    if let Some((index, c)) = centres.iter().enumerate().find(|(_, c)| c.len() != widths.len()) {
        return Err(BasisError::Dimension { index, got: c.len(), expected: widths.len() });
    }
    let scaled = centres.iter().map(|c| c.iter().zip(widths).map(|(x, w)| x / w).collect()).collect();
    GaussianBasis::new(scaled, 1.0, num_actions)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::basis::Basis;

    #[test]
    fn equal_values_share_a_key_and_are_scaled_by_the_widths() {
        let mut obs = Observations::new(vec![2.0, 0.5]);
        let a = obs.observe(&[1.0, 1.0]).unwrap();
        let b = obs.observe(&[1.0, 2.0]).unwrap();
        assert_eq!(a.as_ref(), &[0.5, 2.0]);
        assert_ne!(a.key(), b.key());
        assert_eq!(obs.observe(&[1.0, 1.0]).unwrap().key(), a.key());
        assert_ne!(obs.placeholder().key(), a.key());
    }

    #[test]
    fn a_bad_observation_is_refused_with_its_place() {
        let mut obs = Observations::new(vec![1.0, 1.0]);
        assert_eq!(obs.observe(&[1.0]), Err(ObservationError::Dimension { got: 1, expected: 2 }));
        let e = obs.observe(&[0.0, f64::NAN]).unwrap_err().to_string();
        assert!(e.contains("coordinate 1 is NaN"), "{e}");
        assert_eq!(
            obs.step(&[0.0, 0.0], f64::INFINITY, (false, false), (1, 5)),
            Err(ObservationError::Reward(f64::INFINITY))
        );
        assert_eq!(obs.step(&[0.0, 0.0], 1.0, (false, true), (4, 5)), Err(ObservationError::Truncated { steps: 5 }));
        // Truncated at the last step, or terminated as well: the episode is whole.
        assert!(obs.step(&[0.0, 0.0], 1.0, (false, true), (5, 5)).is_ok());
        assert!(obs.step(&[0.0, 0.0], 1.0, (true, true), (2, 5)).unwrap().terminated);
    }

    #[test]
    fn the_scaled_basis_is_the_per_coordinate_gaussian() {
        let basis = scaled_basis(&[vec![1.0, 0.0]], &[2.0, 0.5], 1).unwrap();
        let s = Observations::new(vec![2.0, 0.5]).observe(&[3.0, 0.5]).unwrap();
        let mut phi = vec![0.0; Basis::<Observation>::len(&basis)];
        basis.features(&s, 0, &mut phi);
        let exact = (-(2.0f64 * 2.0) / (2.0 * 4.0) - 0.25 / (2.0 * 0.25)).exp();
        assert!((phi[0] - exact).abs() < 1e-15, "{} vs {exact}", phi[0]);
        assert!(matches!(scaled_basis(&[vec![0.0]], &[0.0], 1), Err(BasisError::Width { index: 0, .. })));
        assert!(matches!(scaled_basis(&[vec![0.0, 1.0]], &[1.0], 1), Err(BasisError::Dimension { index: 0, .. })));
        assert!(scaled_basis(&[vec![0.0]], &[], 1).is_err());
    }
}
