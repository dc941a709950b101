use seatopt::model::Model;
use seatopt::simulation::manoeuvre::*;
use seatopt::simulation::road::BumpShape;
fn main() {
    let model = Model::default_vehicle();
    let step: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(5e-4);
    let settings = ManoeuvreSettings {
        step,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let m = Manoeuvre::new(&model, &RoadChoice::Bump(BumpShape::sharp()), &settings).unwrap();
    println!(
        "equilibrium {:?} it={} res={:e} F0={} T0={}",
        t0.elapsed(),
        m.initial.iterations,
        m.initial.residual,
        m.initial.seat_preload,
        m.initial.drive_torque
    );
    for (c, v) in model.coordinates.iter().zip(&m.initial.y) {
        print!("{c}={v:.5} ");
    }
    println!();
    println!(
        "net {:?}",
        m.initial
            .net_forces
            .iter()
            .map(|v| format!("{v:.2e}"))
            .collect::<Vec<_>>()
    );
    let run = m.simulate(&reference_schedule(&model)).unwrap();
    let a = run.signals.column(1);
    let rms = (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt();
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!(
        "cpu {:.3}s rows {} rms {rms:.4} peak {peak:.4}",
        run.cpu_seconds,
        run.signals.rows()
    );
    for k in (0..run.signals.rows()).step_by(run.signals.rows() / 30) {
        let s = &run.signals;
        print!("t={:.3} a={:.3} ", s.get(k, 0), s.get(k, 1));
        for (i, n) in s.names.iter().enumerate() {
            if n.contains("fz") || n.contains("speed") {
                print!("{}={:.1} ", &n[5.min(n.len())..], s.get(k, i));
            }
        }
        println!();
    }
}
