//! The control layer (docs/control.md): controllers on the sampled interface of
//! `simulation::controller` that use the road preview, and what they are built from.

pub mod build;
pub mod decoupled_loop;
pub mod floor;
pub mod identify;
pub mod lqr;
pub mod mpc;
pub mod qp;
pub mod seat_prediction;
