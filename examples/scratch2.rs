use seatopt::model::Model;
use seatopt::simulation::manoeuvre::*;
use seatopt::simulation::road::HeightProfile;
use seatopt::simulation::vehicle::VehicleDynamics;
fn main() {
    let mut model = Model::default_vehicle();
    model.drive.as_mut().unwrap().speed = 0.0;
    let settings = ManoeuvreSettings {
        duration: 1.0,
        ..Default::default()
    };
    let m = Manoeuvre::new(
        &model,
        &RoadChoice::Profile(HeightProfile::flat(-20.0, 40.0).unwrap()),
        &settings,
    )
    .unwrap();
    println!(
        "res {:e} net {:?}",
        m.initial.residual,
        m.initial
            .net_forces
            .iter()
            .map(|v| format!("{v:.2e}"))
            .collect::<Vec<_>>()
    );
    let mut d = VehicleDynamics::new(
        &model,
        &m.road,
        reference_schedule(&model),
        m.initial.seat_preload,
    );
    let mut dy = vec![0.0; 41];
    d.rhs(0.0, &m.initial.y, &mut dy).unwrap();
    println!(
        "qdd {:?}",
        dy[20..40]
            .iter()
            .map(|v| format!("{v:.2e}"))
            .collect::<Vec<_>>()
    );
    println!(
        "tyres {:?}",
        d.out
            .tyres
            .iter()
            .map(|t| (t.forces.fx, t.forces.fz))
            .collect::<Vec<_>>()
    );
}
