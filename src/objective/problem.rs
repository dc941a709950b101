//! The problem every optimiser sees (paper §3, eq. 13–17;
//! docs/design.md#7-decision-variables-and-penalties to #9-optimisers): a signal model — dimension,
//! bounds, start point, the sampled signal a(x) and its Jacobian, the criterion's form, the penalty
//! weights and cost accounting. The criterion, its penalised value (eq. 15) and the yardstick Ω_ref
//! (eq. 22) follow from these and are provided, defined once here.
//!
//! This file knows nothing of vehicles: an optimiser (or a test) can implement
//! [`Objective`] for any problem whose criterion is a [`CriterionForm`] of a sampled signal.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::criteria;
use super::penalty::{penalty, PenaltySettings};
use super::SettingsError;
use crate::error::SimulationError;

/// Errors of an objective evaluation.
#[derive(Debug, Error)]
pub enum ObjectiveError {
    /// x has the wrong length.
    #[error("x has {got} values, the problem has {expected} variables")]
    Dimension {
        /// Variables of the problem.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A value lies outside its bounds where the caller required feasibility.
    #[error("variable {name} = {value} is outside its bounds [{lower}, {upper}]")]
    OutOfBounds {
        /// Variable name.
        name: String,
        /// Given value.
        value: f64,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The simulation behind the objective failed.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// A setting of the objective was refused.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// Any other invalid request.
    #[error("{0}")]
    Invalid(String),
}

/// A criterion as a function of the sampled signal a (docs/design.md#8-criteria), in the structure
/// that a convex model (SCP) needs.
///
/// `weights` are the trapezoidal quadrature weights of the samples (∫ f dt ≈ Σ w_k f_k) and
/// `extrema` the indices of the dominant extrema (one per lobe, n_e largest |a|).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum CriterionForm {
    /// Ω1 = c Σ_{i ∈ extrema} a_i² (eq. 16).
    Omega1 {
        /// Weight C.
        c: f64,
    },
    /// Ω2 = (c / t_e) (Σ_k w_k a_k⁴)^{1/4} (eq. 17, exactly as the paper writes it).
    Omega2 {
        /// Weight C.
        c: f64,
        /// Duration t_e, s.
        duration: f64,
    },
    /// Ω_ref = (1/t_e) Σ_k w_k a_k² + Σ_{i ∈ extrema} |a_i| (eq. 22).
    OmegaRef {
        /// Duration t_e, s.
        duration: f64,
    },
    /// Mean square (1/t_e) Σ_k w_k a_k² (a smooth least-squares criterion).
    MeanSquare {
        /// Duration t_e, s.
        duration: f64,
    },
}

impl CriterionForm {
    /// Value of the criterion for signal `a` with quadrature `weights` and frozen `extrema`.
    pub fn evaluate(&self, a: &[f64], weights: &[f64], extrema: &[usize]) -> f64 {
        match *self {
            CriterionForm::Omega1 { c } => criteria::omega1(a, extrema, c),
            CriterionForm::Omega2 { c, duration } => criteria::omega2(a, weights, c, duration),
            CriterionForm::OmegaRef { duration } => {
                criteria::omega_ref(a, weights, extrema, duration)
            }
            CriterionForm::MeanSquare { duration } => criteria::mean_square(a, weights, duration),
        }
    }

    /// Whether the criterion uses the dominant extrema.
    pub fn uses_extrema(&self) -> bool {
        matches!(
            self,
            CriterionForm::Omega1 { .. } | CriterionForm::OmegaRef { .. }
        )
    }
}

/// The sampled signal a(x) with what scores it: quadrature weights, dominant extrema and
/// the duration t_e.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledSignal {
    /// a(x), one value per sample.
    pub values: Vec<f64>,
    /// Trapezoidal quadrature weights of the samples (∫ f dt ≈ Σ w_k f_k).
    pub weights: Vec<f64>,
    /// Indices of the dominant extrema of `values` (one per lobe, n_e largest |a|).
    pub extrema: Vec<usize>,
    /// Duration t_e of the signal, s.
    pub duration: f64,
}

impl SampledSignal {
    /// The criterion `form` of this signal.
    pub fn criterion(&self, form: &CriterionForm) -> f64 {
        form.evaluate(&self.values, &self.weights, &self.extrema)
    }

    /// Ω_ref (eq. 22) of this signal.
    pub fn omega_ref(&self) -> f64 {
        criteria::omega_ref(&self.values, &self.weights, &self.extrema, self.duration)
    }
}

/// The signal at x with its Jacobian and the data that freeze the criterion's structure.
#[derive(Clone, Debug)]
pub struct Linearisation {
    /// Sampled signal a(x), one value per sample.
    pub signal: Vec<f64>,
    /// ∂a/∂x: one row per sample, one column per variable.
    pub jacobian: DMatrix<f64>,
    /// Quadrature weights of the samples.
    pub weights: Vec<f64>,
    /// Indices of the dominant extrema of `signal`.
    pub extrema: Vec<usize>,
}

/// Cost spent so far by an objective.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    /// Full simulations equivalent (a run restarted at t_{i−1} counts the fraction of t_e it covers).
    pub simulation_equivalents: f64,
    /// CPU seconds of all threads the objective's work used.
    pub cpu_seconds: f64,
}

/// An optimisation problem over a box: the common interface of every optimiser.
///
/// An implementation is a signal model: it gives the sampled signal a(x) (with its
/// quadrature and dominant extrema), its Jacobian, the criterion's [`CriterionForm`] and
/// the penalty weights. The criterion, the penalised criterion (eq. 15) and Ω_ref (eq. 22)
/// are provided from these, so every problem scores and penalises the same way.
///
/// Implementations count their own cost ([`Objective::cost`]) so that budgets are
/// accounted for in one place. All methods take `&self`; implementations use interior
/// mutability (atomics, mutexes) for their counters and must be `Sync`.
pub trait Objective: Sync {
    /// Number of decision variables.
    fn dimension(&self) -> usize;
    /// Lower bounds, one per variable.
    fn lower_bounds(&self) -> &[f64];
    /// Upper bounds, one per variable.
    fn upper_bounds(&self) -> &[f64];
    /// Start point (the reference design).
    fn start(&self) -> Vec<f64>;
    /// Names of the variables (for messages and files).
    fn variable_names(&self) -> Vec<String> {
        (0..self.dimension())
            .map(|i| format!("x{}", i + 1))
            .collect()
    }
    /// The criterion's structure as a function of the signal.
    fn form(&self) -> CriterionForm;
    /// Sampled signal a(x) with its weights, dominant extrema and duration (x may lie
    /// outside the bounds).
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError>;
    /// Signal, Jacobian ∂a/∂x, quadrature weights and dominant extrema at x.
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError>;
    /// Weights C₁, C₂ of the exterior penalty (eq. 15).
    fn penalty_settings(&self) -> PenaltySettings;
    /// Cost spent so far.
    fn cost(&self) -> Cost;

    /// Unpenalised criterion at x: the form of the signal (x may lie outside the bounds).
    fn value(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(self.signal(x)?.criterion(&self.form()))
    }

    /// The criterion at the projection of x onto the box plus the exterior exponential
    /// penalty of x (eq. 15), so that no signal is computed with out-of-box (e.g. negative,
    /// unphysical) parameters; equal to [`Objective::value`] inside the box.
    fn penalised_value(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        if x.len() != self.dimension() {
            return Err(ObjectiveError::Dimension {
                expected: self.dimension(),
                got: x.len(),
            });
        }
        let (lo, hi) = (self.lower_bounds(), self.upper_bounds());
        let clamped: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v.clamp(lo[i], hi[i]))
            .collect();
        Ok(self.value(&clamped)? + penalty(x, lo, hi, &self.penalty_settings()))
    }

    /// The yardstick Ω_ref (eq. 22) at x, whatever criterion is minimised.
    fn omega_ref(&self, x: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(self.signal(x)?.omega_ref())
    }

    /// Structured points of the problem's own (for the seat: the constant seats of a grid
    /// over the bounds), which a method may screen on a cheap model for a global start.
    /// None by default.
    fn candidates(&self) -> Vec<Vec<f64>> {
        Vec::new()
    }

    /// A cheap model of the same problem (same variables, bounds and form) whose signal equals this
    /// one's at `anchor`, for multi-fidelity methods
    /// (docs/design.md#12-multi-fidelity-optimisation); its cost is also counted in this problem's
    /// [`Objective::cost`]. `None` (the default): none exists.
    fn low_fidelity(
        &self,
        anchor: &[f64],
    ) -> Option<Result<Box<dyn Objective + '_>, ObjectiveError>> {
        let _ = anchor;
        None
    }
}
