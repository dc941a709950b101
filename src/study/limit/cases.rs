//! One case of the limit study (docs/design.md#7-decision-variables-and-penalties,
//! #12-multi-fidelity-optimisation, #13-robustness-and-real-time-alternatives): on one bump and one
//! criterion, the reference seat, the passive optimum, the paper's 15-node d3 schedule, the finer
//! schedules, the clipped skyhook law and the semi-active limit, each evaluated by a full
//! simulation.
//!
//! Every schedule starts from the best design before it, resampled on its own nodes; the
//! node grids are nested (t_e/15 is a multiple of t_e/30, … and of the limit's spacing) so
//! the resampled start is the same schedule, and the loops only keep full-model
//! improvements: on the full model, limit ≤ every schedule ≤ passive ≤ reference.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::admissible::{
    admissible_limit, at_half_step, limit_manoeuvre_settings, AdmissibleLimit, AdmissibleSettings,
};
use super::replay::{self, full_run, multi_fidelity, FullRun, LoopOutcome, Round};
use super::LimitSettings;
use crate::control::ocp::scp;
use crate::control::ocp::transcription::Transcription;
use crate::model::Model;
use crate::objective::variables::{DecisionVariables, VariableSet};
use crate::objective::{CriterionKind, DecoupledObjective, Metrics, Objective, SeatObjective};
use crate::optimise::{Budget, HookeJeeves, Optimiser, Scp};
use crate::simulation::manoeuvre::Manoeuvre;
use crate::simulation::seat::SeatSchedule;
use crate::study::case::case_settings;
use crate::study::design_case::{best_known, bump_shape, Bump, BEST_KNOWN_FILE};
use crate::study::error::{Context, Result, StudyError};
use crate::study::robustness::objectives::{GainObjective, GainSet};
use crate::study::starts::StartedAt;

/// One design's full-model result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignResult {
    /// Design label, e.g. "passive optimum", "d3, 60 nodes", "limit".
    pub design: String,
    /// Nodes per parameter (None for the skyhook law).
    pub n_d: Option<usize>,
    /// The optimised criterion, full model.
    pub criterion: f64,
    /// Every criterion, full model.
    pub metrics: Metrics,
    /// The seat's largest relative travel, m.
    pub travel_m: f64,
    /// Decoupled prediction of the criterion (corrected at the reference seat's floor).
    pub predicted_at_reference_floor: Option<f64>,
    /// Node times, damping and stiffness values (empty for the skyhook law).
    pub schedule: (Vec<f64>, Vec<f64>, Vec<f64>),
    /// How it was found.
    pub source: String,
    /// CPU or wall seconds spent on it.
    pub seconds: f64,
}

/// One case's results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Inputs key for reuse.
    pub key: String,
    /// The bump.
    pub bump: Bump,
    /// The optimised criterion.
    pub criterion: CriterionKind,
    /// The designs, reference first, limit last.
    pub designs: Vec<DesignResult>,
    /// The limit's multi-fidelity rounds.
    pub limit_rounds: Vec<Round>,
    /// The unconstrained limit's criterion replayed at half the integration (output) step.
    pub limit_at_half_step: f64,
    /// The admissible limit (commands every T_c through the actuator lag, travel within
    /// the end stops); its row is the table's last.
    pub admissible: AdmissibleLimit,
    /// Seat acceleration at the admissible limit, m/s² (decimated).
    pub admissible_acc: Vec<f64>,
    /// First-order measure at the limit (its last SCP point).
    pub limit_criticality: f64,
    /// The model's own decoupling error (uncorrected, on its own floor) at the reference
    /// seat and at the limit ([`replay::own_floor_error`]).
    pub model_error: (f64, f64),
    /// Sample times of the figure's signals, s.
    pub times: Vec<f64>,
    /// Cabin-floor acceleration under the seat at the limit, m/s² (decimated).
    pub floor_acc: Vec<f64>,
    /// Seat acceleration of the reference and of the limit, m/s² (decimated).
    pub seat_acc: (Vec<f64>, Vec<f64>),
    /// Wall seconds.
    pub seconds: f64,
}

/// The passive optimum (constant c, d): a grid start, then the multi-fidelity loop; returns
/// the design, how it was found and the seconds it took.
fn passive_optimum(
    reference_obj: &SeatObjective<'_>,
    reference_floor: &DecoupledObjective<'_>,
    settings: &LimitSettings,
) -> Result<(Vec<f64>, String, f64)> {
    let t = Instant::now();
    let x_passive = passive_start(reference_obj, reference_floor, settings)?;
    let lp = multi_fidelity(
        reference_obj,
        &x_passive,
        &settings.scp,
        settings.rounds,
        1e-4,
    )?;
    let source = format!(
        "grid + transcription SCP + multi-fidelity, {} rounds",
        lp.rounds.len()
    );
    Ok((lp.x, source, t.elapsed().as_secs_f64()))
}

/// The unconstrained limit's row label.
pub const LIMIT: &str = "limit, unconstrained";
/// The admissible limit's row label.
pub const ADMISSIBLE: &str = "admissible limit";

/// Moves the limits' rows to the end of the table, the admissible limit last (skyhook is
/// computed after them).
fn put_limits_last(designs: &mut Vec<DesignResult>) -> Result<()> {
    for label in [LIMIT, ADMISSIBLE] {
        let at = designs
            .iter()
            .position(|d| d.design == label)
            .ok_or_else(|| StudyError::Limit(format!("no {label} row")))?;
        let row = designs.remove(at);
        designs.push(row);
    }
    Ok(())
}

/// The admissible limit from the best design so far whose travel is within the end stops
/// (the reference seat's always is), and its table row.
fn admissible_case(
    designs: &[DesignResult],
    manoeuvre: &Manoeuvre<'_>,
    criterion: CriterionKind,
    settings: &AdmissibleSettings,
) -> Result<(AdmissibleLimit, DesignResult)> {
    let travel = settings.end_stops(manoeuvre.model);
    let start = designs
        .iter()
        .filter(|d| d.travel_m <= travel && !d.schedule.0.is_empty())
        .min_by(|a, b| a.criterion.total_cmp(&b.criterion))
        .ok_or_else(|| StudyError::Limit("no admissible start".into()))?;
    let (t, d, c) = &start.schedule;
    let seat =
        SeatSchedule::from_nodes(t.clone(), c.clone(), d.clone()).map_err(StudyError::Design)?;
    let limit = admissible_limit(manoeuvre, criterion, &seat, settings)?;
    let s = &limit.schedule;
    let row = DesignResult {
        design: ADMISSIBLE.into(),
        n_d: Some(s.damping.len()),
        criterion: limit.criterion,
        metrics: limit.metrics,
        travel_m: limit.travel_m,
        predicted_at_reference_floor: None,
        schedule: (
            (0..s.damping.len()).map(|j| j as f64 * s.period).collect(),
            s.damping.clone(),
            s.stiffness.clone(),
        ),
        source: format!(
            "transcription SCP + multi-fidelity from {}, {} rounds; commands every {:.0} ms \
             through a {:.0} ms lag, travel ≤ {:.0} mm",
            start.design,
            limit.rounds.len(),
            1e3 * s.period,
            1e3 * s.time_constant,
            1e3 * travel
        ),
        seconds: limit.seconds,
    };
    Ok((limit, row))
}

/// Every fourth sample for the figures.
const DECIMATE: usize = 4;

/// Runs one case.
pub fn run_case(
    settings: &LimitSettings,
    bump: Bump,
    criterion: CriterionKind,
) -> Result<CaseResult> {
    let clock = Instant::now();
    let model = Model::default_vehicle();
    // The limit's controls and collocation live on the integration grid (one node every
    // `control_stride` steps), so it keeps the 1.25 ms grid of frozen-mass RK4 it was built
    // and measured on (docs/limit.md) rather than the default's 4 ms.
    let ms = limit_manoeuvre_settings(settings.duration);
    let manoeuvre = Manoeuvre::with_bump(&model, bump_shape(bump), &ms)
        .within(|| format!("preparing the {} bump", bump.name()))?;
    let steps = manoeuvre.grid.steps;
    let limit_nodes = steps / settings.control_stride;
    let objective = |n_d: usize| -> Result<SeatObjective<'_>> {
        let mut s = case_settings(&model, criterion, VariableSet::D3, settings.duration);
        s.variables.n_d = n_d;
        Ok(SeatObjective::new(&manoeuvre, s)?)
    };
    let reference_obj = objective(1)?;
    let x_ref = reference_obj.start();
    let reference_floor = replay::anchored(&reference_obj, &x_ref)?;
    let mut designs = Vec::new();
    let mut push = |obj: &SeatObjective<'_>, label: &str, x: &[f64], source: String, t: f64| {
        let schedule = obj.variables().schedule(x).map_err(StudyError::Design)?;
        let run = full_run(obj, &manoeuvre, &schedule)?;
        let predicted = predicted_at_reference(obj, &x_ref, x)?;
        designs.push(design_result(obj, label, x, &run, (predicted, source, t)));
        Ok::<FullRun, StudyError>(run)
    };
    let source = "docs/design.md#13-robustness-and-real-time-alternatives".to_string();
    let reference_run = push(&reference_obj, "reference", &x_ref, source, 0.0)?;

    let (x_passive, source, seconds) = passive_optimum(&reference_obj, &reference_floor, settings)?;
    push(
        &reference_obj,
        "passive optimum",
        &x_passive,
        source,
        seconds,
    )?;
    let mut chain = vec![(reference_obj.variables().clone(), x_passive)];

    // The paper's 15-node d3 schedule: SCP on the full model from the passive optimum.
    let paper = objective(15)?;
    let start = resample(reference_obj.variables(), &chain[0].1, paper.variables())?;
    let (x_paper, source, seconds) = paper_schedule(&paper, start, settings, (bump, criterion))?;
    push(&paper, "d3, 15 nodes (paper)", &x_paper, source, seconds)?;
    chain.push((paper.variables().clone(), x_paper));

    // Finer schedules and the limit: the best design so far, resampled, into the loop.
    let (limit_loop, limit_run, limit_obj) =
        refine(&objective, &mut chain, (settings, limit_nodes), &mut push)?;
    let model_error = (
        replay::own_floor_error(&reference_obj, &x_ref)?,
        replay::own_floor_error(&limit_obj, &limit_loop.x)?,
    );

    let limit_at_half_step = at_half_step(&manoeuvre, criterion, &limit_loop.x)?;
    let (admissible, row) = admissible_case(&designs, &manoeuvre, criterion, &settings.admissible)?;
    designs.push(row);

    // Skyhook on the passive optimum (gain by Hooke–Jeeves on the full model).
    let passive = (chain[0].1[1], chain[0].1[0]);
    designs.push(skyhook(&reference_obj, &manoeuvre, passive, settings)?);
    put_limits_last(&mut designs)?;
    let dec = |v: &[f64]| v.iter().step_by(DECIMATE).copied().collect::<Vec<f64>>();
    let times: Vec<f64> = (0..=steps).map(|k| manoeuvre.grid.time(k)).collect();
    Ok(CaseResult {
        key: settings.key(bump, criterion),
        bump,
        criterion,
        designs,
        limit_rounds: limit_loop.rounds,
        limit_at_half_step,
        admissible_acc: dec(&admissible.seat_acceleration),
        admissible,
        limit_criticality: limit_loop.criticality,
        model_error,
        times: dec(&times),
        floor_acc: dec(&limit_run.floor),
        seat_acc: (dec(&reference_run.signal), dec(&limit_run.signal)),
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// Records a design's full run as a table row (label, variables, how it was found, seconds).
type Push<'a> = dyn FnMut(&SeatObjective<'_>, &str, &[f64], String, f64) -> Result<FullRun> + 'a;

/// The finer schedules and the limit, each from the best design in `chain` (resampled)
/// through the multi-fidelity loop; returns the limit's loop, full run and objective.
fn refine<'m>(
    objective: &dyn Fn(usize) -> Result<SeatObjective<'m>>,
    chain: &mut Vec<(DecisionVariables, Vec<f64>)>,
    (settings, limit_nodes): (&LimitSettings, usize),
    push: &mut Push<'_>,
) -> Result<(LoopOutcome, FullRun, SeatObjective<'m>)> {
    let mut finest = None;
    for &n_d in settings
        .node_counts
        .iter()
        .chain(std::iter::once(&limit_nodes))
    {
        let t = Instant::now();
        let obj = objective(n_d)?;
        let x0 = best_start(chain, &obj)?;
        let lp = multi_fidelity(&obj, &x0, &settings.scp, settings.rounds, 1e-4)?;
        let is_limit = n_d == limit_nodes;
        let label = if is_limit {
            LIMIT.to_string()
        } else {
            format!("d3, {n_d} nodes")
        };
        let mut source = format!(
            "transcription SCP + multi-fidelity, {} rounds",
            lp.rounds.len()
        );
        if is_limit {
            let spacing = 1e3 * settings.duration / n_d as f64;
            source.push_str(&format!(", {spacing:.1} ms node spacing"));
        }
        let run = push(&obj, &label, &lp.x, source, t.elapsed().as_secs_f64())?;
        chain.push((obj.variables().clone(), lp.x.clone()));
        if is_limit {
            finest = Some((lp, run, obj));
        }
    }
    finest.ok_or_else(|| StudyError::Limit("the limit was not computed".into()))
}

/// The passive optimum's start: a 21 × 21 grid of constant seats on the decoupled model at
/// the reference seat's floor, SCP from its best point (the reference if that is better on
/// the full model).
fn passive_start(
    reference_obj: &SeatObjective<'_>,
    reference_floor: &DecoupledObjective<'_>,
    settings: &LimitSettings,
) -> Result<Vec<f64>> {
    let x_ref = reference_obj.start();
    let problem = Transcription::new(
        reference_floor.seat(),
        replay::seat_output(reference_obj),
        reference_floor.correction(),
        reference_obj.variables(),
        (reference_obj.scoring(), reference_obj.form()),
    )
    .map_err(StudyError::Limit)?;
    let value =
        |x: &[f64]| -> Result<f64> { Ok(problem.trajectory(x).map_err(StudyError::Limit)?.value) };
    let (lo, hi) = (reference_obj.lower_bounds(), reference_obj.upper_bounds());
    let mut best = (x_ref.clone(), value(&x_ref)?);
    for a in 0..=20 {
        for b in 0..=20 {
            let x = vec![
                lo[0] + a as f64 / 20.0 * (hi[0] - lo[0]),
                lo[1] + b as f64 / 20.0 * (hi[1] - lo[1]),
            ];
            let v = value(&x)?;
            if v < best.1 {
                best = (x, v);
            }
        }
    }
    let out = scp::run(&problem, &best.0, &settings.scp).map_err(StudyError::Limit)?;
    let full = |x: &[f64]| replay::full_value(reference_obj, x);
    Ok(if full(&out.best.x)? > full(&x_ref)? {
        x_ref
    } else {
        out.best.x
    })
}

/// The paper's 15-node d3 schedule: SCP on the full model from `start`, or the certified
/// optimum when `studies/best-known.json` has a better one; (x, source, CPU seconds).
fn paper_schedule(
    paper: &SeatObjective<'_>,
    start: Vec<f64>,
    settings: &LimitSettings,
    (bump, criterion): (Bump, CriterionKind),
) -> Result<(Vec<f64>, String, f64)> {
    let warm = StartedAt::new(paper, start)?;
    let budget = Budget::simulations(settings.paper_budget);
    let rec = Scp::default().run(&warm, &budget, &mut [])?;
    let mut source = format!(
        "SCP on the full model, {} simulations",
        rec.evaluations.round()
    );
    let mut x = rec.x_best.clone();
    if let Some(c) = certified_d3(bump, criterion, settings.duration)? {
        if c.len() == x.len() && replay::full_value(paper, &c)? < rec.criterion_best {
            x = c;
            source = BEST_KNOWN_FILE.to_string();
        }
    }
    Ok((x, source, rec.cpu_seconds))
}

/// The clipped skyhook law on the passive seat (c, d₀), its gain by Hooke–Jeeves on the full
/// model (docs/design.md#13-robustness-and-real-time-alternatives), as a table row.
fn skyhook(
    reference_obj: &SeatObjective<'_>,
    manoeuvre: &Manoeuvre<'_>,
    passive: (f64, f64),
    settings: &LimitSettings,
) -> Result<DesignResult> {
    let t = Instant::now();
    let criterion = reference_obj.settings().criterion;
    let (lo, hi) = (reference_obj.lower_bounds(), reference_obj.upper_bounds());
    let sky = GainObjective::new(manoeuvre, passive, (lo[0], hi[0]), GainSet::Sky, criterion)?;
    let budget = Budget::simulations(settings.skyhook_budget);
    let rec = HookeJeeves::default().run(&sky, &budget, &mut [])?;
    let seat = SeatSchedule::constant(passive.0, passive.1).with_semi_active(sky.law(&rec.x_best));
    let run = full_run(reference_obj, manoeuvre, &seat)?;
    Ok(DesignResult {
        design: "skyhook (clipped, causal)".into(),
        n_d: None,
        criterion: pick(&run.metrics, criterion),
        metrics: run.metrics,
        travel_m: run.travel_m,
        predicted_at_reference_floor: None,
        schedule: (Vec::new(), Vec::new(), Vec::new()),
        source: format!(
            "g_sky = {:.0} N·s/m on the passive optimum (Hooke–Jeeves)",
            rec.x_best[0]
        ),
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// The criterion of `kind` among the metrics.
pub fn pick(m: &Metrics, kind: CriterionKind) -> f64 {
    match kind {
        CriterionKind::Omega1 => m.omega1,
        CriterionKind::Omega2 => m.omega2,
        CriterionKind::OmegaRef => m.omega_ref,
    }
}

fn design_result(
    obj: &SeatObjective<'_>,
    label: &str,
    x: &[f64],
    run: &FullRun,
    (predicted, source, seconds): (f64, String, f64),
) -> DesignResult {
    let n = obj.variables().node_times().len();
    DesignResult {
        design: label.into(),
        n_d: Some(n),
        criterion: pick(&run.metrics, obj.settings().criterion),
        metrics: run.metrics,
        travel_m: run.travel_m,
        predicted_at_reference_floor: Some(predicted),
        schedule: (
            obj.variables().node_times().to_vec(),
            x[..n].to_vec(),
            x[n..].to_vec(),
        ),
        source,
        seconds,
    }
}

/// The corrected decoupled model at the reference seat's floor, evaluated at x.
fn predicted_at_reference(obj: &SeatObjective<'_>, x_ref1: &[f64], x: &[f64]) -> Result<f64> {
    let n = obj.variables().node_times().len();
    let mut anchor = vec![x_ref1[0]; n];
    anchor.extend(std::iter::repeat_n(x_ref1[1], n));
    let model = replay::anchored(obj, &anchor)?;
    Ok(model.signal(x)?.criterion(&obj.form()))
}

/// `x` of the d3 variables `from` resampled on the nodes of `to` (the same schedule when
/// the nodes nest), clipped to `to`'s box.
fn resample(from: &DecisionVariables, x: &[f64], to: &DecisionVariables) -> Result<Vec<f64>> {
    let s = from.schedule(x).map_err(StudyError::Design)?;
    let t = to.node_times();
    let mut y: Vec<f64> = t.iter().map(|&t| s.damping(t)).collect();
    y.extend(t.iter().map(|&t| s.stiffness(t)));
    let (lo, hi) = (to.lower_bounds(), to.upper_bounds());
    Ok(y.iter()
        .enumerate()
        .map(|(j, v)| v.clamp(lo[j], hi[j]))
        .collect())
}

/// The best of the designs so far (full model), resampled on `to`'s nodes.
fn best_start(chain: &[(DecisionVariables, Vec<f64>)], to: &SeatObjective<'_>) -> Result<Vec<f64>> {
    let mut best = (Vec::new(), f64::INFINITY);
    for (vars, x) in chain {
        let y = resample(vars, x, to.variables())?;
        let v = replay::full_value(to, &y)?;
        if v < best.1 {
            best = (y, v);
        }
    }
    Ok(best.0)
}

/// The certified 15-node d3 optimum of this case from `studies/best-known.json`, if the file
/// has one; only for the paper's t_e = 3 s.
fn certified_d3(bump: Bump, criterion: CriterionKind, duration: f64) -> Result<Option<Vec<f64>>> {
    if (duration - 3.0).abs() > 1e-12 {
        return Ok(None);
    }
    Ok(best_known(bump, criterion))
}
