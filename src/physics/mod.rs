//! Physics: the ODE binding ([`ode_sys`]) and its one safe wrapper (SPEC §3, §4).

pub(crate) mod ode_sys;
