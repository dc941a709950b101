//! Simulation: multibody dynamics (trace and recursive formulations), road and contact, Fiala
//! tyres, drive and steering, equilibrium, RK4 and exponential integrators, signals
//! (docs/design.md#1-multibody-formalism, #3-tyre to #6-initial-state-and-integration).

pub mod actuator;
pub mod any_road;
mod bump;
pub mod contact;
pub mod controlled;
pub mod controller;
mod crba;
pub mod decoupled_seat;
pub mod equilibrium;
pub mod exponential;
pub mod forces;
pub mod integrator;
pub mod linalg;
pub mod manoeuvre;
pub mod random_road;
pub mod recursive;
pub mod road;
pub mod roads;
pub mod seat;
pub mod signals;
pub mod slider;
pub mod spatial;
pub mod trace;
pub mod tyre;
pub mod vehicle;
pub mod workspace;

pub use workspace::Workspace;
