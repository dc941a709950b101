//! The floor forecast's open-loop error on the sharp bump at 10 km/h
//! (docs/control.md#the-floor-forecast-and-its-error): the full truck with the reference seat against the identified FIR (10 cm band), driven by
//! the road height under the front axle and by the front tyre's wheel path, per 0.25 s
//! window; when the floor and the height under the axle first move; and how far the truck is
//! from linear in the bump's height (a(h) against 2 a(h/2)).
//!
//! `cargo run --release --example forecast_error [-- HEIGHT_FACTOR]` (default 1: the 10 cm bump)

use seatopt::control::build::{identified_floor, ControlSettings};
use seatopt::control::floor::RecordedFloor;
use seatopt::control::identify::wheel_path;
use seatopt::simulation::decoupled_seat::{Slider, FLOOR_COLUMNS};
use seatopt::simulation::manoeuvre::{
    front_contact_x, reference_schedule, Manoeuvre, ManoeuvreSettings,
};
use seatopt::simulation::road::{BumpShape, HeightProfile};
use seatopt::study::robustness::scenario::scenario_model;

/// A run's floor acceleration on the grid Δ, the front axle's distance at each sample and
/// the road.
type Record = (Vec<f64>, Vec<f64>, HeightProfile);

/// The reference seat's run over the sharp bump ×`factor`, read on the grid `dt`.
fn run(factor: f64, dt: f64) -> Result<Record, Box<dyn std::error::Error>> {
    let model = scenario_model(10.0, 80.0, 80.0)?;
    let shape = BumpShape::Sharp {
        height: 0.10 * factor,
        up_ramp: 0.10,
        top: 0.25,
        down_ramp: 0.10,
    };
    let m = Manoeuvre::with_bump(&model, shape, &ManoeuvreSettings::default())?;
    let run = m.simulate(&reference_schedule(&model))?;
    let front = front_contact_x(&model, &HeightProfile::flat(-20.0, 40.0)?, &m.initial)?;
    let s = &run.signals;
    let speed = s.column(s.index("forward_speed_mps").ok_or("no speed column")?);
    let h = m.grid.step;
    let mut x = vec![front; speed.len()];
    for k in 1..speed.len() {
        x[k] = x[k - 1] + 0.5 * (speed[k] + speed[k - 1]) * h;
    }
    // Both signals resampled onto the grid dt as the identification reads its run.
    let on_grid = |values: Vec<f64>| RecordedFloor {
        record_step: h,
        values,
        step: dt,
    };
    let floor = on_grid(s.column(s.index(FLOOR_COLUMNS[2]).ok_or("no floor column")?));
    let x = on_grid(x);
    let n = (m.grid.time(m.grid.steps) / dt).floor() as usize;
    let truth = (0..n).map(|k| floor.at(k as f64 * dt)).collect();
    let axle = (0..n).map(|k| x.at(k as f64 * dt)).collect();
    Ok((truth, axle, m.road.clone()))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let factor: f64 = std::env::args().nth(1).map_or(Ok(1.0), |s| s.parse())?;
    let model = scenario_model(10.0, 80.0, 80.0)?;
    let slider = Slider::of(&model).ok_or("no decoupled seat")?;
    let on_path = identified_floor(&model, &ControlSettings::default(), slider.mass)?;
    let height_settings = ControlSettings {
        identification_wheel_path: false,
        ..ControlSettings::default()
    };
    let on_height = identified_floor(&model, &height_settings, slider.mass)?;
    let dt = on_path.step;
    let (truth, axle, road) = run(factor, dt)?;
    let heights: Vec<f64> = axle.iter().map(|&x| road.height_at(x)).collect();
    let paths: Vec<f64> = axle
        .iter()
        .map(|&x| wheel_path(|x| road.height_at(x), x, on_path.wheel_radius))
        .collect();
    let (by_height, by_path) = (on_height.response(&heights), on_path.response(&paths));
    let first = |v: &[f64], tol: f64| v.iter().position(|a| a.abs() > tol).map(|k| k as f64 * dt);
    println!(
        "sharp bump ×{factor}: the floor moves (|a_f| > 0.5 m/s²) from t = {:?} s, the height \
         under the axle from {:?} s",
        first(&truth, 0.5),
        first(&heights, 1e-9)
    );
    println!("window s      | a_f RMS | error RMS: road height | wheel path   (m/s²)");
    let rms = |v: &mut dyn Iterator<Item = f64>, n: usize| {
        (v.map(|x| x * x).sum::<f64>() / n as f64).sqrt()
    };
    let per = (0.25 / dt).round() as usize;
    for w in 0..truth.len() / per {
        let r = w * per..(w + 1) * per;
        let err = |p: &[f64]| rms(&mut r.clone().map(|k| p[k] - truth[k]), per);
        println!(
            "{:5.2}–{:5.2} | {:7.3} | {:22.3} | {:10.3}",
            r.start as f64 * dt,
            r.end as f64 * dt,
            rms(&mut r.clone().map(|k| truth[k]), per),
            err(&by_height),
            err(&by_path)
        );
    }
    let (half, _, _) = run(0.5 * factor, dt)?;
    let n = truth.len().min(half.len());
    let off = rms(&mut (0..n).map(|k| truth[k] - 2.0 * half[k]), n)
        / rms(&mut truth.iter().copied(), truth.len());
    println!("nonlinearity: RMS of a(h) − 2 a(h/2) over RMS of a(h) = {off:.3}");
    Ok(())
}
