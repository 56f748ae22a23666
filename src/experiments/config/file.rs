//! Reading an experiment's `config.toml` (docs/choices.md §4.1): the file's keys replace the
//! experiment's defaults leaf by leaf ([`merge_deep`]), so a file that sets only `gamma`, or only
//! `[scene.ball]`'s `mass`, keeps every other value of *that* experiment (or preset), and a key the
//! experiment does not have is refused with the list of those it has.
//! Nested tables (`[scene]`, `[basis]`, …) are read by their own types, which refuse unknown keys
//! themselves.
//!
//! The experiments share [`crate::experiments::config::learning::LearningConfig`] through `#[serde(flatten)]`,
//! which serde cannot combine with `deny_unknown_fields`; this module is the check that replaces it.

use serde::de::{DeserializeOwned, Error as _};
use serde::{Deserialize, Deserializer, Serialize};
use thiserror::Error;

/// Why a configuration file was refused.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ConfigFileError {
    /// Not TOML.
    #[error("{0}")]
    Syntax(String),
    /// A top-level key the experiment does not have.
    #[error("unknown field `{key}`, expected one of {known}")]
    UnknownKey {
        /// The key.
        key: String,
        /// Every key the experiment has, comma-separated.
        known: String,
    },
    /// A value of the wrong type or shape, named by its key where one key alone is at fault.
    #[error("{}{reason}", key.as_ref().map(|k| format!("`{k}`: ")).unwrap_or_default())]
    Value {
        /// The key at fault, if one is.
        key: Option<String>,
        /// The reader's reason.
        reason: String,
    },
    /// A table of a sweep file (`[base]`) that was refused.
    #[error("[{table}]: {source}")]
    Table {
        /// The table's name.
        table: &'static str,
        /// Why.
        source: Box<ConfigFileError>,
    },
}

/// A configuration read over its defaults: `Self::default()` serialised to TOML gives the known
/// keys and the value of every key the file leaves out. Every top-level field must therefore
/// serialise (no `skip_serializing_if` at the top level), or its key would be refused.
///
/// ```
/// use activepi::experiments::chain::fig4::Fig4Config;
/// use activepi::experiments::config::file::Layered;
/// let cfg = Fig4Config::from_toml("gamma = 0.8\niterations = 3\n").unwrap();
/// assert_eq!((cfg.learning.gamma, cfg.iteration.iterations), (0.8, 3));
/// assert_eq!(cfg.learning.episodes, Fig4Config::default().learning.episodes);
/// assert!(Fig4Config::from_toml("gama = 0.8\n").unwrap_err().to_string().starts_with("unknown field `gama`"));
/// ```
pub trait Layered: Serialize + DeserializeOwned + Default {
    /// The configuration `table` describes over [`Default::default`].
    fn from_table(table: toml::Table) -> Result<Self, ConfigFileError> {
        Self::from_table_over(table, Self::default())
    }

    /// The configuration `table` describes over `base` (a preset, say): every key the table
    /// leaves out keeps `base`'s value.
    fn from_table_over(table: toml::Table, base: Self) -> Result<Self, ConfigFileError> {
        let defaults = match toml::Value::try_from(base) {
            Ok(toml::Value::Table(t)) => t,
            Ok(_) => return Err(ConfigFileError::Value { key: None, reason: "not a table of keys".into() }),
            Err(e) => return Err(ConfigFileError::Value { key: None, reason: e.to_string() }),
        };
        let over = |layer: &toml::Table| {
            let mut merged = defaults.clone();
            merge_deep(&mut merged, layer);
            Self::deserialize(toml::Value::Table(merged)).map_err(|e| e.to_string().trim().to_string())
        };
        if let Some(key) = table.keys().find(|k| !defaults.contains_key(*k)) {
            let known: Vec<&str> = defaults.keys().map(String::as_str).collect();
            return Err(ConfigFileError::UnknownKey { key: key.clone(), known: known.join(", ") });
        }
        over(&table).map_err(|reason| {
            // Name the key: the first that fails on its own over the defaults.
            let culprit = table
                .iter()
                .find_map(|(k, v)| over(&toml::Table::from_iter([(k.clone(), v.clone())])).err().map(|e| (k, e)));
            match culprit {
                Some((key, reason)) => ConfigFileError::Value { key: Some(key.clone()), reason },
                None => ConfigFileError::Value { key: None, reason },
            }
        })
    }

    /// The configuration a TOML text describes over [`Default::default`].
    fn from_toml(text: &str) -> Result<Self, ConfigFileError> {
        Self::from_toml_over(text, Self::default())
    }

    /// The configuration a TOML text describes over `base`.
    fn from_toml_over(text: &str, base: Self) -> Result<Self, ConfigFileError> {
        let table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| ConfigFileError::Syntax(e.to_string().trim().to_string()))?;
        Self::from_table_over(table, base)
    }
}

/// The key that names the variant of a tagged table (`[improvement]`'s `kind`).
pub const TAG: &str = "kind";

/// Merges the `layer` entries into `base` (docs/choices.md §4.1): a key whose value is a table in
/// both is merged key by key, so a layer replaces only the leaf keys it names; any other value
/// (a number, a string, an array such as `[[candidates]]`) replaces the base's. A tagged table
/// whose [`TAG`] the layer changes is replaced as a whole: its other keys belong to the variant.
pub fn merge_deep(base: &mut toml::Table, layer: &toml::Table) {
    for (key, value) in layer {
        match (base.get_mut(key), value) {
            (Some(toml::Value::Table(below)), toml::Value::Table(above))
                if above.get(TAG).is_none_or(|tag| below.get(TAG) == Some(tag)) =>
            {
                merge_deep(below, above);
            }
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

/// `#[serde(deserialize_with = "layered")]` for a field whose type is [`Layered`] (a sweep's `base`).
pub fn layered<'de, D: Deserializer<'de>, T: Layered>(deserializer: D) -> Result<T, D::Error> {
    T::from_table(toml::Table::deserialize(deserializer)?).map_err(D::Error::custom)
}
