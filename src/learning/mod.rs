//! The learning core (SPEC §1): everything here is generic over [`environment::Environment`].

pub mod basis;
pub mod environment;
pub mod rng;
