//! `study dataset` (docs/design.md#13-robustness-and-real-time-alternatives, the paper's proposed
//! neural controller): a training set of bump shapes × speeds, each with the road profile ahead of
//! the front axle, the speed and the optimised seat schedule expressed in distance from the bump's
//! leading edge, with its Ω_ref.
//!
//! One CSV file per shard (`dataset/shard-<k>-of-<N>.csv`) and `dataset/schema.json` naming
//! every column with its unit; each sample is first written to `samples/<id>.json`, so a rerun
//! resumes. The sweep: smooth (sin²) and sharp (trapezoid, ramps 20 % of the length each)
//! families, heights 3–12 cm, lengths 0.2–3 m, speeds 5–20 km/h.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::study::error::{Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::definition::Shard;
use super::design_case::{design_manoeuvre_settings, scenario_model};
use super::io::{write_json_atomic, write_text_atomic};
use crate::objective::variables::{VariableSet, VariableSettings};
use crate::objective::{CriterionKind, Objective, SeatObjective, SeatObjectiveSettings};
use crate::optimise::{Budget, Optimiser, Scp};
use crate::simulation::integrator::IntegratorKind;
use crate::simulation::manoeuvre::{step_for_speed, Manoeuvre, ManoeuvreSettings};
use crate::simulation::road::BumpShape;

/// Road samples ahead of the front tyres' contact at t = 0: s = k·ROAD_DX, k = 0..ROAD_SAMPLES.
pub const ROAD_SAMPLES: usize = 121;
/// Spacing of the road samples, m.
pub const ROAD_DX: f64 = 0.05;

/// Options of `study dataset`.
#[derive(Clone, Debug, Default)]
pub struct DatasetOptions {
    /// Two samples with a tiny budget (tests).
    pub quick: bool,
    /// Output folder (samples/, dataset/shard-k-of-N.csv, dataset/schema.json).
    pub out: PathBuf,
    /// Only the k-th of N slices of the samples (job arrays); default all.
    pub shard: Option<Shard>,
    /// Simulation-equivalents per optimisation; default 60 (quick 4).
    pub budget: Option<f64>,
}

/// What a dataset run wrote.
#[derive(Clone, Debug)]
pub struct DatasetOutcome {
    /// Samples in the shard's CSV.
    pub samples: usize,
    /// The shard's CSV file.
    pub file: PathBuf,
}

/// One bump shape at one speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleSpec {
    /// Id.
    pub id: String,
    /// "smooth" or "sharp".
    pub family: String,
    /// Height, m.
    pub height_m: f64,
    /// Length, m.
    pub length_m: f64,
    /// Speed, km/h.
    pub speed_kmh: f64,
}

/// One optimised sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// What was optimised.
    pub spec: SampleSpec,
    /// Budget used.
    pub budget: f64,
    /// Road heights ahead of the front contact, m.
    pub road: Vec<f64>,
    /// Ω_ref of the reference seat.
    pub omega_ref_reference: f64,
    /// Ω_ref of the optimised schedule.
    pub omega_ref_optimised: f64,
    /// Node distances from the bump's leading edge, m (negative: before the front tyres reach it).
    pub node_s: Vec<f64>,
    /// Damping node values, N·s/m.
    pub damping: Vec<f64>,
    /// Stiffness node values, N/m.
    pub stiffness: Vec<f64>,
    /// The integrator that simulated it (ETDRK4 where an RK4 setting would be unstable, at
    /// the lowest speeds); empty in samples written before it was recorded, which are redone.
    #[serde(default)]
    pub integrator: String,
    /// The integration step, s ([`step_for_speed`]); 0 in samples written before it was
    /// recorded, which are redone.
    #[serde(default)]
    pub step: f64,
}

/// Whether a stored sample was simulated as [`run_sample`] would simulate `spec` now: the
/// default integrator (or ETDRK4 in its place, where that is RK4-class) at
/// [`step_for_speed`].
fn simulated_as_now(s: &Sample, spec: &SampleSpec) -> bool {
    let default = design_manoeuvre_settings().integrator;
    let integrator_ok = s.integrator == default.name()
        || (default.slip_mode_limit().is_some() && s.integrator == IntegratorKind::Etdrk4.name());
    integrator_ok && s.step == step_for_speed(spec.speed_kmh)
}

/// The sweep (all samples, in order).
pub fn sweep(quick: bool) -> Vec<SampleSpec> {
    let (heights, lengths, speeds): (&[f64], &[f64], &[f64]) = if quick {
        (&[0.06], &[0.5], &[10.0])
    } else {
        (
            &[0.03, 0.06, 0.09, 0.12],
            &[0.2, 0.5, 1.0, 2.0, 3.0],
            &[5.0, 10.0, 15.0, 20.0],
        )
    };
    let mut out = Vec::new();
    for family in ["smooth", "sharp"] {
        for &h in heights {
            for &l in lengths {
                for &v in speeds {
                    out.push(SampleSpec {
                        id: format!("{family}-h{h}-l{l}-v{v}"),
                        family: family.into(),
                        height_m: h,
                        length_m: l,
                        speed_kmh: v,
                    });
                }
            }
        }
    }
    out
}

fn shape(spec: &SampleSpec) -> BumpShape {
    let (height, length) = (spec.height_m, spec.length_m);
    if spec.family == "smooth" {
        BumpShape::Smooth { height, length }
    } else {
        BumpShape::Sharp {
            height,
            up_ramp: 0.2 * length,
            top: 0.6 * length,
            down_ramp: 0.2 * length,
        }
    }
}

/// Optimises one sample's d3 schedule for Ω_ref by SCP from the reference seat.
pub fn run_sample(spec: &SampleSpec, budget: f64) -> Result<Sample> {
    // The vehicle file's driver, at the sample's speed.
    let model = scenario_model(spec.speed_kmh, 80.0, 80.0)?;
    let v = spec.speed_kmh / 3.6;
    let base = design_manoeuvre_settings();
    // Long enough for the rear axle (< 6 m behind) to leave the bump and the seat to settle.
    let duration = ((base.bump_distance + spec.length_m + 7.0) / v).max(base.duration);
    let duration = (duration * 10.0).ceil() / 10.0;
    let settings = ManoeuvreSettings {
        duration,
        step: step_for_speed(spec.speed_kmh),
        ..base
    };
    // ETDRK4 where an RK4 setting would be unstable (the lowest speeds).
    let m = Manoeuvre::with_bump(&model, shape(spec), &settings)?.with_stable_integrator();
    let variables = VariableSettings {
        duration,
        ..VariableSettings::new(VariableSet::D3)
    };
    let obj = SeatObjective::new(
        &m,
        SeatObjectiveSettings::new(CriterionKind::OmegaRef, variables),
    )?;
    let omega_ref_reference = obj.value(&obj.start())?;
    let rec = Scp::default().run(&obj, &Budget::simulations(budget), &mut [])?;
    let n = obj.dimension() / 2;
    let front = crate::simulation::manoeuvre::front_contact_x(
        &model,
        &crate::simulation::road::HeightProfile::flat(-20.0, 20.0)?,
        &m.initial,
    )?;
    let road = (0..ROAD_SAMPLES)
        .map(|k| m.road.height_at(front + k as f64 * ROAD_DX))
        .collect();
    let node_s = obj
        .variables()
        .node_times()
        .iter()
        .map(|t| v * t - settings.bump_distance)
        .collect();
    Ok(Sample {
        spec: spec.clone(),
        budget,
        road,
        omega_ref_reference,
        omega_ref_optimised: rec.criterion_best,
        node_s,
        damping: rec.x_best[..n].to_vec(),
        stiffness: rec.x_best[n..].to_vec(),
        integrator: m.integrator.name().to_string(),
        step: m.grid.step,
    })
}

/// Column names of the CSV, in order.
pub fn columns(nodes: usize) -> Vec<String> {
    let mut c: Vec<String> = [
        "id",
        "family",
        "height_m",
        "length_m",
        "speed_kmh",
        "budget",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    c.extend(["omega_ref_reference".into(), "omega_ref_optimised".into()]);
    c.extend((0..ROAD_SAMPLES).map(|k| format!("road_h_{k:03}")));
    for what in ["node_s", "damping", "stiffness"] {
        c.extend((0..nodes).map(|i| format!("{what}_{i:02}")));
    }
    c
}

/// The JSON schema of the CSV (every column with type, unit and meaning).
pub fn schema(nodes: usize) -> serde_json::Value {
    let describe = |name: &str| -> (&str, &str, String) {
        let p = name.rsplit_once('_').map_or(name, |(p, _)| p);
        match name {
            "id" => ("string", "", "sample id".into()),
            "family" => ("string", "", "bump family: smooth (sin²) or sharp (trapezoid, ramps 20 % of the length)".into()),
            "height_m" => ("number", "m", "bump height".into()),
            "length_m" => ("number", "m", "bump length along x".into()),
            "speed_kmh" => ("number", "km/h", "set speed".into()),
            "budget" => ("number", "simulations", "optimisation budget (SCP)".into()),
            "omega_ref_reference" => ("number", "", "Ω_ref (eq. 22) of the reference seat".into()),
            "omega_ref_optimised" => ("number", "", "Ω_ref of the optimised schedule".into()),
            _ if p == "road_h" => ("number", "m", format!("road height at s = k·{ROAD_DX} m ahead of the front tyres' contact at t = 0 (the bump's leading edge is 1 m ahead)")),
            _ if p == "node_s" => ("number", "m", "node i: distance travelled from the bump's leading edge (v·t_i − 1 m)".into()),
            _ if p == "damping" => ("number", "N·s/m", "seat damping at node i (linear in s between nodes, held outside)".into()),
            _ => ("number", "N/m", "seat stiffness at node i".into()),
        }
    };
    let cols: Vec<serde_json::Value> = columns(nodes)
        .iter()
        .map(|c| {
            let (t, unit, text) = describe(c);
            serde_json::json!({ "name": c, "type": t, "unit": unit, "description": text })
        })
        .collect();
    serde_json::json!({
        "format": "CSV, comma-separated, one header row, one row per sample",
        "road_samples": ROAD_SAMPLES, "road_dx_m": ROAD_DX, "nodes": nodes,
        "columns": cols
    })
}

/// Runs this shard of the sweep (reusing the stored samples) and writes its CSV and the schema.
pub fn run_dataset(opts: &DatasetOptions) -> Result<DatasetOutcome> {
    let budget = opts.budget.unwrap_or(if opts.quick { 4.0 } else { 60.0 });
    let shard = opts.shard.unwrap_or(Shard { index: 1, count: 1 });
    let specs: Vec<SampleSpec> = sweep(opts.quick)
        .into_iter()
        .enumerate()
        .filter(|(i, _)| shard.contains(*i))
        .map(|(_, s)| s)
        .collect();
    let samples: Vec<Sample> = specs
        .par_iter()
        .map(|spec| -> Result<Sample> {
            let path = opts.out.join("samples").join(format!("{}.json", spec.id));
            let stored = std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| serde_json::from_str::<Sample>(&t).ok())
                .filter(|s| s.budget == budget && &s.spec == spec && simulated_as_now(s, spec));
            if let Some(s) = stored {
                return Ok(s);
            }
            let s = run_sample(spec, budget).within(|| format!("sample {}", spec.id))?;
            write_json_atomic(&path, &s)?;
            eprintln!("dataset: {} done", spec.id);
            Ok(s)
        })
        .collect::<Result<_>>()?;
    let nodes = samples.first().map_or(15, |s| s.node_s.len());
    let mut text = columns(nodes).join(",") + "\n";
    for s in &samples {
        let sp = &s.spec;
        let _ = write!(
            text,
            "{},{},{},{},{},{},{},{}",
            sp.id,
            sp.family,
            sp.height_m,
            sp.length_m,
            sp.speed_kmh,
            s.budget,
            s.omega_ref_reference,
            s.omega_ref_optimised
        );
        for v in s
            .road
            .iter()
            .chain(&s.node_s)
            .chain(&s.damping)
            .chain(&s.stiffness)
        {
            let _ = write!(text, ",{v}");
        }
        text.push('\n');
    }
    let dir = opts.out.join("dataset");
    let file = dir.join(format!("shard-{}-of-{}.csv", shard.index, shard.count));
    write_text_atomic(&file, &text)?;
    write_json_atomic(&dir.join("schema.json"), &schema(nodes))?;
    Ok(DatasetOutcome {
        samples: samples.len(),
        file,
    })
}
