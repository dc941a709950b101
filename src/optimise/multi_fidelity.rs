//! Multi-fidelity trust-region optimisation (docs/design.md#12-multi-fidelity-optimisation) after
//! Alexandrov, Dennis, Lewis & Torczon's first-order model management (Struct. Optim. 15, 1998):
//! each iteration simulates the full model at x_k, takes the problem's low-fidelity model there
//! ([`Objective::low_fidelity`], whose signal equals the full one at x_k), minimises the corrected
//! cheap model ([`CorrectedModel`]) within the box ∩ an ℓ∞ trust region (inner Gauss–Newton box-QP
//! steps for the smooth Ω2, an inner SCP run otherwise), and accepts the trial by ρ = actual /
//! predicted decrease of the full criterion, updating the radius as SCP does.
//!
//! At the first step the cheap model is also screened at the problem's candidate points
//! ([`Objective::candidates`]: for the seat, constant seats over the bounds) and minimised from the
//! best of them; the lower of the two minima is the trial (a global start bought with cheap
//! simulations: the landscapes have several basins,
//! docs/design.md#11-certified-optima-and-the-benchmark-protocol).
//!
//! Two phases. Zeroth order (one full simulation per step): the cheap model as it is. Once a
//! step decreases the full criterion by less than `stall_tolerance`·|f| (or predicts nothing),
//! first order for the rest of the run: at each iterate the full Jacobian (the problem's
//! restarted finite differences) and the cheap one give the correction J_full − J_low, so the
//! corrected model matches the full criterion's value and gradient at x_k, and the method is
//! Alexandrov et al.'s, which converges to a stationary point of the full model. The run stops
//! when that model predicts a decrease below `relative_decrease_tolerance`·|f| or the radius
//! falls below `min_radius`. Every reported value is a full simulation's.

use super::corrected_model::{CorrectedModel, Shift};
use super::error::positive;
use super::inner_newton::{self, InnerLimits};
use super::trust_region::TrustRegion;
use super::{
    Budget, Evaluator, Executor, Halt, OptimiseError, Optimiser, Scp, Solver, Termination,
};
use crate::objective::{Objective, ObjectiveError};

const NAME: &str = "multi-fidelity";

/// Multi-fidelity settings (the method itself: it implements [`Optimiser`]). Radii in scaled
/// units (1 = the whole box).
#[derive(Clone, Debug, PartialEq)]
pub struct MultiFidelity {
    /// The trust region (its defaults; an initial radius of 1, the whole box: the cheap
    /// model holds over it far better than a linearisation).
    pub trust_region: TrustRegion,
    /// The zeroth-order phase ends at a step that decreases f by less than this times |f|.
    /// Default 1e-3.
    pub stall_tolerance: f64,
    /// The run stops when the first-order model predicts less than this times |f|. Default 1e-6.
    pub relative_decrease_tolerance: f64,
    /// Iteration limit of each inner run on the cheap model (Gauss–Newton steps for Ω2
    /// and the mean square, SCP iterations otherwise). Default 25.
    pub inner_iterations: usize,
    /// Budget of each inner run in the cheap model's simulation-equivalents. Default 1.
    pub inner_budget: f64,
    /// At the first step, also screen the problem's candidate points
    /// ([`Objective::candidates`], for the seat the constant seats of a grid) on the cheap
    /// model and minimise it from the best of them too, keeping whichever trial the model
    /// predicts lower: a global start that costs cheap simulations only. Default true.
    pub screen_candidates: bool,
}

impl Default for MultiFidelity {
    fn default() -> Self {
        MultiFidelity {
            trust_region: TrustRegion::default(),
            stall_tolerance: 1e-3,
            relative_decrease_tolerance: 1e-6,
            inner_iterations: 25,
            inner_budget: 1.0,
            screen_candidates: true,
        }
    }
}

impl MultiFidelity {
    /// Checks every setting and their order (min ≤ initial ≤ max radius, η1 ≤ shrink < grow).
    pub fn validate(&self) -> Result<(), OptimiseError> {
        self.trust_region.validate(NAME)?;
        positive(NAME, "stall_tolerance", self.stall_tolerance)?;
        let tol = self.relative_decrease_tolerance;
        positive(NAME, "relative_decrease_tolerance", tol)?;
        positive(NAME, "inner_budget", self.inner_budget)?;
        if self.inner_iterations == 0 {
            return Err(OptimiseError::setting(
                NAME,
                "inner_iterations",
                0,
                "must be >= 1",
            ));
        }
        Ok(())
    }

    /// With the first step's screening of the problem's candidates on (`flag` = 1) or off
    /// (0), as a number because settings files give numbers.
    pub fn with_screen_candidates(mut self, flag: f64) -> Result<Self, OptimiseError> {
        if flag != 0.0 && flag != 1.0 {
            let why = "must be 0 (off) or 1 (on)";
            return Err(OptimiseError::setting(NAME, "screen_candidates", flag, why));
        }
        self.screen_candidates = flag == 1.0;
        Ok(self)
    }

    /// With initial trust radius `r` (scaled units).
    pub fn with_initial_radius(mut self, r: f64) -> Result<Self, OptimiseError> {
        self.trust_region.initial_radius = r;
        self.validate().map(|()| self)
    }

    /// With the stall tolerance that ends the zeroth-order phase.
    pub fn with_stall_tolerance(mut self, tol: f64) -> Result<Self, OptimiseError> {
        self.stall_tolerance = tol;
        self.validate().map(|()| self)
    }

    /// With relative predicted-decrease tolerance `tol` of the first-order phase.
    pub fn with_relative_decrease_tolerance(mut self, tol: f64) -> Result<Self, OptimiseError> {
        self.relative_decrease_tolerance = tol;
        self.validate().map(|()| self)
    }
}

impl Optimiser for MultiFidelity {
    fn name(&self) -> &'static str {
        NAME
    }

    fn solver(&self) -> Result<Box<dyn Solver>, OptimiseError> {
        self.validate()?;
        Ok(Box::new(MultiFidelityState {
            radius: self.trust_region.initial_radius,
            settings: self.clone(),
            first_order: false,
            screened: !self.screen_candidates,
            current: None,
        }))
    }
}

/// The running method: settings, radius, phase and current iterate (x_k, f(x_k)).
struct MultiFidelityState {
    settings: MultiFidelity,
    radius: f64,
    first_order: bool,
    screened: bool,
    current: Option<(Vec<f64>, f64)>,
}

/// An error of the objective layer from an error of a nested run.
fn nested(e: OptimiseError) -> ObjectiveError {
    match e {
        OptimiseError::Objective(e) => e,
        other => ObjectiveError::Invalid(format!("inner run on the cheap model: {other}")),
    }
}

impl MultiFidelityState {
    /// The cheap model at x (the problem's; counted).
    fn cheap<'a>(ev: &mut Evaluator<'a, '_>, x: &[f64]) -> Result<Box<dyn Objective + 'a>, Halt> {
        let problem = ev.problem();
        ev.counted(|| {
            problem.low_fidelity(x).unwrap_or_else(|| {
                Err(ObjectiveError::Invalid(
                    "multi-fidelity needs a problem with a low-fidelity model".into(),
                ))
            })
        })
    }

    /// The first-order correction J_full − J_low at x (one full linearisation).
    fn shift(ev: &mut Evaluator<'_, '_>, cheap: &dyn Objective, x: &[f64]) -> Result<Shift, Halt> {
        let (full, _) = ev.linearise(x)?;
        let low = ev.counted(|| cheap.linearise(x))?;
        Ok(Shift {
            matrix: full.jacobian - low.jacobian,
            n_e: full.extrema.len(),
        })
    }

    /// Minimises the corrected model from x: Gauss–Newton steps for the smooth criteria,
    /// an inner SCP run for the others; (trial, model value).
    fn inner(
        &self,
        ev: &mut Evaluator<'_, '_>,
        model: &CorrectedModel<'_>,
    ) -> Result<(Vec<f64>, f64), Halt> {
        let s = &self.settings;
        if inner_newton::handles(&model.form()) {
            let widths = ev.scaling().widths();
            let limits = InnerLimits {
                iterations: s.inner_iterations,
                min_radius: 1e-2 * s.trust_region.min_radius,
            };
            return ev.counted(|| inner_newton::minimise(model, &widths, limits));
        }
        let record = ev.counted(|| {
            let exec = Executor::new(Budget::simulations(s.inner_budget))
                .with_max_iterations(s.inner_iterations)
                .map_err(nested)?;
            exec.run(&Scp::default(), model, &mut []).map_err(nested)
        })?;
        Ok((record.x_best, record.criterion_best))
    }

    /// The global start of the first step: the candidate with the lowest value of `model`
    /// (counted), and the minimum of the model from there; `None` without candidates.
    fn screen(
        &self,
        ev: &mut Evaluator<'_, '_>,
        model: CorrectedModel<'_>,
    ) -> Result<Option<(Vec<f64>, f64)>, Halt> {
        // Only candidates inside the model's region (the box ∩ the trust region).
        let (lo, hi) = (model.lower_bounds(), model.upper_bounds());
        let inside = |c: &Vec<f64>| (0..c.len()).all(|j| lo[j] <= c[j] && c[j] <= hi[j]);
        let candidates: Vec<Vec<f64>> = ev
            .problem()
            .candidates()
            .into_iter()
            .filter(inside)
            .collect();
        let values = ev.counted(|| {
            candidates
                .iter()
                .map(|c| model.value(c))
                .collect::<Result<Vec<f64>, _>>()
        })?;
        let Some(best) = (0..values.len()).min_by(|&a, &b| values[a].total_cmp(&values[b])) else {
            return Ok(None);
        };
        let model = model.started_at(candidates[best].clone());
        self.inner(ev, &model).map(Some)
    }

    /// Whether trial x_t reached the trust region's boundary in some variable.
    fn hit(&self, ev: &Evaluator<'_, '_>, x: &[f64], trial: &[f64]) -> bool {
        let (u, ut) = (ev.scaling().to_u(x), ev.scaling().to_u(trial));
        let r = self.radius * (1.0 - 1e-6);
        u.iter().zip(&ut).any(|(a, b)| (a - b).abs() >= r)
    }
}

impl Solver for MultiFidelityState {
    fn init(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<(), Halt> {
        let x0 = ev.problem().start();
        let f0 = ev.value(&x0)?;
        self.current = Some((x0, f0));
        Ok(())
    }

    /// One accepted step (trials at the same x_k reuse its cheap model), or the end.
    fn next_iter(&mut self, ev: &mut Evaluator<'_, '_>) -> Result<Option<Termination>, Halt> {
        let Some((x, f)) = self.current.clone() else {
            return Ok(Some(Termination::SolverFailed("not initialised".into())));
        };
        if f <= 0.0 {
            return Ok(Some(Termination::Converged("criterion is zero".into())));
        }
        let cheap = Self::cheap(ev, &x)?;
        let mut shift = None;
        loop {
            if self.first_order && shift.is_none() {
                shift = Some(Self::shift(ev, cheap.as_ref(), &x)?);
            }
            let model = CorrectedModel::new(cheap.as_ref(), &x, shift.as_ref(), self.radius, f);
            let (mut trial, mut predicted_value) = self.inner(ev, &model)?;
            if !self.screened {
                self.screened = true;
                if let Some((t, v)) = self.screen(ev, model)? {
                    if v < predicted_value {
                        ev.note(format!(
                            "global start: the cheap model's minimum from the best candidate, \
                             {v:.6e}, below its minimum from x0, {predicted_value:.6e}"
                        ));
                        (trial, predicted_value) = (t, v);
                    }
                }
            }
            let predicted = f - predicted_value;
            if predicted <= self.settings.relative_decrease_tolerance * f.abs() {
                if self.first_order {
                    let why = "the first-order-consistent model predicts no decrease";
                    return Ok(Some(Termination::Converged(why.into())));
                }
                ev.note(format!(
                    "zeroth-order model predicts no decrease at f = {f:.6e}; first order from here"
                ));
                self.first_order = true;
                continue;
            }
            let value = match ev.value(&trial) {
                Err(h) if h.is_simulation_failure() => f64::INFINITY,
                other => other?,
            };
            let rho = TrustRegion::ratio(f, value, predicted);
            if !self.first_order && f - value < self.settings.stall_tolerance * f.abs() {
                ev.note(format!("zeroth-order step stalled at f = {f:.6e} (rho = {rho:.3}); first order from here"));
                self.first_order = true;
            }
            let hit = self.hit(ev, &x, &trial);
            let update = self.settings.trust_region.update(self.radius, rho, hit);
            self.radius = update.radius;
            let stop = update.collapsed.then_some(Termination::StepTolerance);
            if update.accepted {
                self.current = Some((trial, value));
                return Ok(stop);
            }
            if stop.is_some() {
                return Ok(stop);
            }
        }
    }
}
