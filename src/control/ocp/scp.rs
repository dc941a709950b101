//! Sequential convex programming on the transcribed optimal-control problem (the SCP of
//! docs/design.md#9-optimisers
//!  applied to the fine-resolution seat problem): at each dynamically feasible iterate,
//! linearise the RK4 step maps and the bilinear output exactly, solve the sparse conic
//! subproblem with Clarabel within an ℓ∞ trust region on controls and states, re-simulate
//! the trial, and accept it by the ratio of actual to predicted decrease.
//!
//! First-order check: for a composite criterion h(a(x)) with h convex (Ω1, Ω2, Ω_ref) and a
//! smooth, x is (Clarke) stationary on the box iff Δ = 0 minimises the convex model
//! h(a + a'Δ) over the box ∩ any ℓ∞ ball; [`criticality`] measures the model's decrease over
//! a small ball, (f − min m_r)/f, which is zero exactly at such a point.

use serde::{Deserialize, Serialize};

use super::transcription::{Trajectory, Transcription};
use crate::optimise::scp_model::ClarabelLimits;
use crate::optimise::trust_region::TrustRegion;

/// SCP settings (defaults in brackets); radii in scaled units (controls: the box width;
/// states: the trajectory's largest |z − z₀| and |ż|).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScpSettings {
    /// The trust region on the controls (initial radius 0.1, largest 1, smallest 1e-4; the
    /// shared ratio test and radius update otherwise).
    pub trust_region: TrustRegion,
    /// State radius per unit of control radius (2).
    pub state_radius_factor: f64,
    /// Iteration limit: subproblems solved (60).
    pub max_iterations: usize,
    /// The run stops when the model predicts less than this times f (1e-6).
    pub relative_tolerance: f64,
    /// Clarabel's iteration limit per subproblem (200).
    pub clarabel_max_iter: u32,
    /// Clarabel's gap and feasibility tolerance (1e-9).
    pub clarabel_tolerance: f64,
}

impl Default for ScpSettings {
    fn default() -> Self {
        ScpSettings {
            trust_region: TrustRegion {
                initial_radius: 0.1,
                max_radius: 1.0,
                min_radius: 1e-4,
                ..TrustRegion::default()
            },
            state_radius_factor: 2.0,
            max_iterations: 60,
            relative_tolerance: 1e-6,
            clarabel_max_iter: 200,
            clarabel_tolerance: 1e-9,
        }
    }
}

impl ScpSettings {
    fn limits(&self) -> ClarabelLimits {
        ClarabelLimits {
            max_iter: self.clarabel_max_iter,
            tolerance: self.clarabel_tolerance,
        }
    }

    /// Checks every field, naming it and its value.
    pub fn validate(&self) -> Result<(), String> {
        const NAME: &str = "optimal-control SCP";
        self.trust_region
            .validate(NAME)
            .map_err(|e| e.to_string())?;
        let bad = |field: &str, v: f64, why: &str| Err(format!("{NAME}: {field} = {v}: {why}"));
        if !(self.state_radius_factor > 0.0 && self.state_radius_factor.is_finite()) {
            return bad(
                "state_radius_factor",
                self.state_radius_factor,
                "must be > 0",
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "must be >= 1");
        }
        if !(self.relative_tolerance > 0.0 && self.relative_tolerance.is_finite()) {
            return bad("relative_tolerance", self.relative_tolerance, "must be > 0");
        }
        if self.clarabel_max_iter == 0 {
            return bad("clarabel_max_iter", 0.0, "must be >= 1");
        }
        if !(self.clarabel_tolerance > 0.0 && self.clarabel_tolerance < 1.0) {
            return bad(
                "clarabel_tolerance",
                self.clarabel_tolerance,
                "must lie in (0, 1)",
            );
        }
        Ok(())
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// The model predicts less than the relative tolerance.
    Converged,
    /// The radius fell below its minimum.
    Radius,
    /// The iteration limit.
    Iterations,
}

/// The outcome of one SCP run.
#[derive(Clone, Debug)]
pub struct ScpOutcome {
    /// The best (last accepted) trajectory.
    pub best: Trajectory,
    /// Criterion after each accepted step, starting with the start point's.
    pub history: Vec<f64>,
    /// Subproblems solved.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
    /// Notes from Clarabel (reduced-accuracy solves).
    pub notes: Vec<String>,
}

/// Runs SCP on `problem` from controls `x0`.
pub fn run(problem: &Transcription<'_>, x0: &[f64], s: &ScpSettings) -> Result<ScpOutcome, String> {
    s.validate()?;
    let tr = &s.trust_region;
    let mut traj = problem.trajectory(x0)?;
    let mut lin = problem.linearise(&traj);
    let mut history = vec![traj.value];
    let mut notes = Vec::new();
    let mut radius = tr.initial_radius;
    let mut stop = Stop::Iterations;
    let mut iterations = 0;
    while iterations < s.max_iterations {
        iterations += 1;
        let step = match problem.step(
            &traj,
            &lin,
            (radius, radius * s.state_radius_factor),
            s.limits(),
        ) {
            Ok(step) => step,
            Err(why) => {
                // A subproblem Clarabel does not solve shrinks the radius, as a rejected trial.
                notes.push(format!("radius {radius:.3e}: {why}; radius shrunk"));
                radius = tr.shrunk(radius);
                if tr.collapsed(radius) {
                    stop = Stop::Radius;
                    break;
                }
                continue;
            }
        };
        notes.extend(step.note.clone());
        let predicted = traj.value - step.model;
        if predicted <= s.relative_tolerance * traj.value.abs() {
            stop = Stop::Converged;
            break;
        }
        let trial = problem.trajectory(&step.x)?;
        let rho = TrustRegion::ratio(traj.value, trial.value, predicted);
        let update = tr.update(radius, rho, step.at_radius);
        if update.accepted {
            traj = trial;
            lin = problem.linearise(&traj);
            history.push(traj.value);
        }
        radius = update.radius;
        if update.collapsed {
            stop = Stop::Radius;
            break;
        }
    }
    Ok(ScpOutcome {
        best: traj,
        history,
        iterations,
        stop,
        notes,
    })
}

/// The first-order measure (f − min_{|Δ|∞ ≤ r} m(Δ)) / f at `traj` (states unbounded):
/// zero at a stationary point of the problem on the box.
pub fn criticality(
    problem: &Transcription<'_>,
    traj: &Trajectory,
    radius: f64,
    s: &ScpSettings,
) -> Result<f64, String> {
    let lin = problem.linearise(traj);
    let step = problem.step(traj, &lin, (radius, 1e6), s.limits())?;
    Ok((traj.value - step.model) / traj.value.abs().max(f64::MIN_POSITIVE))
}
