//! The preview controllers against independent formulations: the identified floor model
//! against the full truck on roads it was not identified on, and the MPC in closed loop with
//! the seat-decoupled model against the reference seat and clipped skyhook.

use seatopt::control::build::{
    build_controller, identified_floor, ControlContext, ControlSettings, SeatDesign,
};
use seatopt::control::decoupled_loop::{run_decoupled, LoopSettings};
use seatopt::control::floor::RecordedFloor;
use seatopt::control::identify::wheel_path;
use seatopt::control::laws::{by_name, LawDesign};
use seatopt::objective::criteria::{omega2, trapezoid_weights};
use seatopt::objective::CriterionKind;
use seatopt::simulation::controller::{EndStops, SeatCommand};
use seatopt::simulation::decoupled_seat::{DecoupledSeat, Slider, FLOOR_COLUMNS};
use seatopt::simulation::manoeuvre::{
    front_contact_x, reference_schedule, Manoeuvre, ManoeuvreSettings,
};
use seatopt::simulation::road::{Bump, HeightProfile, Road};
use seatopt::study::robustness::scenario::scenario_model;

/// The FIR identified at 10 km/h on random bumps (up to 10 cm) predicts the full model's
/// floor acceleration on the two speed bumps (held out), open loop over the whole run (no
/// correction by the measured floor), with RMS and peak errors below 35 % and 40 % of the
/// signal's (measured: RMS smooth 30 %, sharp 22 %; peak 22 %, 31 %). Its input is the front
/// tyre's wheel path; on the road height under the axle the same FIR missed by 44 % and 51 %
/// RMS, 59 % and 99 % at the peak (the tyre meets the sharp bump's edge 60 ms before the
/// contact point does). What error remains separates `mpc` from `mpc-oracle`
/// (docs/control.md).
#[test]
fn identified_floor_model_predicts_the_full_truck_on_held_out_bumps() {
    let model = scenario_model(10.0, 80.0, 80.0).unwrap();
    let settings = ControlSettings::default();
    let slider = Slider::of(&model).unwrap();
    let floor = identified_floor(&model, &settings, slider.mass).unwrap();
    for road in [Road::Bump(Bump::Smooth), Road::Bump(Bump::Sharp)] {
        let m = Manoeuvre::new(&model, &road, &ManoeuvreSettings::default()).unwrap();
        let run = m.simulate(&reference_schedule(&model)).unwrap();
        let col = run.signals.index(FLOOR_COLUMNS[2]).unwrap();
        let full = run.signals.column(col);
        let flat = HeightProfile::flat(-20.0, 40.0).unwrap();
        let front = front_contact_x(&model, &flat, &m.initial).unwrap();
        let dt = floor.step;
        let samples = (m.grid.time(m.grid.steps) / dt).floor() as usize;
        let heights: Vec<f64> = (0..samples)
            .map(|k| {
                let x = front + floor.speed * k as f64 * dt;
                wheel_path(|x| m.road.height_at(x), x, floor.wheel_radius)
            })
            .collect();
        let predicted = floor.response(&heights);
        let full = RecordedFloor {
            record_step: m.grid.step,
            values: full,
            step: dt,
        };
        let truth: Vec<f64> = (0..samples).map(|k| full.at(k as f64 * dt)).collect();
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let error: Vec<f64> = predicted.iter().zip(&truth).map(|(p, t)| p - t).collect();
        let peak = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let (rel_rms, rel_peak) = (rms(&error) / rms(&truth), peak(&error) / peak(&truth));
        eprintln!(
            "{}: RMS error {rel_rms:.3}, peak error {rel_peak:.3} of the signal's",
            road.name()
        );
        assert!(
            rel_rms < 0.35,
            "{}: relative RMS error {rel_rms}",
            road.name()
        );
        assert!(
            rel_peak < 0.40,
            "{}: relative peak error {rel_peak}",
            road.name()
        );
    }
}

/// On the seat-decoupled model (the reference seat's floor motion on the smooth bump at
/// 10 km/h), MPC for Ω2 beats both the reference seat and clipped skyhook (the limit study's
/// passive optimum and gain), and keeps the travel inside the end stops.
#[test]
fn mpc_beats_the_reference_seat_and_skyhook_on_the_decoupled_seat() {
    let model = scenario_model(10.0, 80.0, 80.0).unwrap();
    let slider = Slider::of(&model).unwrap();
    let ms = ManoeuvreSettings::default();
    let m = Manoeuvre::new(&model, &Road::Bump(Bump::Smooth), &ms).unwrap();
    let run = m.simulate(&reference_schedule(&model)).unwrap();
    let (y, n) = (&m.initial.y, model.dof());
    let initial = [y[slider.coordinate], y[n + slider.coordinate]];
    let rec = DecoupledSeat::from_signals(
        &run.signals,
        m.grid,
        &slider,
        m.initial.seat_preload,
        initial,
    )
    .unwrap();
    let flat = HeightProfile::flat(-20.0, 40.0).unwrap();
    let front = front_contact_x(&model, &flat, &m.initial).unwrap();
    let speed = model.drive.as_ref().unwrap().speed;
    let height = |x: f64| m.road.height_at(front + x);
    let seat = model.seat.as_ref().unwrap();
    let reference = SeatCommand {
        stiffness: seat.reference_stiffness,
        damping: seat.reference_damping,
    };
    let ls = LoopSettings {
        period: 0.004,
        lag: 0.01,
        bounds: [(1e4, 1.5e5), (10.0, 4000.0)],
        initial: [reference.stiffness, reference.damping],
        stops: EndStops {
            travel: 0.075,
            stiffness: 2e5,
            progressive_stiffness: 1e9,
        },
        speed,
        preview: (8.0, 0.05),
    };
    let times: Vec<f64> = (0..=m.grid.steps).map(|k| m.grid.time(k)).collect();
    let w = trapezoid_weights(&times);
    let score = |a: &[f64]| omega2(a, &w, 1.0, 3.0);
    let design = LawDesign {
        passive: SeatCommand {
            stiffness: 1e4,
            damping: 1537.9,
        },
        schedule: None,
        design_arrival: 0.36,
        design_speed: speed,
        skyhook: 1475.0,
        groundhook: 0.0,
        hybrid: (0.0, 0.0),
        damping_bounds: (10.0, 4000.0),
    };
    let j_ref = score(
        &run_decoupled(
            by_name(
                "passive",
                &LawDesign {
                    passive: reference,
                    ..design.clone()
                },
            )
            .unwrap()
            .as_mut(),
            &rec,
            &height,
            &ls,
        )
        .acceleration,
    );
    let j_sky = score(
        &run_decoupled(
            by_name("skyhook", &design).unwrap().as_mut(),
            &rec,
            &height,
            &ls,
        )
        .acceleration,
    );
    let ctx = ControlContext {
        model: &model,
        seat: SeatDesign {
            seat_mass: slider.mass,
            stiffness_bounds: (1e4, 1.5e5),
            damping_bounds: (10.0, 4000.0),
            nominal: design.passive,
            travel: 0.075,
            control_period: 0.004,
            actuator_lag: 0.01,
            criterion: CriterionKind::Omega2,
        },
        true_floor: None,
    };
    let mut mpc = build_controller("mpc", &ctx, &ControlSettings::default()).unwrap();
    let out = run_decoupled(mpc.as_mut(), &rec, &height, &ls);
    let j_mpc = score(&out.acceleration);
    let travel = out.travel.iter().fold(0.0_f64, |a, z| a.max(z.abs()));
    eprintln!(
        "Ω2 ratios: skyhook {:.4}, mpc {:.4}; travel {travel:.4} m",
        j_sky / j_ref,
        j_mpc / j_ref
    );
    assert!(j_mpc < 0.95 * j_sky, "mpc {j_mpc} vs skyhook {j_sky}");
    assert!(j_mpc < 0.5 * j_ref, "mpc {j_mpc} vs reference {j_ref}");
    assert!(travel < 0.075, "travel {travel}");
    // The oracle needs the true floor; without it the constructor refuses by name.
    let err = build_controller("mpc-oracle", &ctx, &ControlSettings::default())
        .err()
        .unwrap();
    assert!(err.to_string().contains("true floor"), "{err}");
    assert!(build_controller("nonesuch", &ctx, &ControlSettings::default()).is_err());
}
