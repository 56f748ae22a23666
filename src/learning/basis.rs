//! Basis functions φ(s, a) of the linear model Q̂(s, a; θ) = θᵀφ(s, a) (docs/method.md §1.1, docs/chain-walk.md §2, docs/batting-scene.md §3).
//!
//! The paper's basis for both experiments is a set of Gaussian radial basis functions times action
//! indicators, plus one constant per action. Feature `|A|·i + a` is the i-th Gaussian for action a
//! and feature `|A|·C + a` the constant for action a (C centres): with two actions this is the paper's
//! 1-based `b = 2(i−1)+j`.

use thiserror::Error;

use super::error::Fault;

/// A fixed feature map φ(s, a) ∈ ℝᴮ.
pub trait Basis<S>: Send + Sync {
    /// B, the number of basis functions.
    fn len(&self) -> usize;
    /// True for a basis without functions (B = 0).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// |A|, the number of actions the features are indicator-coded for.
    fn num_actions(&self) -> usize;
    /// Writes φ(s, a) into `out` (length B; every entry is written).
    fn features(&self, s: &S, a: usize, out: &mut [f64]);
    /// θᵀφ(s, a), without materialising φ.
    fn dot(&self, s: &S, a: usize, theta: &[f64]) -> f64;
    /// Q̂(s, a) = θᵀφ(s, a) for every action a, written into `q` (length |A|).
    fn q_values(&self, s: &S, theta: &[f64], q: &mut [f64]) {
        for (a, qa) in q.iter_mut().enumerate() {
            *qa = self.dot(s, a, theta);
        }
    }
    /// Checks that `s` is a state this basis can evaluate: finite coordinates of the centres'
    /// dimension (Gaussian), an index in range (tabular). The learning core checks every state it
    /// observes with it before anything uses the state (docs/method.md §1.9).
    fn check_state(&self, _s: &S) -> Result<(), Fault> {
        Ok(())
    }
    /// The number of state coordinates the basis evaluates, where it has one (the centres'
    /// dimension of a Gaussian basis).
    fn state_dim(&self) -> Option<usize> {
        None
    }
    /// `Σ_a p(a) φ(s, a)` for action probabilities `p` (length |A|), written into `out`.
    fn expected_features(&self, s: &S, p: &[f64], out: &mut [f64]) {
        let mut phi = vec![0.0; self.len()];
        out.fill(0.0);
        for (a, pa) in p.iter().enumerate() {
            if *pa != 0.0 {
                self.features(s, a, &mut phi);
                out.iter_mut().zip(&phi).for_each(|(o, f)| *o += pa * f);
            }
        }
    }
}

/// Checks a state given as coordinates: `expected` of them, every one finite (the check of every
/// basis on real vectors).
pub fn check_coordinates(coordinates: &[f64], expected: usize) -> Result<(), Fault> {
    if coordinates.len() != expected {
        return Err(Fault::StateDimension { found: coordinates.len(), expected });
    }
    if coordinates.iter().any(|x| !x.is_finite()) {
        return Err(Fault::NonFiniteState(format!("{coordinates:?}")));
    }
    Ok(())
}

/// Invalid basis parameters.
#[derive(Debug, Error, PartialEq)]
pub enum BasisError {
    /// A width that is not finite and > 0, or so small or large that 1/(2σ²) is not a finite
    /// positive number.
    #[error("basis width sigma = {0} is out of range: allowed a finite number > 0 with 1/(2 sigma^2) finite and > 0 (about 1e-154 to 1e154)")]
    Sigma(f64),
    /// A centre (or grid axis value) that is NaN or infinite.
    #[error("basis centre {index} has a non-finite coordinate {value} (allowed: finite numbers)")]
    NonFiniteCentre {
        /// The centre (0-based; for a grid, the axis).
        index: usize,
        /// The coordinate.
        value: f64,
    },
    /// No centre or no action.
    #[error("basis needs at least one centre and one action (got {centres} centres, {actions} actions)")]
    Empty {
        /// Centres given.
        centres: usize,
        /// Actions given.
        actions: usize,
    },
    /// Centres of different dimensions.
    #[error("basis centre {index} has dimension {got}, expected {expected}")]
    Dimension {
        /// The offending centre (0-based).
        index: usize,
        /// Its dimension.
        got: usize,
        /// The first centre's dimension.
        expected: usize,
    },
    /// A per-coordinate width that is not finite and > 0.
    #[error("basis widths[{index}] = {value} is out of range (allowed: finite and > 0)")]
    Width {
        /// The coordinate.
        index: usize,
        /// The width given.
        value: f64,
    },
    /// Neither one width nor one per grid axis.
    #[error("basis has {got} widths for {axes} grid axes (allowed: one common width, or one per axis)")]
    Widths {
        /// Widths given.
        got: usize,
        /// Grid axes.
        axes: usize,
    },
}

/// Gaussian RBFs `exp(−‖s − cᵢ‖²/(2σ²))` times action indicators, plus per-action constants, for
/// states of any dimension (docs/chain-walk.md §2 for the chain walk, §3 for batting).
///
/// ```
/// use activepi::learning::basis::{Basis, GaussianBasis};
/// use activepi::learning::error::Fault;
/// // Two centres on a 2-D state space, σ = 1, two actions: B = 2 · (2 + 1) = 6 functions.
/// let basis = GaussianBasis::new(vec![vec![0.0, 0.0], vec![1.0, 1.0]], 1.0, 2).unwrap();
/// let state = [0.0, 0.0];
/// let mut phi = vec![0.0; Basis::<[f64; 2]>::len(&basis)];
/// basis.features(&state, 1, &mut phi);
/// // Feature |A|·i + a: centre 0 for action 1 is 1 at its own centre, centre 1 is e^{−1}; then a
/// // constant for action 1.
/// assert_eq!(phi[1], 1.0);
/// assert!((phi[3] - (-1.0f64).exp()).abs() < 1e-15);
/// assert_eq!((phi[0], phi[5]), (0.0, 1.0));
/// // A state of the wrong dimension or with a NaN is refused, not truncated.
/// assert_eq!(basis.check_state(&[0.0, 0.0, 0.0]), Err(Fault::StateDimension { found: 3, expected: 2 }));
/// assert!(basis.check_state(&[f64::NAN, 0.0]).is_err());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianBasis {
    centres: Vec<Vec<f64>>,
    /// 1/(2σ²): one common value, or (grid bases only) one per state coordinate.
    inv_two_sigma_sq: Vec<f64>,
    num_actions: usize,
    /// For a grid basis, the axes: a Gaussian is then the product of one factor per coordinate,
    /// so a state costs one `exp` per axis value instead of one per centre.
    axes: Option<Vec<Vec<f64>>>,
}

/// 1/(2σ²) of a width that must be finite and > 0, with 1/(2σ²) itself finite and > 0 (a width
/// near 0 would make a Gaussian at its own centre 0 · ∞ = NaN).
fn inverse_width(sigma: f64) -> Result<f64, BasisError> {
    let inverse = 1.0 / (2.0 * sigma * sigma);
    if !(sigma.is_finite() && sigma > 0.0 && inverse.is_finite() && inverse > 0.0) {
        return Err(BasisError::Sigma(sigma));
    }
    Ok(inverse)
}

/// Refuses rows (centres, or a grid's axes) with a NaN or an infinity, naming the first row.
fn non_finite_row(rows: &[Vec<f64>]) -> Result<(), BasisError> {
    match rows.iter().enumerate().find_map(|(index, row)| row.iter().find(|x| !x.is_finite()).map(|&v| (index, v))) {
        Some((index, value)) => Err(BasisError::NonFiniteCentre { index, value }),
        None => Ok(()),
    }
}

/// Grid axes with at most this many values evaluate their factors in a stack buffer.
const MAX_AXIS_ON_STACK: usize = 32;

/// Bases with at most this many centres evaluate their Gaussians in a stack buffer.
const MAX_CENTRES_ON_STACK: usize = 256;

impl GaussianBasis {
    /// A basis with explicit centres, common width σ and |A| actions.
    pub fn new(centres: Vec<Vec<f64>>, sigma: f64, num_actions: usize) -> Result<Self, BasisError> {
        if centres.is_empty() || num_actions == 0 {
            return Err(BasisError::Empty { centres: centres.len(), actions: num_actions });
        }
        let dim = centres[0].len();
        if let Some((index, c)) = centres.iter().enumerate().find(|(_, c)| c.len() != dim) {
            return Err(BasisError::Dimension { index, got: c.len(), expected: dim });
        }
        non_finite_row(&centres)?;
        Ok(Self { centres, inv_two_sigma_sq: vec![inverse_width(sigma)?], num_actions, axes: None })
    }

    /// Centres on the cartesian grid of `axes` (the first axis is the first state coordinate; the
    /// last coordinate varies fastest, as docs/batting-scene.md §3 orders the batting centres).
    pub fn grid(axes: &[Vec<f64>], sigma: f64, num_actions: usize) -> Result<Self, BasisError> {
        Self::grid_with_widths(axes, &[sigma], num_actions)
    }

    /// A grid basis whose Gaussians have width σ_d along coordinate d,
    /// `exp(−Σ_d (s_d − c_d)²/(2σ_d²))`; `sigmas` holds one common width or one per axis.
    pub fn grid_with_widths(axes: &[Vec<f64>], sigmas: &[f64], num_actions: usize) -> Result<Self, BasisError> {
        if axes.is_empty() {
            return Err(BasisError::Empty { centres: 0, actions: num_actions });
        }
        if sigmas.len() != 1 && sigmas.len() != axes.len() {
            return Err(BasisError::Widths { got: sigmas.len(), axes: axes.len() });
        }
        non_finite_row(axes)?;
        let mut centres: Vec<Vec<f64>> = vec![Vec::new()];
        for axis in axes {
            centres = centres
                .into_iter()
                .flat_map(|prefix| {
                    axis.iter().map(move |&x| {
                        let mut c = prefix.clone();
                        c.push(x);
                        c
                    })
                })
                .collect();
        }
        let mut basis = Self::new(centres, sigmas[0], num_actions)?;
        basis.inv_two_sigma_sq = sigmas.iter().map(|&s| inverse_width(s)).collect::<Result<_, _>>()?;
        basis.axes = Some(axes.to_vec());
        Ok(basis)
    }

    /// The number of Gaussian centres C.
    pub fn num_centres(&self) -> usize {
        self.centres.len()
    }

    /// Writes the C Gaussians of state `s` into `g`.
    fn gaussians_into(&self, s: &[f64], g: &mut [f64]) {
        match &self.axes {
            Some(axes) => {
                g[0] = 1.0;
                let mut filled = 1;
                for (d, (axis, &x)) in axes.iter().zip(s).enumerate() {
                    let inv = self.inv_two_sigma_sq[d.min(self.inv_two_sigma_sq.len() - 1)];
                    let mut on_stack = [0.0; MAX_AXIS_ON_STACK];
                    let mut on_heap = Vec::new();
                    let factors: &mut [f64] = if axis.len() <= MAX_AXIS_ON_STACK {
                        &mut on_stack[..axis.len()]
                    } else {
                        on_heap.resize(axis.len(), 0.0);
                        &mut on_heap
                    };
                    for (f, c) in factors.iter_mut().zip(axis) {
                        *f = (-(x - c) * (x - c) * inv).exp();
                    }
                    for i in (0..filled).rev() {
                        let prefix = g[i];
                        for (j, f) in factors.iter().enumerate() {
                            g[i * factors.len() + j] = prefix * f;
                        }
                    }
                    filled *= factors.len();
                }
            }
            None => {
                for (gi, c) in g.iter_mut().zip(&self.centres) {
                    let d2: f64 = c.iter().zip(s).map(|(ci, si)| (si - ci) * (si - ci)).sum();
                    *gi = (-d2 * self.inv_two_sigma_sq[0]).exp();
                }
            }
        }
    }

    /// Runs `f` on the Gaussians of state `s` (one per centre, shared by all actions).
    fn with_gaussians<T>(&self, s: &[f64], f: impl FnOnce(&[f64]) -> T) -> T {
        let c = self.centres.len();
        if c <= MAX_CENTRES_ON_STACK {
            let mut buffer = [0.0; MAX_CENTRES_ON_STACK];
            self.gaussians_into(s, &mut buffer[..c]);
            f(&buffer[..c])
        } else {
            let mut g = vec![0.0; c];
            self.gaussians_into(s, &mut g);
            f(&g)
        }
    }

    /// φ(s, a) for a state given as a coordinate slice.
    pub fn eval(&self, s: &[f64], a: usize, out: &mut [f64]) {
        debug_assert!(a < self.num_actions);
        let na = self.num_actions;
        out.fill(0.0);
        self.with_gaussians(s, |g| {
            for (i, gi) in g.iter().enumerate() {
                out[na * i + a] = *gi;
            }
        });
        out[na * self.centres.len() + a] = 1.0;
    }

    /// Q̂(s, a) = θᵀφ(s, a) for every action, for a state given as a coordinate slice.
    pub fn q_values_slice(&self, s: &[f64], theta: &[f64], q: &mut [f64]) {
        let na = self.num_actions;
        self.with_gaussians(s, |g| {
            for (a, qa) in q.iter_mut().enumerate() {
                let gaussians: f64 = g.iter().enumerate().map(|(i, gi)| theta[na * i + a] * gi).sum();
                *qa = gaussians + theta[na * g.len() + a];
            }
        });
    }
}

impl<S: AsRef<[f64]>> Basis<S> for GaussianBasis {
    fn len(&self) -> usize {
        self.num_actions * (self.centres.len() + 1)
    }
    fn num_actions(&self) -> usize {
        self.num_actions
    }
    fn check_state(&self, s: &S) -> Result<(), Fault> {
        check_coordinates(s.as_ref(), self.centres[0].len())
    }
    fn state_dim(&self) -> Option<usize> {
        Some(self.centres[0].len())
    }
    fn features(&self, s: &S, a: usize, out: &mut [f64]) {
        self.eval(s.as_ref(), a, out);
    }
    fn dot(&self, s: &S, a: usize, theta: &[f64]) -> f64 {
        let mut q = [0.0; crate::learning::environment::MAX_ACTIONS];
        self.q_values_slice(s.as_ref(), theta, &mut q[..self.num_actions]);
        q[a]
    }
    fn q_values(&self, s: &S, theta: &[f64], q: &mut [f64]) {
        self.q_values_slice(s.as_ref(), theta, q);
    }
    fn expected_features(&self, s: &S, p: &[f64], out: &mut [f64]) {
        let na = self.num_actions;
        self.with_gaussians(s.as_ref(), |g| {
            for (i, gi) in g.iter().enumerate() {
                for (a, pa) in p.iter().enumerate() {
                    out[na * i + a] = pa * gi;
                }
            }
        });
        out[na * self.centres.len()..].copy_from_slice(p);
    }
}

/// The tabular (one-hot) basis of a discrete MDP (docs/method.md §1.1): one feature per
/// (state index, action), `φ_{|A|·s + a}(s', a') = I(s' = s, a' = a)`, for states whose
/// equality key is their index in `0..states`. With it the linear model is a Q table.
///
/// ```
/// use activepi::learning::basis::{Basis, TabularBasis};
/// use activepi::environments::chain_walk::ChainState;
///
/// let basis = TabularBasis::new(10, 2);
/// let mut phi = vec![0.0; Basis::<ChainState>::len(&basis)];
/// basis.features(&ChainState(3), 1, &mut phi);
/// assert_eq!(phi.iter().position(|&x| x == 1.0), Some(2 * 3 + 1));
/// assert_eq!(phi.iter().sum::<f64>(), 1.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TabularBasis {
    states: usize,
    num_actions: usize,
}

impl TabularBasis {
    /// A basis over `states` state indices and `num_actions` actions.
    pub fn new(states: usize, num_actions: usize) -> Self {
        Self { states, num_actions }
    }

    fn index<S: super::environment::State<Key = usize>>(&self, s: &S, a: usize) -> usize {
        let i = s.key();
        assert!(i < self.states && a < self.num_actions, "state {i} or action {a} outside the tabular basis");
        self.num_actions * i + a
    }
}

impl<S: super::environment::State<Key = usize>> Basis<S> for TabularBasis {
    fn len(&self) -> usize {
        self.states * self.num_actions
    }
    fn num_actions(&self) -> usize {
        self.num_actions
    }
    fn check_state(&self, s: &S) -> Result<(), Fault> {
        let index = s.key();
        if index >= self.states {
            return Err(Fault::StateOutside { index, states: self.states });
        }
        Ok(())
    }
    fn features(&self, s: &S, a: usize, out: &mut [f64]) {
        out.fill(0.0);
        out[self.index(s, a)] = 1.0;
    }
    fn dot(&self, s: &S, a: usize, theta: &[f64]) -> f64 {
        theta[self.index(s, a)]
    }
}
