//! The exponential integrator (docs/design.md#3-tyre, #6-initial-state-and-integration):
//! Cox–Matthews ETDRK4 with the tyres' longitudinal slip damping as its linear part, so the stiff
//! wheel-spin mode (τ = I·V/(CSLIP·R²) ≈ 0.6 ms) is integrated exactly and the ride by what is, for
//! every other component, classical RK4 (with no tyre in contact it *is* RK4).
//!
//! Each tyre is a damper −c g gᵀ q̇ on the generalized velocities (g = J_Cᵀ e_x the
//! direction of its contact point's slip velocity, c = (∂F_x/∂κ) / max(|V_x|, v_min)), so
//! the linear part, frozen at the start of each step, is L = −Ũ G̃ᵀ on the velocities with
//! G̃ = G C^½ and Ũ = A⁻¹ G̃ (rank = number of tyres m). Its matrix functions follow from the
//! m × m symmetric S = G̃ᵀ Ũ: L^k = (−1)^k Ũ S^(k−1) G̃ᵀ gives
//! φ_k(τL) = I/k! − τ Ũ φ_(k+1)(−τS) G̃ᵀ, and φ_(k+1)(−τS) = V φ_(k+1)(−τΛ) Vᵀ from one
//! Jacobi eigendecomposition S = V Λ Vᵀ per step; the operators are applied in that
//! eigenbasis (Û = Ũ V, Ĝ = G̃ V), where they are diagonal. As in `rk4-frozen-mass`, the
//! three later stages of a step reuse the mass matrix A and its factors of the first (a lag of
//! at most one step, ≈ 1e-5 relative on the criteria), which saves a quarter of the work.
//! Plain [`Etdrk4::new`] forms A and L at every step, so each step depends on (t_k, y_k)
//! alone. [`Etdrk4::with_substeps`] (`etdrk4-substeps`, the default integrator) redoes, as
//! substeps, each step in which a tyre's contact jumps to another piece of the road (the sharp
//! bump's corners), and forms A and its factors only at every
//! [`super::integrator::MASS_REFRESH_STEPS`]-th step of the grid and L only then or when a
//! tyre's row of G̃ has drifted by [`LINEAR_PART_DRIFT`]: the criteria stay within 0.06 % of
//! a fine RK4 run at 4 ms steps on both bumps. A run restarted from a stored state at a
//! multiple of the refresh interval reproduces the full run bit for bit. The step loop
//! allocates nothing.
//!
//! One concept per file: [`phi_functions`] (`phi.rs`), the linear part and its functions
//! (`linear_part.rs`), the one-pass projections onto its modes (`projection.rs`) and the
//! integrator (`etdrk4.rs`); the eigensolver is [`super::linalg::jacobi_eigen`].

mod etdrk4;
mod linear_part;
mod phi;
mod projection;

pub use etdrk4::{Etdrk4, CONTACT_EVENT_TURN, LINEAR_PART_DRIFT};
pub use linear_part::slip_mode_rate;
pub use phi::phi_functions;
