//! Environments: the chain walk (SPEC §2) and the ball-batting robot (SPEC §3).

pub mod batting;
pub mod chain_walk;
