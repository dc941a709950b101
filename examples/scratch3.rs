use seatopt::model::Model;
use seatopt::simulation::manoeuvre::*;
use seatopt::simulation::road::HeightProfile;
fn main() {
    let model = Model::default_vehicle();
    for step in [5e-4, 1e-3, 1.5e-3, 2e-3, 3e-3] {
        let m = Manoeuvre::new(
            &model,
            &RoadChoice::Profile(HeightProfile::flat(-20.0, 40.0).unwrap()),
            &ManoeuvreSettings {
                step,
                ..Default::default()
            },
        )
        .unwrap();
        let run = m.simulate(&reference_schedule(&model)).unwrap();
        let c = run.signals.index("tyre_rear_left_fx_N").unwrap();
        let fx = run.signals.column(c);
        let (mn, mx) = fx
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        println!(
            "h={step:e} rear fx range {mn:.2} .. {mx:.2}; first {:.3} last {:.3}",
            fx[0],
            fx[fx.len() - 1]
        );
    }
}
