//! The integrators (docs/design.md#6-initial-state-and-integration): fourth-order convergence to
//! the analytic damped oscillator, the default integrator's criteria against a 0.25 ms RK4 run of
//! the truck on both bumps, 30 s on a flat road with the tyre forces at their static values, and
//! restarts that reproduce the full run bit for bit; below 8 km/h the default step is refused for
//! RK4 and ETDRK4 takes over.

mod common;

use common::restarted_and_full_signals;
use seatopt::model::Model;
use seatopt::objective::metrics::Scoring;
use seatopt::simulation::integrator::IntegratorKind;
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings, RK4_STEP};
use seatopt::simulation::road::{Bump, HeightProfile, Road};
use seatopt::simulation::seat::SeatSchedule;
use seatopt::simulation::signals::col;

/// One mass on a spring–damper to the ground: m = 100 kg, k = 1e5 N/m, c = 632.5 N·s/m
/// (ω = 31.6 rad/s, ζ = 0.1), no gravity.
const OSCILLATOR: &str = r#"
name = "damped oscillator"
gravity = 0.0

[[body]]
name = "mass"
parent = "ground"
joints = [{ kind = "Tz", coordinate = "z" }]
mass = 100.0
inertia = [1.0, 1.0, 1.0]

[[spring_damper]]
name = "spring"
body_a = "mass"
point_a = [0.0, 0.0, 0.0]
body_b = "ground"
point_b = [0.0, 0.0, 0.0]
direction = "z"
stiffness = 1.0e5
damping = 632.4555320336759
"#;

fn flat_road() -> HeightProfile {
    HeightProfile::flat(-20.0, 200.0).unwrap()
}

/// Largest |z(t) − z_exact(t)| over 1 s from z(0) = 0.01 m at rest, with step `h`.
fn oscillator_error(integrator: IntegratorKind, h: f64) -> f64 {
    let model = Model::from_toml_str(OSCILLATOR, "oscillator.toml").unwrap();
    let settings = ManoeuvreSettings {
        step: h,
        duration: 1.0,
        integrator,
        ..Default::default()
    };
    let m = Manoeuvre::on_profile(&model, &flat_road(), &settings).unwrap();
    let mut y0 = m.initial.y.clone();
    let x0 = 0.01;
    y0[0] = x0;
    let run = m
        .simulate_from(&SeatSchedule::constant(0.0, 0.0), 0, &y0, |_, _| {})
        .unwrap();
    let (w, zeta): (f64, f64) = ((1e5f64 / 100.0).sqrt(), 0.1);
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let exact =
        |t: f64| (-zeta * w * t).exp() * x0 * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
    let z = run.signals.column(run.signals.index("q_z_m").unwrap());
    let t = run.signals.column(col::TIME);
    t.iter()
        .zip(&z)
        .map(|(&t, &z)| (z - exact(t)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn every_integrator_converges_to_the_damped_oscillator_at_fourth_order() {
    for integrator in IntegratorKind::ALL {
        let coarse = oscillator_error(integrator, 4e-3);
        let fine = oscillator_error(integrator, 2e-3);
        // (ωh)⁴ = 2.6e-4 at 4 ms: a fourth-order method is within ~1e-6 of x0 = 0.01 m.
        assert!(
            coarse < 1e-7,
            "{}: error {coarse} m at 4 ms",
            integrator.name()
        );
        let ratio = coarse / fine;
        assert!(
            (12.0..20.0).contains(&ratio),
            "{}: halving the step divides the error by {ratio} (fourth order: 16)",
            integrator.name()
        );
    }
}

/// Ω_ref, peak and RMS of the reference seat's acceleration.
fn criteria(model: &Model, road: &Road, settings: &ManoeuvreSettings) -> [f64; 3] {
    let m = Manoeuvre::new(model, road, settings).unwrap();
    let run = m.simulate(&reference_schedule(model)).unwrap();
    let a = run.signals.column(col::SEAT_ACC);
    let c = Scoring::paper(&m.grid).metrics(&a);
    [c.omega_ref, c.peak_acc, c.rms_acc]
}

#[test]
fn default_etdrk4_and_frozen_mass_rk4_match_a_quarter_millisecond_rk4_run_within_0_1_percent() {
    let model = Model::default_vehicle();
    let reference = ManoeuvreSettings {
        step: 2.5e-4,
        integrator: IntegratorKind::Rk4,
        ..Default::default()
    };
    let at_rk4_step = |integrator| ManoeuvreSettings {
        step: RK4_STEP,
        integrator,
        ..Default::default()
    };
    // The default, etdrk4-substeps at 4 ms, resolves the contact events by substeps (plain
    // ETDRK4 at 4 ms: 0.23 % off on the sharp bump, docs/speed.md).
    assert_eq!(ManoeuvreSettings::default().step, 4e-3);
    for shape in [Road::Bump(Bump::Smooth), Road::Bump(Bump::Sharp)] {
        let exact = criteria(&model, &shape, &reference);
        for settings in [
            ManoeuvreSettings::default(),
            at_rk4_step(IntegratorKind::Etdrk4),
            at_rk4_step(IntegratorKind::Rk4FrozenMass),
        ] {
            let got = criteria(&model, &shape, &settings);
            for (name, (g, e)) in ["Ω_ref", "peak", "RMS"].iter().zip(got.iter().zip(&exact)) {
                assert!(
                    (g / e - 1.0).abs() < 1e-3,
                    "{} at {} s, {shape:?}: {name} {g} vs {e} (0.25 ms RK4)",
                    settings.integrator.name(),
                    settings.step
                );
            }
        }
    }
}

/// Runs 30 s on a flat road and checks that every tyre keeps its initial forces and the
/// speed its set point.
fn flat_road_stays_steady(settings: &ManoeuvreSettings) {
    let model = Model::default_vehicle();
    let m = Manoeuvre::on_profile(&model, &flat_road(), settings).unwrap();
    let run = m.simulate(&reference_schedule(&model)).unwrap();
    let s = &run.signals;
    let label = format!("{} at {} s", settings.integrator.name(), settings.step);
    for tyre in ["front_left", "front_right", "rear_left", "rear_right"] {
        let fz = s.column(s.index(&format!("tyre_{tyre}_fz_N")).unwrap());
        let fx = s.column(s.index(&format!("tyre_{tyre}_fx_N")).unwrap());
        let (fz0, fx0) = (fz[0], fx[0]);
        let dz = fz.iter().map(|v| (v - fz0).abs()).fold(0.0, f64::max);
        let dx = fx.iter().map(|v| (v - fx0).abs()).fold(0.0, f64::max);
        assert!(
            dz < 1e-3 * fz0,
            "{label}: {tyre} F_z drifts by {dz} N from {fz0} N"
        );
        assert!(
            dx < 1.0,
            "{label}: {tyre} F_x drifts by {dx} N from {fx0} N"
        );
    }
    let speed = s.column(s.index("forward_speed_mps").unwrap());
    let set = 10.0 / 3.6;
    assert!(
        speed.iter().all(|v| (v / set - 1.0).abs() < 1e-3),
        "{label}: the speed leaves ±0.1 % of the set point"
    );
}

#[test]
fn thirty_seconds_on_a_flat_road_keep_the_static_tyre_forces_and_the_speed() {
    // The default, etdrk4-substeps at 4 ms: ETDRK4 integrates the wheel-spin mode exactly,
    // stable where RK4 (limit between 1.5 and 1.75 ms at 10 km/h) is not.
    flat_road_stays_steady(&ManoeuvreSettings {
        duration: 30.0,
        ..Default::default()
    });
    flat_road_stays_steady(&ManoeuvreSettings {
        duration: 30.0,
        step: 3e-3,
        integrator: IntegratorKind::Etdrk4,
        ..Default::default()
    });
    flat_road_stays_steady(&ManoeuvreSettings {
        duration: 30.0,
        step: RK4_STEP,
        integrator: IntegratorKind::Rk4FrozenMass,
        ..Default::default()
    });
}

#[test]
fn a_run_restarted_from_a_stored_state_reproduces_the_full_run_bit_for_bit() {
    let model = Model::default_vehicle();
    for integrator in IntegratorKind::ALL {
        let step = match integrator {
            IntegratorKind::Etdrk4Substeps => 4e-3,
            _ => RK4_STEP,
        };
        let settings = ManoeuvreSettings {
            duration: 0.6,
            step,
            integrator,
            ..Default::default()
        };
        let m = Manoeuvre::new(&model, &Road::Bump(Bump::Sharp), &settings).unwrap();
        let seat = reference_schedule(&model);
        // 0.2 s is step 50 at 4 ms, between two refreshes of etdrk4-substeps' mass matrix
        // (every 4 steps): its restart step is 48. 0.42 s has the front tyres on the bump.
        for t in [0.2, 0.42] {
            let k = m.restart_step_at_or_before(t);
            assert_eq!(k % integrator.restart_interval(), 0);
            assert!(m.grid.step_at_or_before(t) - k < integrator.restart_interval());
            let (restarted, full) = restarted_and_full_signals(&m, &seat, k);
            assert_eq!(
                restarted,
                full,
                "{}: the run restarted at step {k} differs",
                integrator.name()
            );
        }
    }
}

#[test]
fn below_8_km_h_the_default_step_is_refused_for_rk4_and_etdrk4_takes_over_within_0_1_percent() {
    use seatopt::study::robustness::scenario::scenario_model;
    let at = |kmh: f64| scenario_model(kmh, 80.0, 80.0).unwrap();
    let (slow, design) = (at(5.0), at(10.0));
    let rk4 = ManoeuvreSettings {
        step: RK4_STEP,
        integrator: IntegratorKind::Rk4FrozenMass,
        ..Default::default()
    };
    let m = Manoeuvre::new(&slow, &Road::Bump(Bump::Sharp), &rk4).unwrap();
    let m10 = Manoeuvre::new(&design, &Road::Bump(Bump::Sharp), &rk4).unwrap();
    // The wheel-spin rate C_slip R² / (I V) doubles when the speed halves.
    assert!(
        (m.slip_mode_rate / m10.slip_mode_rate - 2.0).abs() < 0.02,
        "rates {} and {} 1/s",
        m.slip_mode_rate,
        m10.slip_mode_rate
    );
    // At 10 km/h the default step is within the usable limit (measured: RK4 unstable at
    // 1.75 ms), at 5 km/h it is not: the run is refused with the remedies named.
    let h10 = m10.max_stable_step().unwrap();
    assert!(h10 > 1.25e-3 && h10 < 1.75e-3, "10 km/h: {h10} s");
    let err = m
        .simulate(&reference_schedule(&slow))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("step = 0.00125 s") && err.contains("5.0 km/h") && err.contains("etdrk4"),
        "{err}"
    );
    // with_stable_integrator switches to ETDRK4, which matches a fine RK4 run: its front tyres
    // keep their static F_x before the bump (RK4 at 1.25 ms swung them by ±5.8 kN) and its
    // criteria are within 0.1 %.
    let m = m.with_stable_integrator();
    assert_eq!(m.integrator, IntegratorKind::Etdrk4);
    assert_eq!(
        m10.with_stable_integrator().integrator,
        IntegratorKind::Rk4FrozenMass
    );
    let run = m.simulate(&reference_schedule(&slow)).unwrap();
    let s = &run.signals;
    let fx = s.column(s.index("tyre_front_left_fx_N").unwrap());
    let before_bump = &fx[..(0.4 / m.grid.step) as usize];
    let spread = before_bump
        .iter()
        .map(|v| (v - fx[0]).abs())
        .fold(0.0, f64::max);
    assert!(spread < 1.0, "F_x swings by {spread} N before the bump");
    let fine = ManoeuvreSettings {
        step: 1.25e-4,
        integrator: IntegratorKind::Rk4,
        ..Default::default()
    };
    let exact = criteria(&slow, &Road::Bump(Bump::Sharp), &fine);
    let a = s.column(col::SEAT_ACC);
    let c = Scoring::paper(&m.grid).metrics(&a);
    for (name, (g, e)) in ["Ω_ref", "peak", "RMS"]
        .iter()
        .zip([c.omega_ref, c.peak_acc, c.rms_acc].iter().zip(&exact))
    {
        assert!((g / e - 1.0).abs() < 1e-3, "5 km/h {name}: {g} vs {e}");
    }
}
