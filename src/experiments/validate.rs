//! Validation of the experiments' configurations (docs/choices.md §4): the learning core's checked
//! parameters ([`crate::learning::params`]) plus the scene's, as one error type.

use thiserror::Error;

pub use crate::learning::params::*;

/// Any invalid configuration: a learning parameter or a scene parameter.
#[derive(Debug, Error, PartialEq)]
pub enum ConfigError {
    /// A learning or experiment parameter.
    #[error(transparent)]
    Parameter(#[from] InvalidParameter),
    /// A scene parameter (docs/batting-scene.md §3.1).
    #[cfg(feature = "physics")]
    #[error(transparent)]
    Scene(#[from] crate::physics::scene_config::SceneError),
    /// A sweep's axes or grid points.
    #[cfg(feature = "physics")]
    #[error(transparent)]
    Sweep(Box<crate::experiments::batting_sweep::SweepError>),
}

/// A configuration with checks of its own ([`Checked::new`] runs them).
pub trait Check {
    /// Every value against its allowed range, and the values against each other.
    fn check(&self) -> Result<(), ConfigError>;
}

/// A configuration that passed its checks: the run functions take only this, so none of them can
/// be handed an unchecked value (docs/choices.md §4). It reads as the configuration itself.
///
/// ```
/// use activepi::experiments::chain_fig4::Fig4Config;
/// use activepi::experiments::validate::Checked;
/// let mut cfg = Fig4Config::default();
/// cfg.learning.trials = 0;
/// assert!(Checked::new(cfg).unwrap_err().to_string().contains("`trials`"));
/// assert_eq!(Checked::new(Fig4Config::default()).unwrap().learning.trials, Fig4Config::default().learning.trials);
/// ```
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(transparent)]
pub struct Checked<T>(T);

impl<T: Check> Checked<T> {
    /// Checks `config`.
    pub fn new(config: T) -> Result<Self, ConfigError> {
        config.check()?;
        Ok(Checked(config))
    }
}

impl<T> Checked<T> {
    /// The configuration, to change and check again.
    pub fn into_inner(self) -> T {
        self.0
    }
}

impl<T> std::ops::Deref for Checked<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}
