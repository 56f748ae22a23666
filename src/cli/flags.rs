//! The command-line flags of the shared learning parameters (docs/choices.md §4.1), built with
//! clap's builder API from the library's tables of their fields (`LEARNING_FIELDS`,
//! `ITERATION_FIELDS`): an optional flag per field, with the field's documentation, and the table
//! of the given flags, the layer of flags in `Layers::keys`; and `--set list`, which every command
//! with `--set` shares.

use std::marker::PhantomData;

use activepi::experiments::config::learning::{Field, ITERATION_FIELDS, LEARNING_FIELDS};
use clap::{Arg, ArgMatches, Args, Command, FromArgMatches};

/// A table of fields to offer as flags.
pub trait FieldTable {
    /// The fields.
    const FIELDS: &'static [Field];
}

/// The fields of `LearningConfig`.
#[derive(Clone, Debug, Default)]
pub struct Learning;

impl FieldTable for Learning {
    const FIELDS: &'static [Field] = LEARNING_FIELDS;
}

/// The fields of `IterationConfig`.
#[derive(Clone, Debug, Default)]
pub struct Iteration;

impl FieldTable for Iteration {
    const FIELDS: &'static [Field] = ITERATION_FIELDS;
}

/// The given flags of table `T`, as top-level configuration keys: each replaces its field.
#[derive(Clone, Debug, Default)]
pub struct Flags<T> {
    given: toml::Table,
    table: PhantomData<T>,
}

/// Command-line overrides of `LearningConfig`.
pub type LearningFlags = Flags<Learning>;
/// Command-line overrides of `IterationConfig`.
pub type IterationFlags = Flags<Iteration>;

impl<T> Flags<T> {
    /// Every given flag as a top-level configuration key.
    pub fn table(&self) -> toml::Table {
        self.given.clone()
    }
}

fn arg(field: &'static Field) -> Arg {
    let doc = field.doc.trim();
    let parse = field.parse;
    let mut arg = Arg::new(field.key)
        .long(field.key.replace('_', "-"))
        .value_name(field.key.to_uppercase())
        .help(doc.to_string())
        .allow_negative_numbers(true)
        .value_parser(move |s: &str| parse(s));
    if let Some(short) = field.short {
        arg = arg.short(short);
    }
    arg
}

impl<T: FieldTable> FromArgMatches for Flags<T> {
    fn from_arg_matches(matches: &ArgMatches) -> Result<Self, clap::Error> {
        let mut flags = Self { given: toml::Table::new(), table: PhantomData };
        flags.update_from_arg_matches(matches)?;
        Ok(flags)
    }

    fn update_from_arg_matches(&mut self, matches: &ArgMatches) -> Result<(), clap::Error> {
        for field in T::FIELDS {
            if let Some(value) = matches.get_one::<toml::Value>(field.key) {
                self.given.insert(field.key.to_string(), value.clone());
            }
        }
        Ok(())
    }
}

impl<T: FieldTable> Args for Flags<T> {
    fn augment_args(cmd: Command) -> Command {
        cmd.args(T::FIELDS.iter().map(arg))
    }

    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

/// True when `--set list` asks for the keys; prints `keys`, one a line.
pub fn lists_keys<K: AsRef<str>>(sets: &[String], keys: impl FnOnce() -> Vec<K>) -> bool {
    let asked = sets.iter().any(|s| s.trim() == "list");
    if asked {
        for key in keys() {
            println!("{}", key.as_ref());
        }
    }
    asked
}
