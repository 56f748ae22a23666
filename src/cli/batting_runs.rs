//! `activepi batting fig6` and `activepi batting sweep` (docs/batting-scene.md §3), with `--shard I/N`
//! for splitting a run over machines and `activepi merge` to put the shards back together.

use clap::Args;

use super::flags::{IterationFlags, LearningFlags};
use super::output::{RunOptions, ShardFlags};
use super::CliError;
use activepi::experiments::batting::fig6::Fig6;
use activepi::experiments::batting::fig6::SHORT_FORMS;
use activepi::experiments::batting::fig6::{Fig6Config, TestPolicy};
use activepi::experiments::batting::presets::Preset;
use activepi::experiments::batting::sweep::Sweep;
use activepi::experiments::batting::sweep::{Axis, SweepConfig};
use activepi::experiments::config::checked::{Check, Checked};
use activepi::experiments::config::file::Layered;
use activepi::experiments::config::layers::Layers;
use activepi::experiments::runs::protocol::Protocol;
use activepi::experiments::runs::store::config_toml;
use activepi::keys;
use activepi::learning::iteration::Strategy;

/// `--preset`: a built-in configuration, or `list`.
#[derive(Clone, Copy, Debug)]
enum PresetArg {
    List,
    Named(Preset),
}

fn parse_preset(s: &str) -> Result<PresetArg, String> {
    if s.trim() == "list" {
        Ok(PresetArg::List)
    } else {
        s.parse().map(PresetArg::Named).map_err(|e: activepi::learning::params::InvalidParameter| {
            format!("unknown preset `{}` (allowed: {})", e.value, e.allowed)
        })
    }
}

/// Options of both batting experiments.
#[derive(Debug, Args)]
pub struct BattingRunFlags {
    /// Start from a built-in configuration (docs/choices.md §4.2): `paper` (the default), `ridge`,
    /// `visited-basis`, `arm-0.40`; `--preset list` prints them. `--config`, the flags and `--set`
    /// apply on top.
    #[arg(long, value_name = "NAME", value_parser = parse_preset)]
    preset: Option<PresetArg>,
    #[command(flatten)]
    flags: LearningFlags,
    #[command(flatten)]
    iteration: IterationFlags,
    /// Test episodes per performance measurement (>= 1).
    #[arg(long, allow_negative_numbers = true)]
    test_episodes: Option<usize>,
    /// The policy the test episodes follow: `evaluation` (the learned ε-greedy policy, the
    /// paper's) or `greedy`.
    #[arg(long)]
    test_policy: Option<TestPolicy>,
    /// The strategies to run, comma-separated, from AL, k=1, k=2, k=3, on-policy, random,
    /// random:k=2+k=3 (random among a listed subset), anti-AL and LSPI (default: the paper's
    /// k=1,k=2,k=3,AL).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    strategies: Option<Vec<Strategy>>,
    #[command(flatten)]
    shards: ShardFlags,
    #[command(flatten)]
    run: RunOptions,
}

/// `activepi batting fig6`.
#[derive(Debug, Args)]
pub struct Fig6Args {
    /// Sets any numeric value of the run's `config.toml` by its dotted key (repeatable):
    /// `--set ball.distance=0.9` (scene keys may drop `scene.`), `--set episodes=50`,
    /// `--set basis.sigma=1.5`, `--set candidates.1.mu=0.5`; `--set list` prints the keys.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    #[command(flatten)]
    common: BattingRunFlags,
}

/// `activepi batting sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// A swept parameter (any numeric key of Figure 6's `config.toml`, as for `fig6 --set`) and
    /// its values (repeatable; the first varies slowest), e.g.
    /// `--set ball.distance=0.85,0.95,1.05 --set episodes=20,50`. With `--config` (a sweep's
    /// `config.toml`: `[base]` and `[[axes]]`), an axis given here replaces the file's axis of the
    /// same key, and other axes are appended.
    #[arg(long = "set", value_name = "KEY=V1,V2,...")]
    set: Vec<String>,
    #[command(flatten)]
    common: BattingRunFlags,
}

impl BattingRunFlags {
    /// Prints the presets when `--preset list` was given, and says so.
    fn lists_presets(&self) -> bool {
        let asked = matches!(self.preset, Some(PresetArg::List));
        if asked {
            for p in Preset::ALL {
                println!("{:<14} {}", p.name(), p.about());
            }
        }
        asked
    }

    /// The preset's name, if one was given.
    fn preset_name(&self) -> Option<&'static str> {
        match self.preset {
            Some(PresetArg::Named(p)) => Some(p.name()),
            _ => None,
        }
    }

    /// The preset's configuration (the paper's without `--preset`).
    fn preset_config(&self) -> Fig6Config {
        match self.preset {
            Some(PresetArg::Named(p)) => p.fig6(),
            _ => Preset::Paper.fig6(),
        }
    }
}

/// The top-level keys the flags set (docs/choices.md §4.1), the flags' layer.
fn flag_keys(common: &BattingRunFlags) -> toml::Table {
    let mut keys = common.flags.table();
    keys.extend(common.iteration.table());
    if let Some(n) = common.test_episodes {
        keys.insert("test_episodes".into(), toml::Value::Integer(n as i64));
    }
    if let Some(p) = common.test_policy {
        keys.insert("test_policy".into(), toml::Value::try_from(p).expect("a test policy is TOML"));
    }
    if let Some(list) = &common.strategies {
        keys.insert("strategies".into(), toml::Value::try_from(list).expect("strategies are TOML"));
    }
    keys
}

/// `--set KEY=VALUE` texts as (key, value) pairs; a text that is not one is refused, listing
/// the keys `known` gives.
fn set_pairs(
    sets: &[String],
    known: impl Fn() -> Result<Vec<String>, CliError>,
) -> Result<Vec<(String, String)>, CliError> {
    sets.iter()
        .map(|kv| match keys::split_assignment(kv) {
            Some((key, value)) => Ok((key.to_string(), value.to_string())),
            None => Err(CliError::Invalid(format!(
                "--set {kv}: expected KEY=VALUE with KEY one of {}",
                known()?.join(", ")
            ))),
        })
        .collect()
}

/// Runs `activepi batting fig6` through the registry: the preset, `--config`, the flags and
/// `--set`, layered once by the library.
pub fn fig6(args: Fig6Args) -> Result<(), CliError> {
    let common = &args.common;
    if common.lists_presets() {
        return Ok(());
    }
    // The keys a `--set` may name: those of the configuration the other layers give.
    let known =
        || Ok(keys::numeric_keys(&common.run.layered(common.preset_config(), flag_keys(common), &[], &SHORT_FORMS)?));
    if args.set.iter().any(|s| s.trim() == "list") {
        let keys = known()?;
        super::flags::lists_keys(&args.set, || keys);
        return Ok(());
    }
    let sets = set_pairs(&args.set, known)?;
    let text = common.run.config_text()?;
    let layers = Layers { file: text.as_deref(), keys: flag_keys(common), sets: &sets };
    common.run.run_registered(&Fig6::EXPERIMENT, common.preset_name(), &layers, &common.shards)
}

/// Runs `activepi batting sweep` through the registry: the sweep's configuration (the preset,
/// the `--config` file's `[base]` and `[[axes]]`, the flags, and `--set` axes), checked, then run
/// from its `config.toml` text.
pub fn sweep(args: SweepArgs) -> Result<(), CliError> {
    let common = &args.common;
    if common.lists_presets() {
        return Ok(());
    }
    let file: SweepConfig = common.run.load_sweep_config(common.preset_config())?;
    let base =
        Fig6Config::from_table_over(flag_keys(common), file.base).map_err(|e| CliError::Invalid(e.to_string()))?;
    if super::flags::lists_keys(&args.set, || keys::numeric_keys(&base)) {
        return Ok(());
    }
    Check::check(&base).map_err(|e| CliError::Invalid(e.to_string()))?;
    let given = args
        .set
        .iter()
        .map(|s| Axis::parse(&base, s).map_err(|e| CliError::Invalid(format!("--set {s}: {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let sweep = SweepConfig { base, axes: file.axes }.with_axes(given);
    if sweep.axes.is_empty() {
        return Err(CliError::Invalid(
            "invalid value for `--set`: none given (allowed: at least one KEY=V1,V2,... here or as [[axes]] in --config)".into(),
        ));
    }
    let cfg = Checked::new(sweep).map_err(|e| CliError::Invalid(format!("--set: {e}")))?;
    let text = config_toml(&cfg)?;
    common.run.run_registered(
        &Sweep::EXPERIMENT,
        None,
        &Layers { file: Some(&text), ..Layers::default() },
        &common.shards,
    )
}
