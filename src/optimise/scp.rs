//! Sequential convex programming with Clarabel (docs/design.md#9-optimisers): at x_k linearise the
//! sampled signal, minimise the criterion's exact convex form of a + JΔ (see `scp_model`) within
//! the box and an ℓ∞ trust region |Δ_j| ≤ r (scaled units, i.e. r·(hi_j − lo_j) physical), and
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
use super::trust_region::TrustRegion;
use super::{Evaluator, Halt, OptimiseError, Optimiser, Solver, Termination};
use crate::objective::criteria::lobes;
use crate::objective::{CriterionForm, Linearisation};

const NAME: &str = "SCP";

/// SCP settings (the method itself: it implements [`Optimiser`]). Radii in scaled units.
#[derive(Clone, Debug, PartialEq)]
pub struct Scp {
    /// The trust region (its defaults: initial radius 1, the whole box — a rejected trial
    /// costs one simulation and keeps the linearisation, while each accepted step costs a
    /// Jacobian, 0.53·n simulation-equivalents on the seat, so starting small only spends
    /// linearisations on steps the radius cut short).
    pub trust_region: TrustRegion,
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
            trust_region: TrustRegion::default(),
            relative_decrease_tolerance: 1e-9,
            subproblem_max_iter: 200,
            subproblem_tolerance: 1e-10,
        }
    }
}

impl Scp {
    /// Checks every setting and their order (min ≤ initial ≤ max radius, η1 ≤ shrink < grow).
    pub fn validate(&self) -> Result<(), OptimiseError> {
        self.trust_region.validate(NAME)?;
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
        self.trust_region.initial_radius = r;
        self.validate().map(|()| self)
    }

    /// With trust radius limits [`min`, `max`] (scaled units).
    pub fn with_radius_limits(mut self, min: f64, max: f64) -> Result<Self, OptimiseError> {
        self.trust_region.min_radius = min;
        self.trust_region.max_radius = max;
        self.validate().map(|()| self)
    }

    /// With acceptance threshold η1 = `eta1`.
    pub fn with_accept_ratio(mut self, eta1: f64) -> Result<Self, OptimiseError> {
        self.trust_region.accept_ratio = eta1;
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
            radius: self.trust_region.initial_radius,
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
        let tr = &self.settings.trust_region;
        self.radius = tr.shrunk(self.radius);
        tr.collapsed(self.radius).then(why)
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
        let rho = TrustRegion::ratio(it.value, trial.value, trial.predicted);
        let update = self
            .settings
            .trust_region
            .update(self.radius, rho, trial.hit);
        if update.accepted {
            self.model = Some(Self::linearise(ev, trial.u)?);
        }
        self.radius = update.radius;
        Ok(update.collapsed.then_some(Termination::StepTolerance))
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
