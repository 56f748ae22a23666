//! Environments: the chain walk (docs/chain-walk.md §2) and the ball-batting robot (docs/batting-scene.md §3).

#[cfg(feature = "physics")]
pub mod batting;
pub mod chain_walk;
