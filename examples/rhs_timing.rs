use seatopt::model::Model;
use seatopt::simulation::manoeuvre::*;
use seatopt::simulation::road::BumpShape;
use seatopt::simulation::vehicle::VehicleDynamics;
use seatopt::simulation::{recursive, Workspace};
use std::time::Instant;
fn main() {
    let model = Model::default_vehicle();
    let m = Manoeuvre::new(
        &model,
        &RoadChoice::Bump(BumpShape::sharp()),
        &ManoeuvreSettings::default(),
    )
    .unwrap();
    let mut d = VehicleDynamics::new(
        &model,
        &m.road,
        reference_schedule(&model),
        m.initial.seat_preload,
    );
    let y = m.initial.y.clone();
    let mut dy = vec![0.0; y.len()];
    let n = 20000;
    let t = Instant::now();
    for _ in 0..n {
        d.rhs(0.0, &y, &mut dy).unwrap();
    }
    println!("rhs {:.2} us", t.elapsed().as_secs_f64() / n as f64 * 1e6);
    let mut ws = Workspace::new(&model);
    let t = Instant::now();
    for _ in 0..n {
        recursive::dynamics(&model, &mut ws, &y[..20], &y[20..40]);
    }
    println!(
        "dynamics {:.2} us",
        t.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    let t = Instant::now();
    for _ in 0..n {
        recursive::forward_kinematics(&model, &mut ws, &y[..20], &y[20..40]);
    }
    println!("fk {:.2} us", t.elapsed().as_secs_f64() / n as f64 * 1e6);
    let mut res = vec![0.0; 20];
    let t = Instant::now();
    for _ in 0..n {
        d.net_forces(0.0, &y, &mut res).unwrap();
    }
    let c = nalgebra::Vector3::new(0.0, 1.0, 0.5);
    let a = nalgebra::Vector3::y();
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..n {
        acc += seatopt::simulation::contact::contact_point(&m.road, &c, &a, 0.52)
            .map_or(0.0, |c| c.penetration);
    }
    println!(
        "contact {:.2} us {acc}",
        t.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    println!(
        "assemble {:.2} us",
        t.elapsed().as_secs_f64() / n as f64 * 1e6
    );
}
#[allow(dead_code)]
fn unused() {}
