//! ISO 2631-5 on one signal, for the comparison with a reference implementation
//! (docs/seat-test.md, "ISO 2631-5 against Project Chrono"): the sharp-bump passage's seat
//! acceleration (reference seat, 1 ms step) resampled to 160 Hz and written one sample per line
//! to `OUT` (default spinal_input_160hz.txt), then the spinal response's extremes, D_z and
//! S_ed printed to 6 significant digits, as the reference prints them.
//!
//! `cargo run --release --example spinal_dose [OUT]`

use seatopt::model::Model;
use seatopt::objective::iso2631_5::{peak_dose, resample_to_160, spinal_response, M_Z};
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, Road};
use seatopt::simulation::signals::col;

/// `v` to 6 significant digits, as C++'s default stream output writes it.
fn g6(v: f64) -> String {
    let digits = 5 - v.abs().log10().floor() as i32;
    format!("{:.*}", digits.max(0) as usize, v)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "spinal_input_160hz.txt".into());
    let model = Model::default_vehicle();
    let settings = ManoeuvreSettings {
        step: 1e-3,
        ..ManoeuvreSettings::default()
    };
    let run = Manoeuvre::new(&model, &Road::Bump(Bump::Sharp), &settings)?
        .simulate(&reference_schedule(&model))?;
    let a = run.signals.column(col::SEAT_ACC);
    let a160 = resample_to_160(&a, settings.step);
    let text: String = a160.iter().map(|v| format!("{v:.17e}\n")).collect();
    std::fs::write(&out, text)?;
    let y = spinal_response(&a160);
    let max = y.iter().cloned().fold(f64::MIN, f64::max);
    let min = y.iter().cloned().fold(f64::MAX, f64::min);
    let d_z = peak_dose(&y);
    println!("samples {}", a160.len());
    println!("response max {} min {}", g6(max), g6(min));
    println!("D_z {} S_e {} MPa", g6(d_z), g6(M_Z * d_z));
    println!("D_z(12 digits) {d_z:.11}");
    println!("wrote {out}");
    Ok(())
}
