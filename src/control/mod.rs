//! The control layer (docs/design.md#15-real-time-control): between `optimise` and `study`,
//! what decides the seat's damping and stiffness over time — the controllers on the
//! simulation's sampled interface ([`laws`]) and the optimal-control problem with its solver
//! ([`ocp`]).

pub mod laws;
pub mod ocp;
