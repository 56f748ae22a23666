//! The one order in which every front end layers a configuration (docs/choices.md §4.1): a base
//! (an experiment's defaults or a preset), then a configuration file's text, then top-level keys
//! (what the command line's flags or Python's keyword arguments set), then dotted
//! `KEY=VALUE` assignments. Each layer replaces only the keys it names.

use thiserror::Error;

use crate::experiments::config::file::{ConfigFileError, Layered};
use crate::keys::{self, KeyError};

/// The layers over a base, in the order they apply.
#[derive(Clone, Debug, Default)]
pub struct Layers<'a> {
    /// A configuration file's text (`--config`).
    pub file: Option<&'a str>,
    /// Top-level keys and their values.
    pub keys: toml::Table,
    /// Dotted keys and their values as text (`--set KEY=VALUE`), applied in order.
    pub sets: &'a [(String, String)],
}

/// Which layer refused the configuration, and why.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum LayerError {
    /// The configuration file.
    #[error("config: {0}")]
    File(ConfigFileError),
    /// A top-level key.
    #[error("{0}")]
    Keys(ConfigFileError),
    /// A dotted assignment.
    #[error("set {key}={value}: {source}")]
    Set {
        /// The key as given.
        key: String,
        /// The value as given.
        value: String,
        /// Why it was refused.
        source: KeyError,
    },
}

/// `base` with `layers` applied in order; a dotted key may drop a leading table named in
/// `short_forms` (`ball.distance` for `scene.ball.distance`). Values are range-checked when the
/// result is checked ([`crate::experiments::config::checked::Checked::new`]).
pub fn layered<T: Layered>(base: T, layers: &Layers<'_>, short_forms: &[&str]) -> Result<T, LayerError> {
    let cfg = match layers.file {
        Some(text) => T::from_toml_over(text, base).map_err(LayerError::File)?,
        None => base,
    };
    let mut cfg = match layers.keys.is_empty() {
        true => cfg,
        false => T::from_table_over(layers.keys.clone(), cfg).map_err(LayerError::Keys)?,
    };
    for (key, value) in layers.sets {
        let refused = |source: KeyError| LayerError::Set { key: key.clone(), value: value.clone(), source };
        let resolved = keys::resolve(&cfg, key, short_forms).map_err(refused)?;
        cfg = keys::set(&cfg, &resolved, value).map_err(refused)?;
    }
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::chain::fig4::Fig4Config;

    #[test]
    fn each_layer_replaces_only_its_keys_and_the_last_wins() {
        let mut keys = toml::Table::new();
        keys.insert("gamma".into(), toml::Value::Float(0.8));
        let sets = [("gamma".to_string(), "0.7".to_string()), ("trials".to_string(), "3".to_string())];
        let file = "gamma = 0.9\nepisodes = 7\n";
        let layers = Layers { file: Some(file), keys, sets: &sets };
        let cfg = layered(Fig4Config::default(), &layers, &[]).unwrap();
        assert_eq!((cfg.learning.gamma, cfg.learning.episodes, cfg.learning.trials), (0.7, 7, 3));
        assert_eq!(cfg.learning.steps, Fig4Config::default().learning.steps);
        let without_sets = layered(Fig4Config::default(), &Layers { sets: &[], ..layers.clone() }, &[]).unwrap();
        assert_eq!(without_sets.learning.gamma, 0.8, "the keys override the file");
    }

    #[test]
    fn the_refusing_layer_is_named() {
        let file = Layers { file: Some("gama = 1\n"), ..Layers::default() };
        assert!(matches!(layered(Fig4Config::default(), &file, &[]), Err(LayerError::File(_))));
        let sets = [("gama".to_string(), "1".to_string())];
        let set = layered(Fig4Config::default(), &Layers { sets: &sets, ..Layers::default() }, &[]).unwrap_err();
        assert!(matches!(&set, LayerError::Set { key, .. } if key == "gama"), "{set}");
        assert!(set.to_string().starts_with("set gama=1: "), "{set}");
    }
}
