//! The chain walk's experiments (docs/chain-walk.md §2): Figures 2 and 3 (one-step
//! sampling-policy selection) and Figure 4 (active policy iteration).

pub mod fig23;
pub mod fig4;
