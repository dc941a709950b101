//! Cost of one control period of the preview controllers (docs/control.md#the-mpc): the
//! causal floor forecast alone (the identified FIRs over the wheel path of the remembered
//! and previewed road), one MPC step for Ω2 and for Ω1 at the default 0.6 s and at the
//! control study's 1.0 s horizon (forecast, shifted-plan simulation with tangents, condensed QP, interior point,
//! line search), and one preview-LQR step. The controllers are primed by
//! 0.5 s of calls on the smooth bump's preview at 10 km/h, so the bump is in the horizon.
//!
//! Run: `cargo bench --bench control`.

mod common;

use common::measurement;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use seatopt::control::build::{
    build_controller, causal_forecast, ControlContext, ControlSettings, SeatDesign,
};
use seatopt::control::floor::FloorForecast;
use seatopt::objective::CriterionKind;
use seatopt::simulation::controller::{Controller, SeatCommand};
use seatopt::simulation::decoupled_seat::Slider;
use seatopt::study::robustness::scenario::scenario_model;

fn primed(c: &mut dyn Controller, speed: f64) -> f64 {
    let mut preview = vec![0.0; 161];
    for k in 0..100 {
        c.command(&measurement(k as f64 * 0.005, speed, &mut preview));
    }
    0.5
}

fn bench(cr: &mut Criterion) {
    let model = scenario_model(10.0, 80.0, 80.0).expect("model");
    let slider = Slider::of(&model).expect("seat");
    let speed = model.drive.as_ref().expect("drive").speed;
    let settings = ControlSettings::default();
    let context = |criterion| ControlContext {
        model: &model,
        seat: SeatDesign {
            seat_mass: slider.mass,
            stiffness_bounds: (1e4, 1.5e5),
            damping_bounds: (10.0, 4000.0),
            nominal: SeatCommand {
                stiffness: 1e4,
                damping: 1500.0,
            },
            travel: 0.075,
            control_period: 0.005,
            actuator_lag: 0.01,
            criterion,
        },
        true_floor: None,
    };
    let points = (settings.horizon / settings.prediction_step).round() as usize + 1;
    let mut forecast =
        causal_forecast(&model, &settings, slider.mass, points).expect("floor models");
    let mut out = vec![0.0; points];
    let mut preview = vec![0.0; 161];
    cr.bench_function("floor forecast (FIR, 0.6 s)", |b| {
        b.iter(|| forecast.forecast(black_box(&measurement(0.5, speed, &mut preview)), &mut out))
    });
    // The MPC also at the control study's horizon (studies/control.toml: 1.0 s), where the
    // peak rows and blocks are most numerous.
    let study_horizon = ControlSettings {
        horizon: 1.0,
        ..settings.clone()
    };
    for (label, criterion) in [
        ("mpc step, omega2, 1.0 s horizon", CriterionKind::Omega2),
        ("mpc step, omega1, 1.0 s horizon", CriterionKind::Omega1),
    ] {
        let mut c = build_controller("mpc", &context(criterion), &study_horizon).expect("mpc");
        let t = primed(c.as_mut(), speed);
        let mut preview = vec![0.0; 161];
        cr.bench_function(label, |b| {
            b.iter(|| c.command(black_box(&measurement(t, speed, &mut preview))))
        });
    }
    for (label, criterion, name) in [
        ("mpc step, omega2", CriterionKind::Omega2, "mpc"),
        ("mpc step, omega1", CriterionKind::Omega1, "mpc"),
        (
            "lqr-preview-clipped step",
            CriterionKind::Omega1,
            "lqr-preview-clipped",
        ),
        ("lqr-clipped step", CriterionKind::Omega1, "lqr-clipped"),
    ] {
        let mut c = build_controller(name, &context(criterion), &settings).expect(name);
        let t = primed(c.as_mut(), speed);
        let mut preview = vec![0.0; 161];
        cr.bench_function(label, |b| {
            b.iter(|| c.command(black_box(&measurement(t, speed, &mut preview))))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
