//! Cabin-floor motions recorded on the study roads, as rig inputs: the default vehicle with its
//! reference seat over the smooth and sharp bumps (10 km/h, 3 s, the design case of
//! docs/design.md#13-robustness-and-real-time-alternatives) and an ISO 8608 class C road at
//! 40 km/h; the floor's vertical acceleration under the seat (the column every full run records)
//! with its velocity by the trapezoidal rule from rest.

use super::spectra::FloorMotion;
use crate::model::Model;
use crate::objective::seat_value::FLOOR_ACCELERATION_COLUMN;
use crate::simulation::any_road::simulate_on_road;
use crate::simulation::manoeuvre::{
    front_contact_x, reference_schedule, step_for_speed, Manoeuvre, ManoeuvreSettings,
};
use crate::simulation::random_road::{IsoRoadSettings, RoadClass, TwoTrackRoad};
use crate::simulation::road::{Bump, HeightProfile, Road};
use crate::simulation::signals::{col, Signals};
use crate::study::design_case::scenario_model;
use crate::study::error::{Result, StudyError};

/// The floor motion of acceleration `a` at `step`, its velocity by the trapezoidal rule from
/// rest.
fn with_velocity(step: f64, a: Vec<f64>) -> FloorMotion {
    let mut velocity = Vec::with_capacity(a.len());
    let mut v = 0.0;
    for (k, &ak) in a.iter().enumerate() {
        if k > 0 {
            v += 0.5 * step * (a[k - 1] + ak);
        }
        velocity.push(v);
    }
    FloorMotion {
        step,
        acceleration: a,
        velocity,
    }
}

/// The floor motion of a run's signals, its acceleration resampled to `step` (linear between
/// the record's samples, over the record's span).
fn floor_of(signals: &Signals, step: f64) -> Result<FloorMotion> {
    let column = signals
        .index(FLOOR_ACCELERATION_COLUMN)
        .ok_or_else(|| StudyError::Results(format!("no {FLOOR_ACCELERATION_COLUMN} column")))?;
    let a = signals.column(column);
    let record = signals.get(1, col::TIME) - signals.get(0, col::TIME);
    Ok(with_velocity(step, resample(&a, record, step)))
}

/// `a` (step `from`) at the multiples of `to` within its span, linear between samples.
pub fn resample(a: &[f64], from: f64, to: f64) -> Vec<f64> {
    if (from - to).abs() <= 1e-12 * from {
        return a.to_vec();
    }
    let span = (a.len() - 1) as f64 * from;
    let n = (span / to * (1.0 + 1e-12)).floor() as usize + 1;
    (0..n)
        .map(|k| {
            let p = k as f64 * to / from;
            let i = (p.floor() as usize).min(a.len() - 2);
            let r = p - i as f64;
            a[i] + r * (a[i + 1] - a[i])
        })
        .collect()
}

/// The recorded floor motions, named (`smooth-bump`, `sharp-bump`, `road-C-40`), resampled
/// to `step`; `quick` keeps the smooth bump alone. `road_length_m` is the random road's length.
pub fn recorded_floor_motions(
    quick: bool,
    road_length_m: f64,
    step: f64,
) -> Result<Vec<(String, FloorMotion)>> {
    let model = Model::default_vehicle();
    let seat = reference_schedule(&model);
    // Recorded at a 1 ms step (W_k well below its Nyquist frequency), then resampled.
    let settings = ManoeuvreSettings {
        duration: 3.0,
        step: 1e-3,
        ..ManoeuvreSettings::default()
    };
    let mut out = Vec::new();
    let bumps: &[(Road, &str)] = if quick {
        &[(Road::Bump(Bump::Smooth), "smooth-bump")]
    } else {
        &[
            (Road::Bump(Bump::Smooth), "smooth-bump"),
            (Road::Bump(Bump::Sharp), "sharp-bump"),
        ]
    };
    for (road, name) in bumps {
        let run = Manoeuvre::new(&model, road, &settings)?.simulate(&seat)?;
        out.push((name.to_string(), floor_of(&run.signals, step)?));
    }
    if !quick {
        out.push(("road-C-40".into(), random_road(road_length_m, step)?));
    }
    Ok(out)
}

/// The floor motion over an ISO 8608 class C road at 40 km/h (two uncorrelated tracks, seed 1),
/// resampled to `step`.
fn random_road(length: f64, step: f64) -> Result<FloorMotion> {
    let speed_kmh = 40.0;
    let driver = 80.0; // the built-in vehicle's driver, unchanged
    let spec = scenario_model(speed_kmh, driver, driver)?;
    let v = speed_kmh / 3.6;
    let flat = HeightProfile::flat(-20.0, 20.0)?;
    let lead = 2.0;
    let settings = ManoeuvreSettings {
        duration: (lead + length - 1.0) / v,
        step: step_for_speed(speed_kmh),
        ..ManoeuvreSettings::default()
    };
    let m = Manoeuvre::on_profile(&spec, &flat, &settings)?.with_stable_integrator();
    let x0 = front_contact_x(&spec, &flat, &m.initial)? + lead;
    let road = TwoTrackRoad::iso8608(&IsoRoadSettings::new(RoadClass::C, 1, x0, length))?;
    let run = simulate_on_road(&m, &road, &reference_schedule(&spec))?;
    floor_of(&run.signals, step)
}
