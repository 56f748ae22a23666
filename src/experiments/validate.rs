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
}
