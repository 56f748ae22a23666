//! Environments: the chain walk (docs/chain-walk.md §2), the ball-batting robot (docs/batting-scene.md §3)
//! and Lagoudakis & Parr's inverted pendulum (docs/pendulum.md).

#[cfg(feature = "physics")]
pub mod batting;
pub mod chain_walk;
pub mod inverted_pendulum;
