//! Control: seat controllers on the sampled interface of [`crate::simulation::controller`]
//! (docs/control.md): the causal laws, and the controllers that use the road preview with
//! what they are built from.

pub mod build;
pub mod decoupled_loop;
pub mod floor;
pub mod identify;
pub mod laws;
pub mod lqr;
pub mod mpc;
pub mod qp;
pub mod seat_prediction;
