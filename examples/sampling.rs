//! How much of a longer step's error is sampling alone: the reference seat's signal from
//! RK4 at 0.125 ms (no integration error to speak of), read every k-th sample (4, 6, 6.25, 8
//! and 10 ms), scored like a run at that step, against the same signal at full rate. Prints
//! the relative change of Ω_ref, peak, RMS, Ω1 and Ω2 on both bumps. A step whose
//! integration error is small still misses the criteria by this much unless the signal is
//! recorded between steps (dense output).
//!
//! `cargo run --release --example sampling`

use seatopt::objective::Scoring;
use seatopt::simulation::integrator::{IntegratorKind, TimeGrid};
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, Road};
use seatopt::simulation::signals::col;
use seatopt::study::inputs::load_vehicle;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = load_vehicle(None)?;
    let seat = reference_schedule(&model);
    let fine_step = 1.25e-4;
    let settings = ManoeuvreSettings {
        step: fine_step,
        integrator: IntegratorKind::Rk4,
        ..Default::default()
    };
    println!("read every   bump    Ω_ref %   peak %    RMS %    Ω1 %     Ω2 %");
    for road in [Road::Bump(Bump::Smooth), Road::Bump(Bump::Sharp)] {
        let m = Manoeuvre::new(&model, &road, &settings)?;
        let a = m.simulate(&seat)?.signals.column(col::SEAT_ACC);
        let full = Scoring::paper(&m.grid).metrics(&a);
        for k in [32, 48, 50, 64, 80] {
            let read: Vec<f64> = a.iter().step_by(k).copied().collect();
            let grid = TimeGrid::new(fine_step * k as f64, m.grid.time(m.grid.steps))?;
            assert_eq!(read.len(), grid.steps + 1, "k = {k} divides the run");
            let got = Scoring::paper(&grid).metrics(&read);
            let dev = |g: f64, f: f64| (g / f - 1.0) * 100.0;
            println!(
                "{:7.2} ms  {:7} {:8.3} {:8.3} {:8.3} {:8.3} {:8.3}",
                grid.step * 1e3,
                format!("{road:?}").trim_end_matches("Bump"),
                dev(got.omega_ref, full.omega_ref),
                dev(got.peak_acc, full.peak_acc),
                dev(got.rms_acc, full.rms_acc),
                dev(got.omega1, full.omega1),
                dev(got.omega2, full.omega2),
            );
        }
    }
    Ok(())
}
