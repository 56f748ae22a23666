//! `activepi experiments`: the registered experiments, each with the command that runs it, what
//! it reproduces and its presets (docs/adding-an-experiment.md).

use activepi::experiments::standard;

use super::CliError;

/// Prints the registry, one experiment a line.
pub fn run() -> Result<(), CliError> {
    let registry = standard::registry();
    let width = registry.entries().map(|e| e.command().len()).max().unwrap_or(0) + "activepi ".len();
    for entry in registry.entries() {
        let presets = entry.presets();
        let presets = if presets.is_empty() { String::new() } else { format!(" (presets: {})", presets.join(", ")) };
        let command = format!("activepi {}", entry.command());
        println!("{command:<width$}  {}{presets}", entry.about());
    }
    Ok(())
}
