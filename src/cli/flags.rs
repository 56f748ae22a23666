//! The command-line flags of the shared learning parameters (docs/choices.md §4.1), defined from
//! the library's one list of their fields (`activepi::learning_fields`, `iteration_fields`): an
//! `Option` flag per field, with the field's doc comment and clap attributes, and the table of the
//! given flags, the layer of flags in `Layers::keys`; and `--set list`, which every command with
//! `--set` shares.

/// Defines the flags struct `$flags` of a field list.
macro_rules! flags_struct {
    (
        $(#[doc = $doc:expr])*
        pub struct $name:ident, flags $flags:ident {
            $(
                $(#[doc = $fdoc:expr])*
                $(#[serde($($serde:tt)*)])?
                #[arg($($arg:tt)*)]
                pub $field:ident: $ty:ty,
            )*
        }
    ) => {
        #[doc = concat!("Command-line overrides of `", stringify!($name), "`: each given flag replaces its field.")]
        #[derive(Clone, Debug, Default, clap::Args)]
        pub struct $flags {
            $( $(#[doc = $fdoc])* #[arg($($arg)*)] pub $field: Option<$ty>, )*
        }

        impl $flags {
            /// Every given flag as a top-level configuration key.
            pub fn table(&self) -> toml::Table {
                let mut table = toml::Table::new();
                $( if let Some(v) = &self.$field {
                    table.insert(stringify!($field).to_string(), toml::Value::try_from(v).expect("a flag's value is TOML"));
                } )*
                table
            }
        }
    };
}

activepi::learning_fields!(flags_struct);
activepi::iteration_fields!(flags_struct);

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
