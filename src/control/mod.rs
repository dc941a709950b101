//! The control layer (docs/design.md#15-real-time-control): between `optimise` and `study`,
//! what decides the seat's damping and stiffness over time — the optimal-control problem
//! and its solver ([`ocp`]).

pub mod ocp;
