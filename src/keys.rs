//! Dotted keys into a configuration (an experiment's, or the batting scene's), derived from its
//! serialised form (docs/choices.md §5): `episodes`, `candidates.1.mu` (list entries are 1-based),
//! `basis.sigma`, `scene.ball.distance`. Every numeric value of a command's `config.toml` is a
//! key; `--set KEY=VALUE` and sweep axes use them, so a new configuration field is settable
//! without being listed anywhere.

use serde::de::DeserializeOwned;
use serde::Serialize;
use thiserror::Error;
use toml::Value;

/// A key or value `--set` cannot use.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum KeyError {
    /// The key names no numeric value of the configuration.
    #[error("unknown parameter {key:?}; valid keys: {valid}")]
    Unknown {
        /// The key as given.
        key: String,
        /// Every valid key, comma-separated.
        valid: String,
    },
    /// The text is not a value of the key's type.
    #[error("invalid value for `{key}`: {value:?} (allowed: {allowed})")]
    Unparsable {
        /// The key.
        key: String,
        /// The text given.
        value: String,
        /// What the key's type admits.
        allowed: &'static str,
    },
    /// The configuration cannot be written as TOML (a value outside what TOML holds, such as an
    /// integer above 2^63 − 1).
    #[error("the configuration cannot be written as TOML: {0}")]
    Unserialisable(String),
    /// The configuration does not accept the value (its own type check failed).
    #[error("invalid value for `{key}`: {value:?} ({reason})")]
    Rejected {
        /// The key.
        key: String,
        /// The text given.
        value: String,
        /// The configuration's own reason.
        reason: String,
    },
}

/// The serialised configuration as a TOML tree.
fn tree<T: Serialize>(config: &T) -> Result<Value, KeyError> {
    Value::try_from(config).map_err(|e| KeyError::Unserialisable(e.to_string()))
}

/// Every numeric leaf of `value` as a dotted key with its value, in document order.
fn numeric_leaves(value: &Value, prefix: &str, out: &mut Vec<(String, f64)>) {
    let join = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
    match value {
        Value::Integer(i) => out.push((prefix.to_string(), *i as f64)),
        Value::Float(x) => out.push((prefix.to_string(), *x)),
        Value::Table(t) => t.iter().for_each(|(k, v)| numeric_leaves(v, &join(k), out)),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, v)| numeric_leaves(v, &join(&(i + 1).to_string()), out)),
        _ => {}
    }
}

/// Every dotted key of `config` that holds a number, with its number, in document order (none
/// for a configuration TOML cannot hold).
pub fn numeric_values<T: Serialize>(config: &T) -> Vec<(String, f64)> {
    let mut leaves = Vec::new();
    if let Ok(root) = tree(config) {
        numeric_leaves(&root, "", &mut leaves);
    }
    leaves
}

/// Every dotted key of `config` that holds a number.
pub fn numeric_keys<T: Serialize>(config: &T) -> Vec<String> {
    numeric_values(config).into_iter().map(|(k, _)| k).collect()
}

fn leaf_mut<'a>(root: &'a mut Value, key: &str) -> Option<&'a mut Value> {
    key.split('.').try_fold(root, |node, part| match node {
        Value::Table(t) => t.get_mut(part),
        Value::Array(a) => part.parse::<usize>().ok().filter(|&i| i >= 1).and_then(|i| a.get_mut(i - 1)),
        _ => None,
    })
}

/// The canonical spelling of `key` in `config`: the key itself, or `<prefix>.key` for the first
/// of `short_forms` under which it exists (`ball.distance` is `scene.ball.distance`).
pub fn resolve<T: Serialize>(config: &T, key: &str, short_forms: &[&str]) -> Result<String, KeyError> {
    let mut root = tree(config)?;
    let is_number = |v: Option<&mut Value>| matches!(v, Some(Value::Integer(_) | Value::Float(_)));
    std::iter::once(key.to_string())
        .chain(short_forms.iter().map(|p| format!("{p}.{key}")))
        .find(|k| is_number(leaf_mut(&mut root, k)))
        .ok_or_else(|| KeyError::Unknown { key: key.to_string(), valid: numeric_keys(config).join(", ") })
}

/// The number at `key` (canonical spelling, see [`resolve`]).
pub fn get<T: Serialize>(config: &T, key: &str) -> Option<f64> {
    match leaf_mut(&mut tree(config).ok()?, key)? {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(x) => Some(*x),
        _ => None,
    }
}

/// `config` with the number at `key` (canonical spelling) replaced by `text`: an integer for an
/// integer value, a finite number for a real one. Ranges are the configuration's own
/// `validate`'s business.
///
/// ```
/// use activepi::experiments::chain::fig4::Fig4Config;
/// let cfg = activepi::keys::set(&Fig4Config::default(), "candidates.2.mu", "0.3").unwrap();
/// assert_eq!(cfg.candidates[1].mu, 0.3);
/// assert_eq!(activepi::keys::get(&cfg, "episodes"), Some(5.0));
/// assert!(activepi::keys::set(&cfg, "episodes", "2.5").is_err());
/// ```
pub fn set<T: Serialize + DeserializeOwned>(config: &T, key: &str, text: &str) -> Result<T, KeyError> {
    let mut root = tree(config)?;
    let unknown = || KeyError::Unknown { key: key.to_string(), valid: numeric_keys(config).join(", ") };
    let leaf = leaf_mut(&mut root, key).ok_or_else(unknown)?;
    let unparsable = |allowed| KeyError::Unparsable { key: key.to_string(), value: text.to_string(), allowed };
    *leaf = match leaf {
        Value::Integer(_) => Value::Integer(text.trim().parse().map_err(|_| unparsable("an integer"))?),
        Value::Float(_) => match text.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Value::Float(x),
            _ => return Err(unparsable("a finite number")),
        },
        _ => return Err(unknown()),
    };
    root.try_into().map_err(|e: toml::de::Error| KeyError::Rejected {
        key: key.to_string(),
        value: text.to_string(),
        reason: e.message().trim().to_string(),
    })
}

/// Parses one `KEY=VALUE` into its parts.
pub fn split_assignment(text: &str) -> Option<(&str, &str)> {
    text.split_once('=').map(|(k, v)| (k.trim(), v.trim()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    struct Inner {
        mu: f64,
    }

    // Fields out of alphabetical order, so that the key order is the document's.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    struct Config {
        scene: Inner,
        episodes: usize,
        name: String,
        items: Vec<Inner>,
    }

    fn config() -> Config {
        Config {
            scene: Inner { mu: 2.0 },
            episodes: 20,
            name: "x".into(),
            items: vec![Inner { mu: 0.5 }, Inner { mu: 0.25 }],
        }
    }

    #[test]
    fn numeric_keys_are_every_number_with_one_based_list_entries_in_document_order() {
        assert_eq!(numeric_keys(&config()), ["scene.mu", "episodes", "items.1.mu", "items.2.mu"]);
    }

    #[test]
    fn a_configuration_toml_cannot_hold_is_an_error_not_a_panic() {
        #[derive(Serialize, Deserialize)]
        struct Seeded {
            seed: u64,
        }
        let huge = Seeded { seed: u64::MAX };
        assert!(matches!(set(&huge, "seed", "1"), Err(KeyError::Unserialisable(_))));
        assert!(matches!(resolve(&huge, "seed", &[]), Err(KeyError::Unserialisable(_))));
        assert_eq!(get(&huge, "seed"), None);
    }

    #[test]
    fn set_replaces_exactly_one_value_and_keeps_integers_integral() {
        let c = set(&config(), "items.2.mu", "0.75").unwrap();
        assert_eq!(c.items[1].mu, 0.75);
        assert_eq!(c.items[0].mu, 0.5);
        assert_eq!(set(&config(), "episodes", "50").unwrap().episodes, 50);
        assert!(matches!(set(&config(), "episodes", "2.5"), Err(KeyError::Unparsable { .. })));
        assert!(matches!(set(&config(), "episodes", "-3"), Err(KeyError::Rejected { .. })));
        assert!(matches!(set(&config(), "items.1.mu", "NaN"), Err(KeyError::Unparsable { .. })));
        assert!(matches!(set(&config(), "items.3.mu", "1"), Err(KeyError::Unknown { .. })));
        assert!(matches!(set(&config(), "name", "1"), Err(KeyError::Unknown { .. })));
    }

    #[test]
    fn short_forms_resolve_under_their_prefix_and_full_keys_win() {
        assert_eq!(resolve(&config(), "mu", &["scene"]).unwrap(), "scene.mu");
        assert_eq!(resolve(&config(), "episodes", &["scene"]).unwrap(), "episodes");
        assert!(resolve(&config(), "nothing", &["scene"]).is_err());
        assert_eq!(get(&config(), "scene.mu"), Some(2.0));
    }
}
