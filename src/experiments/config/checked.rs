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
    #[error(transparent)]
    Sweep(Box<SweepError>),
}

/// An axis or grid point of a sweep (docs/choices.md §5) that cannot be swept.
#[derive(Debug, Error, PartialEq)]
pub enum SweepError {
    /// Not `KEY=V1,V2,...`.
    #[error("expected KEY=V1,V2,... but got {0:?}")]
    Malformed(String),
    /// An unknown key or a value of the wrong type.
    #[error(transparent)]
    Key(#[from] crate::keys::KeyError),
    /// A key that fixes the jobs themselves.
    #[error("`{0}` cannot be swept: every grid point runs the same trials on the same seeds")]
    NotSweepable(String),
    /// A value, or a combination of values, the configuration refuses.
    #[error("{0}")]
    Invalid(#[from] ConfigError),
    /// The same key twice.
    #[error("parameter {0} is swept twice; give its values once")]
    Twice(String),
    /// Linked keys with a different number of values.
    #[error(
        "linked parameter {key} has {got} values, but {axis} has {expected}; linked keys need one value per grid value"
    )]
    LinkedLength {
        /// The linked key.
        key: String,
        /// Its number of values.
        got: usize,
        /// The axis it is linked to.
        axis: String,
        /// The axis's number of values.
        expected: usize,
    },
}

/// A configuration with checks of its own ([`Checked::new`] runs them once).
pub trait Check {
    /// What the checks find out and the run needs again (a sweep's checked grid points; `()` for
    /// most), kept in the [`Checked`] configuration so that nothing is checked twice.
    type Derived: Clone + std::fmt::Debug + PartialEq + Send + Sync;
    /// Every value against its allowed range, and the values against each other.
    fn check(&self) -> Result<Self::Derived, ConfigError>;
}

/// A configuration that passed its checks: the run functions take only this, so none of them can
/// be handed an unchecked value (docs/choices.md §4). It reads as the configuration itself.
///
/// ```
/// use activepi::experiments::chain::fig4::Fig4Config;
/// use activepi::experiments::config::checked::Checked;
/// let mut cfg = Fig4Config::default();
/// cfg.learning.trials = 0;
/// assert!(Checked::new(cfg).unwrap_err().to_string().contains("`trials`"));
/// assert_eq!(Checked::new(Fig4Config::default()).unwrap().learning.trials, Fig4Config::default().learning.trials);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Checked<T: Check> {
    config: T,
    derived: T::Derived,
}

impl<T: Check> Checked<T> {
    /// Checks `config`.
    pub fn new(config: T) -> Result<Self, ConfigError> {
        let derived = config.check()?;
        Ok(Checked { config, derived })
    }

    /// The configuration, to change and check again.
    pub fn into_inner(self) -> T {
        self.config
    }

    /// What the checks found out ([`Check::Derived`]).
    pub fn derived(&self) -> &T::Derived {
        &self.derived
    }
}

impl<T: Check> std::ops::Deref for Checked<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.config
    }
}

/// A checked configuration is written as the configuration itself (`config.toml`).
impl<T: Check + serde::Serialize> serde::Serialize for Checked<T> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.config.serialize(serializer)
    }
}
