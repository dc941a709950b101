//! Cost of one control period of the learned policy (docs/policy.md#real-time): features from
//! the measurement and preview (the causal floor forecast at its 19 points among them, on the
//! truck at 10 and at 5 km/h), the network (the committed `studies/policy.json`: with
//! members, every network), the command. The target is 50 µs per period (`step_p99_us` in
//! `study control` reports the same call inside the closed loop).
//!
//! Run: `cargo bench --bench policy`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use seatopt::control::build::{causal_forecast, ControlSettings};
use seatopt::control::policy::{
    forecast_len, FeatureTracker, PolicyController, PolicyFile, PolicyNetwork,
};
use seatopt::objective::CriterionKind;
use seatopt::simulation::controller::{Controller, Measurement, SeatCommand};
use seatopt::simulation::decoupled_seat::Slider;
use seatopt::simulation::road::BumpShape;
use seatopt::study::robustness::scenario::scenario_model;

fn bench(cr: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/policy.json");
    let file = PolicyFile::read(&path).expect("the committed policy");
    // 10 km/h, the design speed, and 5 km/h, the control study's slowest: the forecast's
    // memory is longest there (431 taps against 291).
    for speed_kmh in [10.0, 5.0] {
        step(cr, &file, speed_kmh);
    }
}

fn step(cr: &mut Criterion, file: &PolicyFile, speed_kmh: f64) {
    let nominal = SeatCommand {
        stiffness: 2e4,
        damping: 1000.0,
    };
    let model = scenario_model(speed_kmh, 80.0, 80.0).expect("model");
    let slider = Slider::of(&model).expect("seat");
    let speed = model.drive.as_ref().expect("drive").speed;
    let settings = ControlSettings::default();
    let points = forecast_len(settings.prediction_step);
    let forecast = causal_forecast(&model, &settings, slider.mass, points).expect("floor models");
    let tracker = FeatureTracker::new(
        (nominal, CriterionKind::Omega1, slider.mass),
        (0.005, 0.01),
        forecast,
    )
    .expect("forecast step");
    let network = PolicyNetwork::new(file.clone()).expect("valid");
    let mut policy = PolicyController::new(network, tracker);
    let bump = BumpShape::smooth();
    let mut preview = vec![0.0; 161];
    let mut k = 0usize;
    // A 6 s pass over the bump, as a control study's scenario, then again.
    let name = if speed_kmh == 10.0 {
        "policy step (features + network)".to_string()
    } else {
        format!("policy step at {speed_kmh} km/h")
    };
    cr.bench_function(&name, |b| {
        b.iter(|| {
            if k.is_multiple_of(1200) {
                policy.reset();
            }
            let t = (k % 1200) as f64 * 0.005;
            k += 1;
            for (i, p) in preview.iter_mut().enumerate() {
                *p = bump.height_at(speed * t + i as f64 * 0.05 - 1.0);
            }
            let m = Measurement {
                time: t,
                speed,
                travel: -0.01,
                relative_velocity: 0.05,
                seat_velocity: 0.02,
                seat_acceleration: 0.5,
                floor_acceleration: 1.0,
                preview: &preview,
                preview_spacing: 0.05,
            };
            black_box(policy.command(black_box(&m)))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
