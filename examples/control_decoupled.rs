//! The preview controllers on the seat-decoupled model: the reference seat's floor motion on
//! each bump at 10 km/h (recorded at 1 ms), every controller in closed loop
//! (`control::decoupled_loop`), Ω1 and Ω2 as ratios to the reference seat, travel and the
//! controller's compute per call.
//!
//! `cargo run --release --example control_decoupled [-- KEY=VALUE …]` (ControlSettings
//! fields, e.g. `horizon=0.8`).

use seatopt::control::build::{build_controller, ControlContext, ControlSettings, SeatDesign};
use seatopt::control::decoupled_loop::{run_decoupled, LoopSettings};
use seatopt::control::laws::{by_name, LawDesign};
use seatopt::objective::criteria::{dominant_extrema, omega1};
use seatopt::objective::CriterionKind;
use seatopt::simulation::controller::{Controller, EndStops, Measurement, SeatCommand};
use seatopt::simulation::decoupled_seat::{DecoupledSeat, Slider};
use seatopt::simulation::integrator::IntegratorKind;
use seatopt::simulation::manoeuvre::{
    front_contact_x, reference_schedule, Manoeuvre, ManoeuvreSettings,
};
use seatopt::simulation::road::{Bump, HeightProfile, Road};
use seatopt::study::robustness::scenario::scenario_model;

struct Passive(SeatCommand);
impl Controller for Passive {
    fn name(&self) -> &str {
        "reference"
    }
    fn command(&mut self, _: &Measurement<'_>) -> SeatCommand {
        self.0
    }
}

fn criteria(a: &[f64], h: f64) -> [f64; 2] {
    let o1 = omega1(a, &dominant_extrema(a, 10), 1.0);
    let o2 = (a.iter().map(|v| v.powi(4)).sum::<f64>() * h).powf(0.25);
    [o1, o2]
}

fn percentile(v: &[f64], p: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * p).round() as usize]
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
    let nominal = SeatCommand {
        stiffness: seat.reference_stiffness,
        damping: seat.reference_damping,
    };
    let ms = ManoeuvreSettings {
        step: 0.001,
        integrator: IntegratorKind::Rk4FrozenMass,
        ..ManoeuvreSettings::default()
    };
    let stops = EndStops {
        travel: 0.075,
        stiffness: 2e5,
        progressive_stiffness: 1e9,
    };
    for (bump, road) in [
        ("smooth", Road::Bump(Bump::Smooth)),
        ("sharp", Road::Bump(Bump::Sharp)),
    ] {
        let m = Manoeuvre::new(&model, &road, &ms)?;
        let run = m.simulate(&reference_schedule(&model))?;
        let (y, n) = (&m.initial.y, model.dof());
        let initial = [y[slider.coordinate], y[n + slider.coordinate]];
        let rec = DecoupledSeat::from_signals(
            &run.signals,
            m.grid,
            &slider,
            m.initial.seat_preload,
            initial,
        )
        .ok_or("floor record")?;
        let flat = HeightProfile::flat(-20.0, 40.0)?;
        let front = front_contact_x(&model, &flat, &m.initial)?;
        let speed = model.drive.as_ref().map_or(0.0, |d| d.speed);
        let height = |x: f64| m.road.height_at(front + x);
        let ls = LoopSettings {
            period: 0.005,
            lag: 0.01,
            bounds: [(1e4, 1.5e5), (10.0, 4000.0)],
            initial: [nominal.stiffness, nominal.damping],
            stops,
            speed,
            preview: (8.0, 0.05),
        };
        let reference = run_decoupled(&mut Passive(nominal), &rec, &height, &ls);
        let j_ref = criteria(&reference.acceleration, m.grid.step);
        for (ci, criterion) in [CriterionKind::Omega1, CriterionKind::Omega2]
            .into_iter()
            .enumerate()
        {
            // The limit study's passive optimum (c, d) and skyhook gain of this design case
            // (studies/limit/cases/<bump>_<criterion>.json).
            let (d0, gain) = match (bump, ci) {
                ("smooth", 0) => (1284.2, 938.0),
                ("smooth", _) => (1537.9, 1475.0),
                (_, 0) => (3264.9, 4013.0),
                _ => (4000.0, 6650.0),
            };
            let design = LawDesign {
                passive: SeatCommand {
                    stiffness: 1e4,
                    damping: d0,
                },
                schedule: None,
                design_arrival: 0.36,
                design_speed: speed,
                skyhook: gain,
                groundhook: 0.0,
                hybrid: (0.0, 0.0),
                damping_bounds: (10.0, 4000.0),
            };
            let mut sky = by_name("skyhook", &design)?;
            let out = run_decoupled(sky.as_mut(), &rec, &height, &ls);
            let j = criteria(&out.acceleration, m.grid.step);
            let travel = out.travel.iter().fold(0.0_f64, |a, z| a.max(z.abs()));
            println!(
                "{bump} {} {:20} ratio {:.4}  travel {:5.1} mm",
                criterion.name(),
                "skyhook",
                j[ci] / j_ref[ci],
                1e3 * travel
            );
            let nominal = if std::env::var("SOFT").is_ok() {
                design.passive
            } else {
                nominal
            };
            for name in &names {
                let ctx = ControlContext {
                    model: &model,
                    seat: SeatDesign {
                        seat_mass: slider.mass,
                        stiffness_bounds: (1e4, 1.5e5),
                        damping_bounds: (10.0, 4000.0),
                        nominal,
                        travel: 0.075,
                        control_period: 0.005,
                        actuator_lag: 0.01,
                        criterion,
                    },
                    true_floor: Some((m.grid.step, rec.floor[2].clone())),
                };
                let mut c = build_controller(name, &ctx, &settings)?;
                let out = run_decoupled(c.as_mut(), &rec, &height, &ls);
                let j = criteria(&out.acceleration, m.grid.step);
                let travel = out.travel.iter().fold(0.0_f64, |a, z| a.max(z.abs()));
                println!(
                    "{bump} {} {name:20} ratio {:.4}  travel {:5.1} mm  step median {:6.0} us p99 {:6.0} us max {:6.0} us; cpu median {:6.0} us p99 {:6.0} us max {:6.0} us",
                    criterion.name(),
                    j[ci] / j_ref[ci],
                    1e3 * travel,
                    1e6 * percentile(&out.step_seconds, 0.5),
                    1e6 * percentile(&out.step_seconds, 0.99),
                    1e6 * percentile(&out.step_seconds, 1.0),
                    1e6 * percentile(&out.step_cpu_seconds, 0.5),
                    1e6 * percentile(&out.step_cpu_seconds, 0.99),
                    1e6 * percentile(&out.step_cpu_seconds, 1.0),
                );
            }
        }
    }
    Ok(())
}
