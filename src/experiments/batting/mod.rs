//! The ball-batting experiments (docs/batting-scene.md §3): Figure 6, its basis and presets,
//! physics sweeps, and the bench that times Figure 6's parts.

pub mod basis;
pub mod bench;
pub mod config;
pub mod fig6;
pub mod presets;
pub mod sweep;
