//! Objectives of the robustness designs (docs/design.md#13-robustness-and-real-time-alternatives,
//! paper eq. 15–17, 22): the gains of a semi-active law on a passive seat, seen by the project's
//! optimisers (the time schedule's warm start from the passive optimum is
//! `study::starts::StartedAt`).

use std::sync::Mutex;

use crate::objective::penalty::PenaltySettings;
use crate::objective::{
    Cost, CriterionForm, CriterionKind, Linearisation, Objective, ObjectiveError, SampledSignal,
    Scoring,
};
use crate::simulation::manoeuvre::Manoeuvre;
use crate::simulation::seat::{SeatSchedule, SemiActiveDamping};
use crate::simulation::signals::col;

/// Which gains of [`SemiActiveDamping`] are the variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GainSet {
    /// g_sky.
    Sky,
    /// g_ground.
    Ground,
    /// g_sky and g_ground.
    Both,
}

/// Upper bound of every gain, N·s/m.
pub const MAX_GAIN: f64 = 8000.0;

/// The gains of a semi-active law on the passive seat (c, d₀), minimising `criterion` on the
/// manoeuvre; start: zero gains (the passive seat itself).
pub struct GainObjective<'m> {
    manoeuvre: &'m Manoeuvre<'m>,
    passive: (f64, f64),
    damping_bounds: (f64, f64),
    set: GainSet,
    criterion: CriterionKind,
    scoring: Scoring,
    lower: Vec<f64>,
    upper: Vec<f64>,
    penalty: PenaltySettings,
    cost: Mutex<Cost>,
}

impl<'m> GainObjective<'m> {
    /// The objective; `passive` = (c, d₀), the law clipped to `damping_bounds`.
    pub fn new(
        manoeuvre: &'m Manoeuvre<'m>,
        passive: (f64, f64),
        damping_bounds: (f64, f64),
        set: GainSet,
        criterion: CriterionKind,
    ) -> Result<Self, ObjectiveError> {
        let n = if set == GainSet::Both { 2 } else { 1 };
        let mut obj = Self {
            manoeuvre,
            passive,
            damping_bounds,
            set,
            criterion,
            scoring: Scoring::paper(&manoeuvre.grid),
            lower: vec![0.0; n],
            upper: vec![MAX_GAIN; n],
            penalty: PenaltySettings { c1: 0.0, c2: 10.0 },
            cost: Mutex::new(Cost::default()),
        };
        let start_value = obj.value(&vec![0.0; n])?;
        obj.penalty = PenaltySettings::from_reference(start_value);
        *obj.cost.lock().expect("cost lock") = Cost::default();
        Ok(obj)
    }

    /// The law at gains x.
    pub fn law(&self, x: &[f64]) -> SemiActiveDamping {
        let (sky_gain, ground_gain) = match self.set {
            GainSet::Sky => (x[0], 0.0),
            GainSet::Ground => (0.0, x[0]),
            GainSet::Both => (x[0], x[1]),
        };
        SemiActiveDamping {
            sky_gain,
            ground_gain,
            bounds: self.damping_bounds,
        }
    }
}

impl Objective for GainObjective<'_> {
    fn dimension(&self) -> usize {
        self.lower.len()
    }
    fn lower_bounds(&self) -> &[f64] {
        &self.lower
    }
    fn upper_bounds(&self) -> &[f64] {
        &self.upper
    }
    fn start(&self) -> Vec<f64> {
        vec![0.0; self.dimension()]
    }
    fn form(&self) -> CriterionForm {
        self.scoring.form(self.criterion)
    }
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        if x.len() != self.dimension() {
            return Err(ObjectiveError::Dimension {
                expected: self.dimension(),
                got: x.len(),
            });
        }
        let seat =
            SeatSchedule::constant(self.passive.0, self.passive.1).with_semi_active(self.law(x));
        let run = self.manoeuvre.simulate(&seat)?;
        let mut c = self.cost.lock().expect("cost lock");
        c.simulation_equivalents += 1.0;
        c.cpu_seconds += run.cpu_seconds;
        Ok(self.scoring.sampled(run.signals.column(col::SEAT_ACC)))
    }
    fn penalty_settings(&self) -> PenaltySettings {
        self.penalty
    }
    fn linearise(&self, _x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        Err(ObjectiveError::Invalid(
            "the semi-active gains have no Jacobian: use a derivative-free optimiser".into(),
        ))
    }
    fn cost(&self) -> Cost {
        *self.cost.lock().expect("cost lock")
    }
}
