//! The control layer (docs/design.md#15-real-time-control): between `optimise` and `study`,
//! what decides the seat's damping and stiffness over time — the controllers on the
//! simulation's sampled interface ([`laws`], and the preview controllers [`lqr`] and [`mpc`]
//! with their floor forecasts — [`floor`] from the road preview, [`measured_floor`] from the
//! measured floor alone — built by name in [`build`]) and the optimal-control problem
//! with its solver ([`ocp`]), and the learned [`policy`].

pub mod build;
pub mod decoupled_loop;
pub mod floor;
pub mod identify;
pub mod laws;
pub mod lqr;
pub mod measured_floor;
pub mod mpc;
pub mod ocp;
pub mod policy;
pub mod qp;
pub mod seat_prediction;
