use seatopt::model::Model;
use seatopt::objective::criteria::trapezoid_weights;
use seatopt::objective::Metrics;
use seatopt::simulation::manoeuvre::*;
use seatopt::simulation::road::BumpShape;
fn main() {
    let model = Model::default_vehicle();
    for (name, shape) in [
        ("smooth", BumpShape::smooth()),
        ("sharp", BumpShape::sharp()),
    ] {
        for step in [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4] {
            let m = Manoeuvre::new(
                &model,
                &RoadChoice::Bump(shape.clone()),
                &ManoeuvreSettings {
                    step,
                    ..Default::default()
                },
            )
            .unwrap();
            let run = m.simulate(&reference_schedule(&model)).unwrap();
            let a = run.signals.column(1);
            let t = run.signals.column(0);
            let met = Metrics::of(&a, &trapezoid_weights(&t), step, 3.0, 10, 1.0);
            println!(
                "{name} h={step:e} rms={:.5} peak={:.5} omega_ref={:.4} omega2={:.5} cpu={:.3}",
                met.rms_acc, met.peak_acc, met.omega_ref, met.omega2, run.cpu_seconds
            );
        }
    }
}
