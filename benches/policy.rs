//! Cost of one control period of the learned policy (docs/policy.md#real-time): features from
//! the measurement and preview (the causal floor forecast at its 19 points among them, on the
//! truck at 10 and at 5 km/h), the network (the committed `studies/policy.json`: with
//! members, every network), its end-stop guard and filter, the command; and the filter alone
//! in its worst case (bisecting), which those passes, near the middle, do not reach. The target is 50 µs per period (`step_p99_us` in
//! `study control` reports the same call inside the closed loop).
//!
//! Before criterion's timing of each case, ten passes are timed call by call with the
//! study's clock (thread CPU time, `timed_call`) and their median, 99th percentile and
//! maximum printed: the bench's own check of the p99 target.
//!
//! Run: `cargo bench --bench policy`.

mod common;

use common::measurement;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use seatopt::control::build::{causal_forecast, ControlSettings};
use seatopt::control::policy::{
    forecast_len, FeatureTracker, PolicyController, PolicyFile, PolicyNetwork, SeatNow, INPUTS,
};
use seatopt::objective::CriterionKind;
use seatopt::simulation::controlled::{timed_call, ComputeTimes};
use seatopt::simulation::controller::{Controller, SeatCommand};
use seatopt::simulation::decoupled_seat::Slider;
use seatopt::study::robustness::scenario::scenario_model;

/// Control periods in one 6 s pass.
const PASS: usize = 1200;

fn bench(cr: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/policy.json");
    let file = PolicyFile::read(&path).expect("the committed policy");
    // 10 km/h, the design speed, and 5 km/h, the control study's slowest: the forecast's
    // memory is longest there (431 taps against 291).
    for speed_kmh in [10.0, 5.0] {
        step(cr, &file, speed_kmh);
    }
    filter_worst_case(cr, &file);
}

/// The end-stop filter alone where it bisects (the network's damping would run the seat
/// beyond the limit, the largest would not): eight predictions, its most per call. On the
/// passes above it predicts once per call (the seat near the middle).
fn filter_worst_case(cr: &mut Criterion, file: &PolicyFile) {
    let Some(filter) = file.end_stop_filter else {
        return;
    };
    let now = SeatNow {
        travel: 0.05,
        relative_velocity: 0.6,
        realised: SeatCommand {
            stiffness: 1e4,
            damping: 500.0,
        },
        mass: 140.0,
        lag: 0.01,
    };
    let x = [0.0; INPUTS];
    let c = SeatCommand {
        stiffness: 1e4,
        damping: 100.0,
    };
    let out = filter.apply(c, &now, &x, file.damping_bounds.1);
    assert!(
        out.damping > c.damping && out.damping < file.damping_bounds.1,
        "the case bisects: {out:?}"
    );
    cr.bench_function("end-stop filter, bisecting (its worst case)", |b| {
        b.iter(|| black_box(filter.apply(black_box(c), &now, &x, file.damping_bounds.1)))
    });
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
    .expect("forecast step")
    .reusing_past(); // as `study control` runs it
    let network = PolicyNetwork::new(file.clone()).expect("valid");
    let mut policy = PolicyController::new(network, tracker);
    let mut preview = vec![0.0; 161];
    // The distribution the study reports (`step_p99_us`): each call's thread CPU time
    // (`timed_call`, the study's clock) over ten passes.
    let (mut wall, mut cpu) = (Vec::with_capacity(PASS * 10), Vec::with_capacity(PASS * 10));
    for _ in 0..10 {
        policy.reset();
        for k in 0..PASS {
            // Period k of a 6 s pass over the bump, as a control study's scenario.
            let m = measurement(k as f64 * 0.005, speed, &mut preview);
            black_box(timed_call(&mut wall, &mut cpu, || policy.command(&m)));
        }
    }
    let times = ComputeTimes::of(&cpu);
    println!(
        "policy step at {speed_kmh} km/h, thread CPU time of {} calls: median {:.1} µs, \
         p99 {:.1} µs, max {:.1} µs",
        cpu.len(),
        times.median_us,
        times.p99_us,
        times.max_us
    );
    let name = if speed_kmh == 10.0 {
        "policy step (features + network)".to_string()
    } else {
        format!("policy step at {speed_kmh} km/h")
    };
    let mut k = 0usize;
    policy.reset();
    cr.bench_function(&name, |b| {
        b.iter(|| {
            if k.is_multiple_of(PASS) {
                policy.reset();
            }
            let t = (k % PASS) as f64 * 0.005;
            k += 1;
            black_box(policy.command(black_box(&measurement(t, speed, &mut preview))))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
