//! The paper's experiments, registered (docs/adding-an-experiment.md): every front end (the
//! command line's `merge` and `regress`, the Python package) reaches them through this
//! [`Registry`].

use crate::experiments::runs::registry::Registry;

/// The registry of the paper's experiments: Figures 2–3 and 4 of the chain walk and, with the
/// `physics` feature, Figure 6 and physics sweeps of the batting robot.
pub fn registry() -> Registry {
    let registry = Registry::new()
        .with::<crate::experiments::chain::fig23::Fig23>()
        .with::<crate::experiments::chain::fig4::Fig4>();
    #[cfg(feature = "physics")]
    let registry =
        registry.with::<crate::experiments::batting::fig6::Fig6>().with::<crate::experiments::batting::sweep::Sweep>();
    registry
}
