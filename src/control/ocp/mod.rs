//! The seat's optimal-control problem and its solver: [`transcription::Transcription`] is
//! the problem and [`scp::run`] the solver that takes it (acados' split).
//!
//! - **Dynamics**: the seat-decoupled model (docs/design.md#12-multi-fidelity-optimisation),
//!   the 1-DOF seat on a given cabin-floor motion, plus a zeroth-order correction of its
//!   output; collocated by the model's own RK4 step on its time grid.
//! - **Controls** ([`controls::Controls`]): the node values of a d3 linear-spline
//!   schedule (any n_d), or commands held piecewise constant over a control period and
//!   realised through a first-order actuator lag (the realised c, d are lag states: linear
//!   equality rows).
//! - **Cost**: any of the study criteria (Ω1, Ω2, Ω_ref, mean square) in exact convex form of
//!   the linearised output.
//! - **Constraints**: the box of the decision variables; optionally the travel bound
//!   |z_k + δz_k| ≤ z_max at every step (δz a zeroth-order correction, as the output's), as
//!   an exact ℓ∞ penalty so that a start or a linearisation outside the bound stays solvable.
//! - **Horizon**: the floor motion's time grid (its steps, from its initial state).
//!
//! Short horizons: the problem can be posed over a short horizon from a given initial
//! state with a given floor-motion prediction — [`DecoupledSeat::new`] takes any grid, any
//! initial (z, ż) and any floor samples, and the transcription and SCP take it as it is —
//! but it is built for whole manoeuvres (sparse conic programs of thousands of variables,
//! solved to 1e-9 by Clarabel, tens of milliseconds or more each), not for a real-time loop.
//!
//! Nothing here knows of studies: the `study limit` command and the control study call it.
//!
//! [`DecoupledSeat::new`]: crate::simulation::decoupled_seat::DecoupledSeat::new

pub mod controls;
pub mod scp;
pub mod subproblem;
pub mod transcription;

#[cfg(test)]
mod tests;
