//! Sequential convex programming with Clarabel (DESIGN §9): at x_k linearise the sampled
//! signal, minimise the criterion's exact convex form of a + JΔ (see `scp_model`) within the
//! box and an ℓ∞ trust region |Δ_j| ≤ r (scaled units, i.e. r·(hi_j − lo_j) physical), and
//! accept by the ratio of actual to predicted decrease.
//!
//! Each iteration: one subproblem, one `value` at the trial point; an accepted step is then
//! linearised (the next model; the objective reuses the trial's simulation as the base
//! run), a rejected one keeps the current linearisation and only shrinks the radius. A
//! subproblem Clarabel does not solve shrinks the radius and never aborts the run;
//! `AlmostSolved` is accepted with a note in the record.

use nalgebra::DMatrix;

use super::error::{positive, unit_open};
use super::peak_model::Peaks;
use super::scp_model::{self, ClarabelLimits, Subproblem};
use super::{Evaluator, Halt, OptimiseError, Optimiser, Solver, Termination};
use crate::objective::criteria::lobes;
use crate::objective::{CriterionForm, Linearisation};

const NAME: &str = "SCP";

/// SCP settings (the method itself: it implements [`Optimiser`]). Radii in scaled units.
#[derive(Clone, Debug, PartialEq)]
pub struct Scp {
    /// Initial trust radius. Default 1 (the whole box): a rejected trial costs one
    /// simulation and keeps the linearisation, while each accepted step costs a Jacobian
    /// (0.53·n simulation-equivalents on the seat), so starting small only spends
    /// linearisations on steps the radius cut short.
    pub initial_radius: f64,
    /// Largest trust radius (1 covers the whole box). Default 1.
    pub max_radius: f64,
    /// The run stops when the radius falls below this. Default 1e-3.
    pub min_radius: f64,
    /// A step is accepted when ρ exceeds this (η1). Default 0.1.
    pub accept_ratio: f64,
    /// The radius shrinks when ρ is below this. Default 0.25.
    pub shrink_ratio: f64,
    /// The radius grows when ρ exceeds this and the step reached the trust region. Default 0.75.
    pub grow_ratio: f64,
    /// Factor on the radius when it shrinks, in (0, 1). Default 0.5.
    pub shrink_factor: f64,
    /// Factor on the radius when it grows, > 1. Default 2.
    pub grow_factor: f64,
    /// The run stops when the predicted decrease is below this times |Ω(x_k)|. Default 1e-9.
    pub relative_decrease_tolerance: f64,
    /// Clarabel's iteration limit per subproblem. Default 200.
    pub subproblem_max_iter: u32,
    /// Clarabel's gap and feasibility tolerances (absolute and relative) per subproblem,
    /// in (0, 1). Default 1e-10 (Clarabel's own default is 1e-8).
    pub subproblem_tolerance: f64,
}

impl Default for Scp {
    fn default() -> Self {
        Scp {
            initial_radius: 1.0,
            max_radius: 1.0,
            min_radius: 1e-3,
            accept_ratio: 0.1,
            shrink_ratio: 0.25,
            grow_ratio: 0.75,
            shrink_factor: 0.5,
            grow_factor: 2.0,
            relative_decrease_tolerance: 1e-9,
            subproblem_max_iter: 200,
            subproblem_tolerance: 1e-10,
        }
    }
}

impl Scp {
    /// Checks every setting and their order (min ≤ initial ≤ max radius, η1 ≤ shrink < grow).
    pub fn validate(&self) -> Result<(), OptimiseError> {
        positive(NAME, "min_radius", self.min_radius)?;
        positive(NAME, "max_radius", self.max_radius)?;
        if !(self.min_radius <= self.initial_radius && self.initial_radius <= self.max_radius) {
            let why = "must lie in [min_radius, max_radius]";
            return Err(OptimiseError::setting(
                NAME,
                "initial_radius",
                self.initial_radius,
                why,
            ));
        }
        unit_open(NAME, "accept_ratio", self.accept_ratio)?;
        unit_open(NAME, "shrink_ratio", self.shrink_ratio)?;
        unit_open(NAME, "grow_ratio", self.grow_ratio)?;
        if !(self.accept_ratio <= self.shrink_ratio && self.shrink_ratio < self.grow_ratio) {
            let why = "need accept_ratio <= shrink_ratio < grow_ratio";
            return Err(OptimiseError::setting(
                NAME,
                "shrink_ratio",
                self.shrink_ratio,
                why,
            ));
        }
        unit_open(NAME, "shrink_factor", self.shrink_factor)?;
        if !(self.grow_factor > 1.0 && self.grow_factor.is_finite()) {
            return Err(OptimiseError::setting(
                NAME,
                "grow_factor",
                self.grow_factor,
                "must be > 1",
            ));
        }
        positive(
            NAME,
            "relative_decrease_tolerance",
            self.relative_decrease_tolerance,
        )?;
        unit_open(NAME, "subproblem_tolerance", self.subproblem_tolerance)?;
        if self.subproblem_max_iter == 0 {
            return Err(OptimiseError::setting(
                NAME,
                "subproblem_max_iter",
                0,
                "must be >= 1",
            ));
        }
        Ok(())
    }

    /// With initial trust radius `r` (scaled units).
    pub fn with_initial_radius(mut self, r: f64) -> Result<Self, OptimiseError> {
        self.initial_radius = r;
        self.validate().map(|()| self)
    }

    /// With trust radius limits [`min`, `max`] (scaled units).
    pub fn with_radius_limits(mut self, min: f64, max: f64) -> Result<Self, OptimiseError> {
        self.min_radius = min;
        self.max_radius = max;
        self.validate().map(|()| self)
    }

    /// With acceptance threshold η1 = `eta1`.
    pub fn with_accept_ratio(mut self, eta1: f64) -> Result<Self, OptimiseError> {
        self.accept_ratio = eta1;
        self.validate().map(|()| self)
    }

    /// With relative predicted-decrease tolerance `tol`.
    pub fn with_relative_decrease_tolerance(mut self, tol: f64) -> Result<Self, OptimiseError> {
        self.relative_decrease_tolerance = tol;
        self.validate().map(|()| self)
    }
}

impl Optimiser for Scp {
    fn name(&self) -> &'static str {
        NAME
    }

    fn solver(&self) -> Result<Box<dyn Solver>, OptimiseError> {
        self.validate()?;
        Ok(Box::new(ScpState {
            radius: self.initial_radius,
            settings: self.clone(),
            model: None,
            start_value: 0.0,
        }))
    }
}

/// The current iterate with its linearisation.
struct Iterate {
    u: Vec<f64>,
    value: f64,
    lin: Linearisation,
    /// Jacobian in scaled variables.
    ju: DMatrix<f64>,
    /// Lobes of the signal (sample ranges), for the peak model of Ω1 and Ω_ref.
    lobes: Vec<std::ops::Range<usize>>,
}

/// The running method: settings, radius and current iterate.
struct ScpState {
    settings: Scp,
    radius: f64,
    model: Option<Iterate>,
    /// Ω at the start point.
    start_value: f64,
}

impl ScpState {
    /// Linearises at scaled `u`.
    fn linearise(ev: &mut Evaluator<'_, '_>, u: Vec<f64>) -> Result<Iterate, Halt> {
        let x = ev.scaling().to_x(&u);
        let (lin, value) = ev.linearise(&x)?;
        let widths = ev.scaling().widths();
        let mut ju = lin.jacobian.clone();
        for (j, mut col) in ju.column_iter_mut().enumerate() {
            col *= widths[j];
        }
        let lobes = lobes(&lin.signal);
        Ok(Iterate {
            u,
            value,
            lin,
            ju,
            lobes,
        })
    }

    /// Solves the convex subproblem at `it` within the box and the current trust radius.
    fn subproblem(&self, it: &Iterate, form: CriterionForm) -> Result<scp_model::Step, String> {
        let r = self.radius;
        let lower: Vec<f64> = it.u.iter().map(|u| (-r).max(-u)).collect();
        let upper: Vec<f64> = it.u.iter().map(|u| r.min(1.0 - u)).collect();
        let sp = Subproblem {
            form,
            signal: &it.lin.signal,
            jacobian: &it.ju,
            weights: &it.lin.weights,
            peaks: Peaks {
                lobes: &it.lobes,
                count: it.lin.extrema.len(),
            },
            lower: &lower,
            upper: &upper,
            value: it.value.max(1e-12 * self.start_value),
        };
        let limits = ClarabelLimits {
            max_iter: self.settings.subproblem_max_iter,
            tolerance: self.settings.subproblem_tolerance,
        };
        scp_model::solve(&sp, limits)
    }

    /// Shrinks the radius; the termination once it is below the minimum.
    fn shrink(&mut self, why: impl FnOnce() -> Termination) -> Option<Termination> {
        self.radius *= self.settings.shrink_factor;
        (self.radius < self.settings.min_radius).then(why)
    }

    /// The ratio test ρ = actual / predicted decrease, acceptance and radius update.
    fn update(
        &mut self,
        ev: &mut Evaluator<'_, '_>,
        trial: Trial,
    ) -> Result<Option<Termination>, Halt> {
        let Some(it) = self.model.as_ref() else {
            return Ok(Some(Termination::SolverFailed("not initialised".into())));
        };
        let rho = (it.value - trial.value) / trial.predicted;
        let rho = if rho.is_nan() { f64::NEG_INFINITY } else { rho };
        if rho > self.settings.accept_ratio {
            self.model = Some(Self::linearise(ev, trial.u)?);
        }
        if rho < self.settings.shrink_ratio {
            return Ok(self.shrink(|| Termination::StepTolerance));
        }
        if rho > self.settings.grow_ratio && trial.hit {
            self.radius = (self.radius * self.settings.grow_factor).min(self.settings.max_radius);
        }
        Ok(None)
    }
}

/// A trial step: scaled point, its value, the predicted decrease, trust region reached.
struct Trial {
    u: Vec<f64>,
    value: f64,
    predicted: f64,
    hit: bool,
}

impl Solver for ScpState {
    fn init(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<(), Halt> {
        let u0 = ev.scaling().to_u(&ev.problem().start());
        let it = Self::linearise(ev, u0)?;
        self.start_value = it.value;
        self.model = Some(it);
        Ok(())
    }

    fn next_iter(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<Option<Termination>, Halt> {
        let Some(it) = self.model.as_ref() else {
            return Ok(Some(Termination::SolverFailed("not initialised".into())));
        };
        if it.value <= 0.0 {
            return Ok(Some(Termination::Converged("criterion is zero".into())));
        }
        let r = self.radius;
        let step = match self.subproblem(it, ev.problem().form()) {
            Ok(step) => step,
            Err(status) => {
                ev.note(format!("radius {r:.3e}: {status}; radius shrunk"));
                return Ok(self.shrink(|| Termination::SubproblemFailed(status)));
            }
        };
        if let Some(note) = step.note {
            ev.note(format!("radius {r:.3e}: {note}"));
        }
        let predicted = it.value - step.model;
        if predicted <= self.settings.relative_decrease_tolerance * it.value.abs() {
            return Ok(Some(Termination::Converged(
                "predicted decrease below tolerance".into(),
            )));
        }
        let hit = step.delta.iter().any(|d| d.abs() >= r * (1.0 - 1e-6));
        let u: Vec<f64> =
            it.u.iter()
                .zip(&step.delta)
                .map(|(u, d)| (u + d).clamp(0.0, 1.0))
                .collect();
        let value = match ev.value(&ev.scaling().to_x(&u)) {
            Err(h) if h.is_simulation_failure() => f64::INFINITY,
            other => other?,
        };
        self.update(
            ev,
            Trial {
                u,
                value,
                predicted,
                hit,
            },
        )
    }
}
