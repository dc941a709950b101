//! Control: seat controllers on the sampled interface of [`crate::simulation::controller`].

pub mod laws;
