//! The preview controllers in the full truck model at 10 km/h on both bumps, for Ω1 and Ω2:
//! the reference seat, clipped skyhook (the limit study's passive optimum and gain of each
//! design case, studies/limit/cases), the two clipped LQRs, MPC and the MPC oracle (handed
//! the reference run's floor acceleration: an upper bound, not causal). Every controller
//! goes through the same sampling (T_c = 5 ms) and actuator lag (10 ms). Prints the ratio of
//! the criterion to the reference seat's, the largest travel and the compute per call.
//!
//! `cargo run --release --example control_full [-- only=mpc,… KEY=VALUE …]`

use seatopt::control::build::{build_controller, ControlContext, ControlSettings, SeatDesign};
use seatopt::control::laws::{by_name, LawDesign};
use seatopt::objective::criteria::{dominant_extrema, omega1, omega2, trapezoid_weights};
use seatopt::objective::CriterionKind;
use seatopt::simulation::controlled::ControlSettings as Sampling;
use seatopt::simulation::controller::{Controller, SeatCommand};
use seatopt::simulation::decoupled_seat::{Slider, FLOOR_COLUMNS};
use seatopt::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, Road};
use seatopt::study::robustness::scenario::scenario_model;

fn criterion_of(run: &seatopt::simulation::controlled::ControlledRun, ci: usize) -> (f64, f64) {
    let s = &run.run.signals;
    let a = s.column(1);
    let times = s.column(0);
    let w = trapezoid_weights(&times);
    let duration = times.last().copied().unwrap_or(1.0);
    let j = if ci == 0 {
        omega1(&a, &dominant_extrema(&a, 10), 1.0)
    } else {
        omega2(&a, &w, 1.0, duration)
    };
    let travel = s
        .index("seat_travel_m")
        .map(|c| s.column(c).iter().fold(0.0_f64, |m, z| m.max(z.abs())))
        .unwrap_or(f64::NAN);
    (j, travel)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut settings = ControlSettings::default();
    let mut names = vec!["lqr-clipped", "lqr-preview-clipped", "mpc", "mpc-oracle"];
    for arg in std::env::args().skip(1) {
        if let Some(list) = arg.strip_prefix("only=") {
            names = list
                .split(',')
                .map(|s| &*Box::leak(s.to_string().into_boxed_str()))
                .collect();
            continue;
        }
        let (k, v) = arg.split_once('=').ok_or("arguments are KEY=VALUE")?;
        let mut json = serde_json::to_value(&settings)?;
        json[k] = serde_json::from_str(v)?;
        settings = serde_json::from_value(json)?;
    }
    let model = scenario_model(10.0, 80.0, 80.0)?;
    let slider = Slider::of(&model).ok_or("no decoupled seat")?;
    let seat = model.seat.as_ref().ok_or("no seat")?;
    let reference = SeatCommand {
        stiffness: seat.reference_stiffness,
        damping: seat.reference_damping,
    };
    let sampling = Sampling::default();
    let speed = model.drive.as_ref().map_or(0.0, |d| d.speed);
    for (bump, road) in [
        ("smooth", Road::Bump(Bump::Smooth)),
        ("sharp", Road::Bump(Bump::Sharp)),
    ] {
        let m = Manoeuvre::new(&model, &road, &ManoeuvreSettings::default())?;
        for (ci, criterion) in [CriterionKind::Omega1, CriterionKind::Omega2]
            .into_iter()
            .enumerate()
        {
            let (d0, gain) = match (bump, ci) {
                ("smooth", 0) => (1284.2, 938.0),
                ("smooth", _) => (1537.9, 1475.0),
                (_, 0) => (3264.9, 4013.0),
                _ => (4000.0, 6650.0),
            };
            let mut design = LawDesign {
                passive: reference,
                schedule: None,
                design_arrival: 0.36,
                design_speed: speed,
                skyhook: gain,
                groundhook: 0.0,
                hybrid: (0.0, 0.0),
                damping_bounds: sampling.damping_bounds,
            };
            let mut passive = by_name("passive", &design)?;
            let base = m.simulate_controlled(passive.as_mut(), &sampling)?;
            let (j_ref, _) = criterion_of(&base, ci);
            let floor_col = base.run.signals.index(FLOOR_COLUMNS[2]).ok_or("floor")?;
            let true_floor = (base.step, base.run.signals.column(floor_col));
            design.passive = SeatCommand {
                stiffness: 1e4,
                damping: d0,
            };
            let mut sky = by_name("skyhook", &design)?;
            let out = m.simulate_controlled(sky.as_mut(), &sampling)?;
            let (j, travel) = criterion_of(&out, ci);
            println!(
                "{bump} {} {:20} ratio {:.4}  travel {:5.1} mm",
                criterion.name(),
                "skyhook",
                j / j_ref,
                1e3 * travel
            );
            for name in &names {
                let ctx = ControlContext {
                    model: &model,
                    seat: SeatDesign {
                        seat_mass: slider.mass,
                        stiffness_bounds: sampling.stiffness_bounds,
                        damping_bounds: sampling.damping_bounds,
                        nominal: design.passive,
                        travel: 0.075,
                        control_period: sampling.control_period,
                        actuator_lag: sampling.actuator_time_constant,
                        criterion,
                    },
                    true_floor: Some(true_floor.clone()),
                };
                let mut c: Box<dyn Controller> = build_controller(name, &ctx, &settings)?;
                let out = m.simulate_controlled(c.as_mut(), &sampling)?;
                let (j, travel) = criterion_of(&out, ci);
                let t = out.compute_times();
                println!(
                    "{bump} {} {name:20} ratio {:.4}  travel {:5.1} mm  step median {:6.0} us p99 {:6.0} us max {:6.0} us",
                    criterion.name(),
                    j / j_ref,
                    1e3 * travel,
                    t.median_us,
                    t.p99_us,
                    t.max_us,
                );
            }
        }
    }
    Ok(())
}
