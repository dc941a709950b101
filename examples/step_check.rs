//! The default integrator and step (etdrk4-substeps, 4 ms) against RK4 at 0.25 ms where the
//! robustness study takes the truck: both bumps at 5–20 km/h and the ISO 8608 roads of
//! classes A and C at 20–60 km/h (a 60 m stretch), with a fixed 4 ms, with `step_for_speed`
//! and with rk4-frozen-mass at 1.25 ms. Prints Ω_ref, peak and RMS of the reference seat and
//! the largest relative deviation of the three. Then the twelve certified optima of
//! studies/best-known.json at the design speed: each case's criterion, Ω_ref, peak and RMS.
//!
//! `cargo run --release --example step_check`

use seatopt::objective::Scoring;
use seatopt::objective::{Objective, SeatObjective};
use seatopt::simulation::any_road::simulate_on_road;
use seatopt::simulation::integrator::IntegratorKind;
use seatopt::simulation::manoeuvre::{
    front_contact_x, reference_schedule, step_for_speed, Manoeuvre, ManoeuvreSettings,
};
use seatopt::simulation::random_road::{IsoRoadSettings, RoadClass, TwoTrackRoad};
use seatopt::simulation::road::{Bump, HeightProfile, Road};
use seatopt::simulation::signals::{col, Signals};
use seatopt::study::case::case_settings;
use seatopt::study::certify::BestKnownFile;
use seatopt::study::definition::StudyDefinition;
use seatopt::study::inputs::load_vehicle;
use seatopt::study::robustness::scenario::scenario_model;

fn criteria(m: &Manoeuvre<'_>, s: &Signals) -> [f64; 3] {
    let c = Scoring::paper(&m.grid).metrics(&s.column(col::SEAT_ACC));
    [c.omega_ref, c.peak_acc, c.rms_acc]
}

fn report(label: &str, fine: [f64; 3], got: [f64; 3]) {
    let dev = fine
        .iter()
        .zip(&got)
        .map(|(f, g)| (g / f - 1.0).abs() * 100.0)
        .fold(0.0, f64::max);
    println!(
        "{label:28} Ω_ref {:9.4} peak {:8.4} RMS {:8.4}   dev {dev:.3} %",
        got[0], got[1], got[2]
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let fine = ManoeuvreSettings {
        step: 2.5e-4,
        integrator: IntegratorKind::Rk4,
        ..Default::default()
    };
    let default = ManoeuvreSettings::default();
    for kmh in [5.0, 7.5, 15.0, 20.0] {
        let model = scenario_model(kmh, 80.0, 80.0)?;
        let seat = reference_schedule(&model);
        for road in [Road::Bump(Bump::Smooth), Road::Bump(Bump::Sharp)] {
            let mut r = [[0.0; 3]; 2];
            for (i, s) in [&fine, &default].into_iter().enumerate() {
                let m = Manoeuvre::new(&model, &road, s)?;
                r[i] = criteria(&m, &m.simulate(&seat)?.signals);
            }
            report(&format!("{road:?} {kmh} km/h"), r[0], r[1]);
        }
    }
    let flat = HeightProfile::flat(-20.0, 20.0)?;
    let scaled = |kmh: f64| ManoeuvreSettings {
        step: step_for_speed(kmh),
        ..Default::default()
    };
    let rk4 = ManoeuvreSettings {
        step: 1.25e-3,
        integrator: IntegratorKind::Rk4FrozenMass,
        ..Default::default()
    };
    for kmh in [20.0, 40.0, 60.0] {
        let model = scenario_model(kmh, 80.0, 80.0)?;
        let seat = reference_schedule(&model);
        for class in [RoadClass::A, RoadClass::C] {
            for (label, other) in [
                ("4 ms", &default),
                ("step_for_speed", &scaled(kmh)),
                ("rk4f 1.25", &rk4),
            ] {
                let mut r = [[0.0; 3]; 2];
                for (i, s) in [&fine, other].into_iter().enumerate() {
                    let settings = ManoeuvreSettings {
                        duration: 62.0 / (kmh / 3.6),
                        ..s.clone()
                    };
                    let m = Manoeuvre::on_profile(&model, &flat, &settings)?;
                    let x0 = front_contact_x(&model, &flat, &m.initial)? + 2.0;
                    let road = TwoTrackRoad::iso8608(&IsoRoadSettings::new(class, 8608, x0, 60.0))?;
                    r[i] = criteria(&m, &simulate_on_road(&m, &road, &seat)?.signals);
                }
                report(
                    &format!("ISO class {} {kmh} km/h {label}", class.name()),
                    r[0],
                    r[1],
                );
            }
        }
    }
    certified_optima(&fine)
}

/// Each certified optimum's criterion, Ω_ref, peak and RMS with the default against `fine`.
fn certified_optima(fine: &ManoeuvreSettings) -> Result<(), Box<dyn std::error::Error>> {
    let best = BestKnownFile::read(std::path::Path::new("studies/best-known.json"))?;
    let def = StudyDefinition::default_study();
    let model = load_vehicle(None)?;
    println!("certified optima x*: criterion f, Ω_ref, peak, RMS (default), largest deviation");
    for case in def.cases() {
        let Some(stored) = best.case(&case.id()) else {
            continue;
        };
        let mut r = [[0.0; 4]; 2];
        for (i, settings) in [fine, &def.manoeuvre].into_iter().enumerate() {
            let m = Manoeuvre::new(&model, &case.bump, settings)?;
            let s = case_settings(&model, case.criterion, case.variables, settings.duration);
            let obj = SeatObjective::new(&m, s)?;
            let x = &stored.x_star;
            let a = obj.signal(x)?.values;
            let c = Scoring::paper(&m.grid).metrics(&a);
            r[i] = [obj.value(x)?, c.omega_ref, c.peak_acc, c.rms_acc];
        }
        let dev = r[0]
            .iter()
            .zip(&r[1])
            .map(|(f, g)| (g / f - 1.0).abs() * 100.0)
            .fold(0.0, f64::max);
        let [f, o, p, q] = r[1];
        println!(
            "{:18} f {f:10.5} Ω_ref {o:8.4} peak {p:8.4} RMS {q:7.4}   dev {dev:.3} %",
            case.id()
        );
    }
    Ok(())
}
