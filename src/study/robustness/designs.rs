//! The designs of the robustness study (docs/design.md#13-robustness-and-real-time-alternatives),
//! optimised on a design case (one bump at the design speed, nominal driver): the passive optimum
//! (constant c, d by Hooke–Jeeves from the best of a 5 × 5 grid of constant seats), the 15-node time schedule (from the passive
//! optimum, by the study's optimiser, or the certified optimum of `studies/best-known.json` when
//! that is better), and the gains of the skyhook, groundhook and hybrid laws (Hooke–Jeeves from
//! zero gains, i.e. from the passive optimum). Each optimisation starts at the previous design, so
//! on the design case time schedule ≤ passive ≤ reference holds by construction of monotone
//! methods.

use std::path::Path;

use crate::study::error::{Context, Result, StudyError};
use serde::{Deserialize, Serialize};

use super::definition::{Bump, Design, RobustnessStudy};
use super::objectives::{GainObjective, GainSet};
use crate::objective::variables::{DecisionVariables, VariableSet, VariableSettings};
use crate::objective::{Objective, SeatObjective, SeatObjectiveSettings};
use crate::optimise::{Budget, HookeJeeves, Optimiser};
use crate::simulation::manoeuvre::Manoeuvre;
use crate::simulation::seat::{SeatSchedule, SemiActiveDamping};
use crate::study::design_case::{best_known, design_manoeuvre_settings, scenario_model};
use crate::study::starts::StartedAt;

pub use crate::study::design_case::{bump_shape, BEST_KNOWN_FILE};

/// The optimised parameters of every design for one design case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignSet {
    /// The design case's bump.
    pub bump: Bump,
    /// Inputs key (study settings and budgets) for reuse.
    pub key: String,
    /// Reference (c, d), N/m and N·s/m.
    pub reference: (f64, f64),
    /// Passive optimum (c, d).
    pub passive: (f64, f64),
    /// Time-schedule variables (d3: 15 damping then 15 stiffness node values).
    pub schedule: Vec<f64>,
    /// Where the schedule came from.
    pub schedule_source: String,
    /// Skyhook gain g_sky, N·s/m.
    pub skyhook: f64,
    /// Groundhook gain g_ground, N·s/m.
    pub groundhook: f64,
    /// Hybrid gains (g_sky, g_ground), N·s/m.
    pub hybrid: (f64, f64),
    /// The criterion of each design on the design case, as its optimiser reported it.
    pub criterion_on_design_case: Vec<(Design, f64)>,
    /// CPU seconds of the optimisations.
    pub cpu_seconds: f64,
}

/// Damping bounds of the semi-active laws: the decision variables'
/// (docs/design.md#7-decision-variables-and-penalties).
pub fn damping_bounds() -> (f64, f64) {
    schedule_variables().damping_bounds
}

/// The 15-node d3 variables of the time schedule.
pub fn schedule_variables() -> VariableSettings {
    VariableSettings::new(VariableSet::D3)
}

impl DesignSet {
    /// The time schedule as optimised.
    pub fn time_schedule(&self) -> Result<SeatSchedule> {
        let vars = DecisionVariables::new(&schedule_variables())?;
        vars.schedule(&self.schedule).map_err(StudyError::Design)
    }

    /// A semi-active law's seat: the passive optimum with the law's gains.
    pub fn semi_active(&self, design: Design) -> Option<SeatSchedule> {
        let (sky_gain, ground_gain) = match design {
            Design::Skyhook => (self.skyhook, 0.0),
            Design::Groundhook => (0.0, self.groundhook),
            Design::Hybrid => self.hybrid,
            _ => return None,
        };
        let law = SemiActiveDamping {
            sky_gain,
            ground_gain,
            bounds: damping_bounds(),
        };
        Some(SeatSchedule::constant(self.passive.0, self.passive.1).with_semi_active(law))
    }
}

/// The key a stored design set must carry to be reused.
pub fn design_key(study: &RobustnessStudy, bump: Bump) -> String {
    let manoeuvre = design_manoeuvre_settings();
    format!(
        "v{} bump={} criterion={} optimiser={} speed={} budgets={:?} best-known={} \
         integrator={} step={}",
        env!("CARGO_PKG_VERSION"),
        bump.name(),
        study.criterion.name(),
        study.schedule_optimiser.name(),
        study.design_speed_kmh,
        study.budgets,
        Path::new(BEST_KNOWN_FILE).exists(),
        manoeuvre.integrator.name(),
        manoeuvre.step
    )
}

/// Optimises every design on the design case of `bump`.
pub fn optimise_designs(study: &RobustnessStudy, bump: Bump) -> Result<DesignSet> {
    let model = scenario_model(
        study.design_speed_kmh,
        study.nominal_driver_mass_kg,
        study.nominal_driver_mass_kg,
    )?;
    let settings = design_manoeuvre_settings();
    let manoeuvre = Manoeuvre::with_bump(&model, bump_shape(bump), &settings)
        .within(|| "preparing the design case".into())?;
    let mut cpu = 0.0;
    let mut values = Vec::new();
    let passive = optimise_passive(study, &manoeuvre, &mut values, &mut cpu)?;
    let (schedule, schedule_source) =
        optimise_schedule(study, bump, &manoeuvre, passive, &mut values, &mut cpu)?;
    let gains = optimise_gains(study, &manoeuvre, passive, &mut values, &mut cpu)?;
    Ok(DesignSet {
        bump,
        key: design_key(study, bump),
        reference: (
            schedule_variables().reference_stiffness,
            schedule_variables().reference_damping,
        ),
        passive,
        schedule,
        schedule_source,
        skyhook: gains[0][0],
        groundhook: gains[1][0],
        hybrid: (gains[2][0], gains[2][1]),
        criterion_on_design_case: values,
        cpu_seconds: cpu,
    })
}

/// Constant seats per bound on the grid that starts the passive optimum's Hooke–Jeeves.
pub const PASSIVE_GRID: usize = 5;

/// The passive optimum (c, d): d3 with one node per parameter is a constant seat. Hooke–Jeeves
/// starts at the best of the reference and a [`PASSIVE_GRID`]² grid of constant seats over the
/// bounds (the grid's 25 simulations come out of the budget, at least one left to
/// Hooke–Jeeves): from the reference alone it stops in a
/// local optimum at the stiff, heavily damped corner for Ω2 on the smooth bump (criterion 1.73
/// against 1.26 at the soft seat). Adds the reference's and the optimum's criterion to
/// `values` and the CPU seconds to `cpu`.
fn optimise_passive(
    study: &RobustnessStudy,
    manoeuvre: &Manoeuvre<'_>,
    values: &mut Vec<(Design, f64)>,
    cpu: &mut f64,
) -> Result<(f64, f64)> {
    let passive_vars = VariableSettings {
        n_d: 1,
        ..schedule_variables()
    };
    let passive_obj = SeatObjective::new(
        manoeuvre,
        SeatObjectiveSettings::new(study.criterion, passive_vars),
    )?;
    let reference_value = passive_obj.value(&passive_obj.start())?;
    values.push((Design::Reference, reference_value));
    let clock = cpu_time::ThreadTime::now();
    let (lo, hi) = (passive_obj.lower_bounds(), passive_obj.upper_bounds());
    let at = |k: usize, i: usize| lo[k] + (hi[k] - lo[k]) * i as f64 / (PASSIVE_GRID - 1) as f64;
    let mut start = (reference_value, passive_obj.start());
    for i in 0..PASSIVE_GRID {
        for j in 0..PASSIVE_GRID {
            let x = vec![at(0, i), at(1, j)];
            let v = passive_obj.value(&x)?;
            if v < start.0 {
                start = (v, x);
            }
        }
    }
    *cpu += clock.elapsed().as_secs_f64();
    let warm = StartedAt::new(&passive_obj, start.1)?;
    let grid = (PASSIVE_GRID * PASSIVE_GRID) as f64;
    let budget = Budget::simulations((study.budgets.passive - grid).max(1.0));
    let rec = HookeJeeves::default().run(&warm, &budget, &mut [])?;
    *cpu += rec.cpu_seconds;
    values.push((Design::Passive, rec.criterion_best));
    Ok((rec.x_best[1], rec.x_best[0]))
}

/// The time schedule, optimised from the passive optimum, or the certified d3 optimum of
/// [`BEST_KNOWN_FILE`] where that is better; returns the schedule and where it came from.
/// Adds its criterion (for the time and the distance schedule) to `values`.
fn optimise_schedule(
    study: &RobustnessStudy,
    bump: Bump,
    manoeuvre: &Manoeuvre<'_>,
    passive: (f64, f64),
    values: &mut Vec<(Design, f64)>,
    cpu: &mut f64,
) -> Result<(Vec<f64>, String)> {
    let schedule_obj = SeatObjective::new(
        manoeuvre,
        SeatObjectiveSettings::new(study.criterion, schedule_variables()),
    )?;
    let n = schedule_obj.dimension() / 2;
    let mut start = vec![passive.1; n];
    start.extend(std::iter::repeat_n(passive.0, n));
    let warm = StartedAt::new(&schedule_obj, start)?;
    let method = study.schedule_optimiser.build();
    let budget = study.budgets.schedule;
    let rec = method.run(&warm, &Budget::simulations(budget), &mut [])?;
    *cpu += rec.cpu_seconds;
    let (mut schedule, mut schedule_value) = (rec.x_best.clone(), rec.criterion_best);
    let mut schedule_source = format!(
        "{} from the passive optimum, budget {}",
        method.name(),
        budget
    );
    if let Some(x) = best_known(bump, study.criterion) {
        if x.len() == schedule.len() {
            let v = schedule_obj.value(&x)?;
            if v < schedule_value {
                (schedule, schedule_value) = (x, v);
                schedule_source = BEST_KNOWN_FILE.to_string();
            }
        }
    }
    values.push((Design::TimeSchedule, schedule_value));
    values.push((Design::DistanceSchedule, schedule_value));
    Ok((schedule, schedule_source))
}

/// The semi-active gains (skyhook, groundhook, hybrid), each optimised from zero (the passive
/// optimum); returns the gain vectors in that order and adds their criteria to `values`.
fn optimise_gains(
    study: &RobustnessStudy,
    manoeuvre: &Manoeuvre<'_>,
    passive: (f64, f64),
    values: &mut Vec<(Design, f64)>,
    cpu: &mut f64,
) -> Result<Vec<Vec<f64>>> {
    let hj = HookeJeeves::default();
    let mut gains = Vec::new();
    for (design, set) in [
        (Design::Skyhook, GainSet::Sky),
        (Design::Groundhook, GainSet::Ground),
        (Design::Hybrid, GainSet::Both),
    ] {
        let obj = GainObjective::new(manoeuvre, passive, damping_bounds(), set, study.criterion)?;
        let rec = hj.run(&obj, &Budget::simulations(study.budgets.gains), &mut [])?;
        *cpu += rec.cpu_seconds;
        values.push((design, rec.criterion_best));
        gains.push(rec.x_best);
    }
    Ok(gains)
}
