//! Bases built from the task (docs/bases.md): state features on coordinates normalised to
//! [0, 1] by the observation space's bounds or by sampled states, one block of them per action.
//!
//! A [`TaskBasis`] is `φ(s, a) = e_a ⊗ f(s)`: block a (features `F·a … F·a + F − 1`) holds the
//! state features f(s) for action a, zeros elsewhere, and f ends with the constant feature 1
//! where the features ask for it. The state features are one of
//! - a Gaussian RBF grid ([`FeatureKind::Rbf`]): `n` centres per axis spread over [0, 1], width
//!   the grid's spacing;
//! - a Fourier basis of order k ([`FeatureKind::Fourier`]): `cos(π c·x)` for every integer vector
//!   c ∈ {0, …, k}^d (c = 0 is the constant);
//! - tile coding ([`FeatureKind::Tiles`]): `tilings` grids of `tiles` tiles per axis, each shifted
//!   by a different fraction of a tile, one indicator per tile.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::basis::{check_coordinates, Basis};
use super::error::Fault;

/// The largest number of state features one block may hold.
pub const MAX_FEATURES: usize = 100_000;

/// Invalid parameters of a task basis.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum FeatureError {
    /// A bound that is not finite, or an upper bound not above the lower.
    #[error("invalid bounds for coordinate {index}: [{lo}, {hi}] (allowed: finite with lo < hi)")]
    Bounds {
        /// The coordinate (0-based).
        index: usize,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
    /// Bounds of no coordinate, or lower and upper bounds of different lengths.
    #[error("invalid bounds: {lo} lower and {hi} upper bounds (allowed: the same number, at least 1)")]
    Dimension {
        /// Lower bounds given.
        lo: usize,
        /// Upper bounds given.
        hi: usize,
    },
    /// A parameter of the features out of its range.
    #[error("invalid value for `basis.{param}`: {value} (allowed: {allowed})")]
    Parameter {
        /// The parameter.
        param: &'static str,
        /// Its value.
        value: String,
        /// Its range.
        allowed: String,
    },
    /// No sampled state to take the bounds from.
    #[error("no sampled states to take the basis bounds from (allowed: at least 2 distinct states)")]
    NoSamples,
    /// No action.
    #[error("invalid value for `num_actions`: 0 (allowed: an integer >= 1)")]
    NoActions,
}

/// The affine map of each coordinate onto [0, 1]: `x ↦ (x − lo) / (hi − lo)`, clamped to [0, 1]
/// (a state beyond the bounds is evaluated as at the nearest bound).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normaliser {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Normaliser {
    /// The map of `lo` and `hi` (one each per coordinate, finite, lo < hi).
    pub fn new(lo: Vec<f64>, hi: Vec<f64>) -> Result<Self, FeatureError> {
        if lo.is_empty() || lo.len() != hi.len() {
            return Err(FeatureError::Dimension { lo: lo.len(), hi: hi.len() });
        }
        for (index, (&l, &h)) in lo.iter().zip(&hi).enumerate() {
            if !(l.is_finite() && h.is_finite() && l < h && (h - l).is_finite()) {
                return Err(FeatureError::Bounds { index, lo: l, hi: h });
            }
        }
        Ok(Self { lo, hi })
    }

    /// The bounds of sampled `states`: per coordinate the range of the samples from their
    /// `q`-quantile to their `(1 − q)`-quantile (q in [0, 0.5)), widened by 1 % on each side. A
    /// coordinate the samples never vary is given the range ±1 around its value.
    pub fn from_samples(states: &[&[f64]], q: f64) -> Result<Self, FeatureError> {
        if !(0.0..0.5).contains(&q) {
            return Err(FeatureError::Parameter {
                param: "quantile",
                value: format!("{q:?}"),
                allowed: "a number in [0, 0.5)".into(),
            });
        }
        let dim = states.first().map_or(0, |s| s.len());
        if states.len() < 2 || dim == 0 {
            return Err(FeatureError::NoSamples);
        }
        let (mut lo, mut hi) = (Vec::with_capacity(dim), Vec::with_capacity(dim));
        for d in 0..dim {
            let mut values: Vec<f64> =
                states.iter().filter_map(|s| s.get(d).copied()).filter(|x| x.is_finite()).collect();
            if values.is_empty() {
                return Err(FeatureError::NoSamples);
            }
            values.sort_by(f64::total_cmp);
            let at = |p: f64| values[((values.len() - 1) as f64 * p).round() as usize];
            let (l, h) = (at(q), at(1.0 - q));
            let margin = 0.01 * (h - l);
            if h - l > 0.0 {
                lo.push(l - margin);
                hi.push(h + margin);
            } else {
                lo.push(l - 1.0);
                hi.push(h + 1.0);
            }
        }
        Self::new(lo, hi)
    }

    /// d, the number of coordinates.
    pub fn dim(&self) -> usize {
        self.lo.len()
    }

    /// The lower bounds.
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }

    /// The upper bounds.
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }

    /// `s` mapped onto [0, 1]^d, written into `x`.
    pub fn map(&self, s: &[f64], x: &mut [f64]) {
        for (((xi, &si), &l), &h) in x.iter_mut().zip(s).zip(&self.lo).zip(&self.hi) {
            *xi = ((si - l) / (h - l)).clamp(0.0, 1.0);
        }
    }
}

/// Which state features a [`TaskBasis`] holds (docs/bases.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum FeatureKind {
    /// Gaussians on a grid of `per_axis` centres per coordinate over [0, 1], of width the
    /// spacing `1 / (per_axis − 1)` (1 for a single centre), plus the constant.
    Rbf {
        /// Centres per axis (≥ 1).
        per_axis: usize,
    },
    /// `cos(π c·x)` for every c ∈ {0, …, order}^d; c = 0 is the constant.
    Fourier {
        /// The order k (≥ 1).
        order: usize,
    },
    /// `tilings` shifted grids of `tiles` tiles per coordinate (one more per axis to cover the
    /// shift), one indicator per tile, plus the constant.
    Tiles {
        /// The number of tilings (≥ 1).
        tilings: usize,
        /// Tiles per axis of each tiling (≥ 1).
        tiles: usize,
    },
}

impl FeatureKind {
    /// F, the number of state features for `dim` coordinates (`None` when it exceeds
    /// [`MAX_FEATURES`]).
    pub fn len(&self, dim: usize) -> Option<usize> {
        let pow = |base: usize| u32::try_from(dim).ok().and_then(|d| base.checked_pow(d));
        let n = match *self {
            FeatureKind::Rbf { per_axis } => pow(per_axis)?.checked_add(1)?,
            FeatureKind::Fourier { order } => pow(order.checked_add(1)?)?,
            FeatureKind::Tiles { tilings, tiles } => {
                pow(tiles.checked_add(1)?)?.checked_mul(tilings)?.checked_add(1)?
            }
        };
        (n <= MAX_FEATURES).then_some(n)
    }

    fn check(&self, dim: usize) -> Result<(), FeatureError> {
        let bad = |param: &'static str, value: usize, allowed: &str| FeatureError::Parameter {
            param,
            value: value.to_string(),
            allowed: allowed.to_string(),
        };
        match *self {
            FeatureKind::Rbf { per_axis: 0 } => return Err(bad("per_axis", 0, "an integer >= 1")),
            FeatureKind::Fourier { order: 0 } => return Err(bad("order", 0, "an integer >= 1")),
            FeatureKind::Tiles { tilings: 0, .. } => return Err(bad("tilings", 0, "an integer >= 1")),
            FeatureKind::Tiles { tiles: 0, .. } => return Err(bad("tiles", 0, "an integer >= 1")),
            _ => {}
        }
        if self.len(dim).is_none() {
            return Err(FeatureError::Parameter {
                param: "kind",
                value: format!("{self:?} on {dim} coordinates"),
                allowed: format!("at most {MAX_FEATURES} features per action"),
            });
        }
        Ok(())
    }
}

/// `φ(s, a) = e_a ⊗ f(s)` for state features f built on normalised coordinates (module docs).
///
/// ```
/// use activepi::learning::basis::Basis;
/// use activepi::learning::features::{FeatureKind, Normaliser, TaskBasis};
/// let norm = Normaliser::new(vec![-1.0, 0.0], vec![1.0, 10.0]).unwrap();
/// // A Fourier basis of order 2 on 2 coordinates: 3² = 9 features per action, 2 actions.
/// let basis = TaskBasis::new(FeatureKind::Fourier { order: 2 }, norm, 2).unwrap();
/// assert_eq!(Basis::<Vec<f64>>::len(&basis), 18);
/// let mut phi = vec![0.0; 18];
/// basis.features(&vec![0.0, 5.0], 1, &mut phi);
/// // Block 1 holds f(s); its first feature is c = (0, 0), the constant; block 0 is zero.
/// assert_eq!((phi[9], phi[..9].iter().all(|&x| x == 0.0)), (1.0, true));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TaskBasis {
    kind: FeatureKind,
    norm: Normaliser,
    num_actions: usize,
    features: usize,
}

impl TaskBasis {
    /// The basis of `kind` on the coordinates `norm` maps, for `num_actions` actions; refuses a
    /// kind with a zero count, more than [`MAX_FEATURES`] features per action, and no action.
    pub fn new(kind: FeatureKind, norm: Normaliser, num_actions: usize) -> Result<Self, FeatureError> {
        if num_actions == 0 {
            return Err(FeatureError::NoActions);
        }
        kind.check(norm.dim())?;
        let features = kind.len(norm.dim()).expect("checked above");
        Ok(Self { kind, norm, num_actions, features })
    }

    /// The features' kind.
    pub fn kind(&self) -> FeatureKind {
        self.kind
    }

    /// The normalisation of the coordinates.
    pub fn normaliser(&self) -> &Normaliser {
        &self.norm
    }

    /// F, the state features per action block.
    pub fn features_per_action(&self) -> usize {
        self.features
    }

    /// f(s), the F state features of `s`, written into `f`.
    pub fn state_features(&self, s: &[f64], f: &mut [f64]) {
        let d = self.norm.dim();
        let mut x = [0.0; 64];
        let mut heap = Vec::new();
        let x: &mut [f64] = if d <= x.len() {
            &mut x[..d]
        } else {
            heap.resize(d, 0.0);
            &mut heap
        };
        self.norm.map(s, x);
        match self.kind {
            FeatureKind::Rbf { per_axis } => {
                let spacing = if per_axis > 1 { 1.0 / (per_axis - 1) as f64 } else { 1.0 };
                let inv = 1.0 / (2.0 * spacing * spacing);
                let last = f.len() - 1;
                for (i, fi) in f[..last].iter_mut().enumerate() {
                    let (mut rest, mut d2) = (i, 0.0);
                    // The last coordinate varies fastest.
                    for xj in x.iter().rev() {
                        let c = if per_axis > 1 { (rest % per_axis) as f64 * spacing } else { 0.5 };
                        rest /= per_axis;
                        d2 += (xj - c) * (xj - c);
                    }
                    *fi = (-d2 * inv).exp();
                }
                f[last] = 1.0;
            }
            FeatureKind::Fourier { order } => {
                let base = order + 1;
                for (i, fi) in f.iter_mut().enumerate() {
                    let (mut rest, mut dot) = (i, 0.0);
                    for xj in x.iter().rev() {
                        dot += (rest % base) as f64 * xj;
                        rest /= base;
                    }
                    *fi = (std::f64::consts::PI * dot).cos();
                }
            }
            FeatureKind::Tiles { tilings, tiles } => {
                f.fill(0.0);
                let per_tiling = (tiles + 1).pow(d as u32);
                for t in 0..tilings {
                    // Tiling t is shifted by t / tilings of a tile along every axis.
                    let shift = t as f64 / tilings as f64;
                    let mut index = 0;
                    for xj in x.iter() {
                        let cell = ((xj * tiles as f64 + shift).floor() as usize).min(tiles);
                        index = index * (tiles + 1) + cell;
                    }
                    f[t * per_tiling + index] = 1.0;
                }
                f[tilings * per_tiling] = 1.0;
            }
        }
    }

    fn with_state_features<T>(&self, s: &[f64], g: impl FnOnce(&[f64]) -> T) -> T {
        const ON_STACK: usize = 512;
        if self.features <= ON_STACK {
            let mut f = [0.0; ON_STACK];
            self.state_features(s, &mut f[..self.features]);
            g(&f[..self.features])
        } else {
            let mut f = vec![0.0; self.features];
            self.state_features(s, &mut f);
            g(&f)
        }
    }
}

impl<S: AsRef<[f64]>> Basis<S> for TaskBasis {
    fn len(&self) -> usize {
        self.num_actions * self.features
    }
    fn num_actions(&self) -> usize {
        self.num_actions
    }
    fn check_state(&self, s: &S) -> Result<(), Fault> {
        check_coordinates(s.as_ref(), self.norm.dim())
    }
    fn state_dim(&self) -> Option<usize> {
        Some(self.norm.dim())
    }
    fn features(&self, s: &S, a: usize, out: &mut [f64]) {
        out.fill(0.0);
        let block = &mut out[a * self.features..(a + 1) * self.features];
        self.state_features(s.as_ref(), block);
    }
    fn dot(&self, s: &S, a: usize, theta: &[f64]) -> f64 {
        let block = &theta[a * self.features..(a + 1) * self.features];
        self.with_state_features(s.as_ref(), |f| f.iter().zip(block).map(|(x, t)| x * t).sum())
    }
    fn q_values(&self, s: &S, theta: &[f64], q: &mut [f64]) {
        self.with_state_features(s.as_ref(), |f| {
            for (a, qa) in q.iter_mut().enumerate() {
                let block = &theta[a * self.features..(a + 1) * self.features];
                *qa = f.iter().zip(block).map(|(x, t)| x * t).sum();
            }
        });
    }
    fn expected_features(&self, s: &S, p: &[f64], out: &mut [f64]) {
        self.with_state_features(s.as_ref(), |f| {
            for (a, pa) in p.iter().enumerate() {
                for (o, x) in out[a * self.features..(a + 1) * self.features].iter_mut().zip(f) {
                    *o = pa * x;
                }
            }
        });
    }
}
