//! The admissible semi-active limit of one manoeuvre and criterion: the optimum over every
//! command history that a real seat could follow — (c, d) commanded once per control period
//! T_c, held, and realised through the first-order actuator lag of the controllers — with the
//! seat's travel within its end stops, on the full vehicle (the multi-fidelity loop of
//! [`super::replay`] around the transcribed problem of [`crate::control::ocp`]).
//!
//! [`admissible_limit`] is the entry point for any manoeuvre (either bump, a scaled or swept
//! bump, a CSV road; any speed and driver mass): it returns J_limit, the command schedule
//! that reaches it and the seat's largest travel. Its manoeuvre's step must divide T_c; the
//! limit study uses [`limit_manoeuvre_settings`] (frozen-mass RK4 at 1.25 ms, four steps per
//! 5 ms period).

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::cases::pick;
use super::replay::{full_run, posed_loop, Posing, Round, TravelLimit};
use crate::control::ocp::controls::Controls;
use crate::control::ocp::scp::ScpSettings;
use crate::model::Model;
use crate::objective::variables::VariableSet;
use crate::objective::{CriterionKind, Metrics, Objective, SeatObjective};
use crate::simulation::controller::SeatCommand;
use crate::simulation::integrator::IntegratorKind;
use crate::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings, RK4_STEP};
use crate::simulation::seat::SeatSchedule;
use crate::study::case::case_settings;
use crate::study::error::{Result, StudyError};

/// Settings of the admissible limit (defaults in brackets).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdmissibleSettings {
    /// The end stops' free travel, m, where the vehicle has none (0.075; a vehicle with
    /// `[seat.end_stops]` gives its own): no kept schedule's full-model travel exceeds it.
    pub end_stop_travel: f64,
    /// The transcription's travel bound lies this far inside the end stops, m (0.0005): room
    /// for the decoupled model's travel error.
    pub travel_margin: f64,
    /// Penalty weight of the travel bound (100: exceeding the bound by 1 % of it costs the
    /// start's criterion once over).
    pub travel_penalty: f64,
    /// Control period T_c, s (0.005): one command per period, held.
    pub control_period: f64,
    /// The actuator's first-order time constant τ, s (0.010), as the controllers'.
    pub actuator_time_constant: f64,
    /// SCP on the transcription (its defaults).
    pub scp: ScpSettings,
    /// Multi-fidelity rounds at most (4).
    pub rounds: usize,
    /// A round that improves the full model by less than this (relative) ends the loop (1e-4).
    pub tolerance: f64,
}

impl Default for AdmissibleSettings {
    fn default() -> Self {
        AdmissibleSettings {
            end_stop_travel: 0.075,
            travel_margin: 5e-4,
            travel_penalty: 100.0,
            control_period: 5e-3,
            actuator_time_constant: 10e-3,
            scp: ScpSettings::default(),
            rounds: 4,
            tolerance: 1e-4,
        }
    }
}

impl AdmissibleSettings {
    /// Checks every field: positive lengths and times, a margin inside the travel.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, value: f64, why: &str| {
            Err(StudyError::Input(format!(
                "admissible limit: {field} = {value}: {why}"
            )))
        };
        for (field, v) in [
            ("end_stop_travel", self.end_stop_travel),
            ("control_period", self.control_period),
            ("actuator_time_constant", self.actuator_time_constant),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(field, v, "must be a finite value > 0");
            }
        }
        if !(self.travel_margin >= 0.0 && self.travel_margin < self.end_stop_travel) {
            return bad(
                "travel_margin",
                self.travel_margin,
                "must lie in [0, end_stop_travel)",
            );
        }
        if !(self.travel_penalty > 0.0 && self.travel_penalty.is_finite()) {
            return bad("travel_penalty", self.travel_penalty, "must be > 0");
        }
        if !(self.tolerance >= 0.0) {
            return bad("tolerance", self.tolerance, "must be >= 0");
        }
        self.scp.validate().map_err(StudyError::Input)
    }

    /// The end stops' free travel on `model`, m: its own stops', else `end_stop_travel`.
    pub fn end_stops(&self, model: &Model) -> f64 {
        model
            .seat
            .as_ref()
            .and_then(|s| s.end_stops)
            .map_or(self.end_stop_travel, |e| e.travel)
    }

    /// The travel bound of the loop on `model`.
    pub fn travel(&self, model: &Model) -> TravelLimit {
        TravelLimit {
            end_stops: self.end_stops(model),
            margin: self.travel_margin,
            penalty_weight: self.travel_penalty,
        }
    }
}

/// The limit's manoeuvre settings: frozen-mass RK4 at 1.25 ms (four steps per 5 ms control
/// period), `duration` s, the default bump placement.
pub fn limit_manoeuvre_settings(duration: f64) -> ManoeuvreSettings {
    ManoeuvreSettings {
        duration,
        step: RK4_STEP,
        integrator: IntegratorKind::Rk4FrozenMass,
        ..ManoeuvreSettings::default()
    }
}

/// Commands held piecewise constant: command j from `j · period` to `(j + 1) · period`,
/// realised through a first-order lag of `time_constant` from rest at the first command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandSchedule {
    /// Control period T_c, s.
    pub period: f64,
    /// The actuator's time constant τ, s.
    pub time_constant: f64,
    /// Damping commands, N·s/m.
    pub damping: Vec<f64>,
    /// Stiffness commands, N/m.
    pub stiffness: Vec<f64>,
}

impl CommandSchedule {
    /// The command of the period that contains `time` (the last one after the end).
    pub fn command(&self, time: f64) -> SeatCommand {
        let j = ((time / self.period + 1e-9).floor().max(0.0) as usize).min(self.damping.len() - 1);
        SeatCommand {
            stiffness: self.stiffness[j],
            damping: self.damping[j],
        }
    }

    /// The commands as decision variables (d3 layout: damping then stiffness).
    pub fn variables(&self) -> Vec<f64> {
        self.damping
            .iter()
            .chain(&self.stiffness)
            .copied()
            .collect()
    }
}

/// The admissible limit of one manoeuvre and criterion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdmissibleLimit {
    /// J_limit: the optimised criterion of the full vehicle at the limit.
    pub criterion: f64,
    /// Every criterion of that run.
    pub metrics: Metrics,
    /// The seat's largest travel |z − z(0)| in the full vehicle, m (≤ the end stops).
    pub travel_m: f64,
    /// The command schedule that reaches it.
    pub schedule: CommandSchedule,
    /// The multi-fidelity rounds.
    pub rounds: Vec<Round>,
    /// First-order measure at the last SCP point on its corrected model.
    pub criticality: f64,
    /// The criterion of the same realised schedule replayed at half the integration (and
    /// output) step: how well the criterion is resolved.
    pub criterion_at_half_step: f64,
    /// Wall seconds.
    pub seconds: f64,
    /// The full vehicle's seat acceleration at the limit, m/s² (not stored).
    #[serde(skip)]
    pub seat_acceleration: Vec<f64>,
}

impl AdmissibleLimit {
    /// |J(h/2) − J(h)| / J(h).
    pub fn resolution_shift(&self) -> f64 {
        (self.criterion_at_half_step - self.criterion).abs() / self.criterion.abs()
    }
}

/// Steps per control period of `manoeuvre`, or an error naming both when the step does not
/// divide the period.
fn period_steps(manoeuvre: &Manoeuvre<'_>, period: f64) -> Result<usize> {
    let h = manoeuvre.grid.step;
    let n = (period / h).round();
    if n < 1.0 || (n * h - period).abs() > 1e-9 * period {
        return Err(StudyError::Input(format!(
            "admissible limit: the manoeuvre's step {h} s does not divide the control period \
             {period} s (use limit_manoeuvre_settings)"
        )));
    }
    Ok(n as usize)
}

/// The full-model objective whose d3 variables are the realised values at every half step.
fn realised_objective<'m>(
    manoeuvre: &'m Manoeuvre<'m>,
    criterion: CriterionKind,
) -> Result<SeatObjective<'m>> {
    let duration = manoeuvre.grid.step * manoeuvre.grid.steps as f64;
    let mut s = case_settings(manoeuvre.model, criterion, VariableSet::D3, duration);
    s.variables.n_d = 2 * manoeuvre.grid.steps;
    Ok(SeatObjective::new(manoeuvre, s)?)
}

/// The admissible limit of `manoeuvre` on `criterion`, from the commands that sample `start`
/// at each period's midpoint (e.g. the passive optimum; the loop keeps only full-model
/// improvements within the end stops, so a start beyond them stays the answer only if no
/// round gets inside).
pub fn admissible_limit(
    manoeuvre: &Manoeuvre<'_>,
    criterion: CriterionKind,
    start: &SeatSchedule,
    settings: &AdmissibleSettings,
) -> Result<AdmissibleLimit> {
    settings.validate()?;
    let clock = Instant::now();
    let period_steps = period_steps(manoeuvre, settings.control_period)?;
    let controls = Controls::Lagged {
        period_steps,
        tau: settings.actuator_time_constant,
    };
    let objective = realised_objective(manoeuvre, criterion)?;
    let commands = controls.per_parameter(manoeuvre.grid.steps, 0);
    let mid = |j: usize| (j as f64 + 0.5) * settings.control_period;
    let (lo, hi) = (objective.lower_bounds(), objective.upper_bounds());
    let n = objective.variables().node_times().len();
    let mut x0: Vec<f64> = (0..commands)
        .map(|j| start.damping(mid(j)).clamp(lo[0], hi[0]))
        .collect();
    x0.extend((0..commands).map(|j| start.stiffness(mid(j)).clamp(lo[n], hi[n])));
    let posing = Posing {
        controls,
        travel: Some(settings.travel(manoeuvre.model)),
    };
    let lp = posed_loop(
        &objective,
        Some(manoeuvre),
        &x0,
        posing,
        (&settings.scp, settings.rounds, settings.tolerance),
    )?;
    let schedule = objective
        .variables()
        .schedule(&lp.nodes)
        .map_err(StudyError::Design)?;
    let run = full_run(&objective, manoeuvre, &schedule)?;
    let criterion_at_half_step = at_half_step(manoeuvre, criterion, &lp.nodes)?;
    Ok(AdmissibleLimit {
        criterion: pick(&run.metrics, criterion),
        metrics: run.metrics,
        travel_m: run.travel_m,
        schedule: CommandSchedule {
            period: settings.control_period,
            time_constant: settings.actuator_time_constant,
            damping: lp.x[..commands].to_vec(),
            stiffness: lp.x[commands..].to_vec(),
        },
        rounds: lp.rounds,
        criticality: lp.criticality,
        criterion_at_half_step,
        seconds: clock.elapsed().as_secs_f64(),
        seat_acceleration: run.signal,
    })
}

/// The criterion of the d3 node values `nodes` (on `manoeuvre`'s half-step nodes, or any
/// d3 layout whose n_d is given by their count) replayed at half `manoeuvre`'s step: the same
/// road, vehicle and integrator.
pub fn at_half_step(
    manoeuvre: &Manoeuvre<'_>,
    criterion: CriterionKind,
    nodes: &[f64],
) -> Result<f64> {
    let duration = manoeuvre.grid.step * manoeuvre.grid.steps as f64;
    let settings = ManoeuvreSettings {
        step: 0.5 * manoeuvre.grid.step,
        duration,
        integrator: manoeuvre.integrator,
        ..ManoeuvreSettings::default()
    };
    let half = Manoeuvre::on_profile(manoeuvre.model, &manoeuvre.road, &settings)?;
    let mut s = case_settings(manoeuvre.model, criterion, VariableSet::D3, duration);
    s.variables.n_d = nodes.len() / 2;
    let objective = SeatObjective::new(&half, s)?;
    Ok(objective.signal(nodes)?.criterion(&objective.form()))
}
