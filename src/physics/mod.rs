//! Physics: the ODE binding (`ode_sys`), its one safe wrapper ([`sim`]) and the canonical
//! ball-batting scene ([`scene`], parameterised by [`scene_config`]) (docs/batting-scene.md §3, §3.1, docs/choices.md §4), with the
//! bound that lets ball and pin leave the dynamics ([`reach`]) and the tally of what each sub-step
//! simulated ([`phases`]).

pub(crate) mod ode_sys;
pub mod phases;
pub mod reach;
pub mod scene;
pub mod scene_config;
pub mod sim;
