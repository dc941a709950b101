//! Prints the fastest eigenvalues of the truck's right-hand-side Jacobian ∂f/∂y (central
//! finite differences) at step k of the reference run on the sharp bump, with the largest
//! step at which RK4 is stable for each (2.785 / |λ| on the real axis; the imaginary-axis
//! limit is 2.83). Optional factors on the tyres' slip stiffness, on the body-point
//! spring–dampers' damping and on the coordinate springs' damping show which element makes a
//! mode (docs/speed.md, "What bounds the step").
//!
//! `cargo run --release --example stiff_modes [STEP] [CSLIP_FACTOR] [DAMPING_FACTOR]
//! [COORDINATE_DAMPING_FACTOR]`

use nalgebra::DMatrix;
use seatopt::model::Model;
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, Road};
use seatopt::simulation::vehicle::VehicleDynamics;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |i: usize, default: f64| -> Result<f64, Box<dyn std::error::Error>> {
        Ok(std::env::args().nth(i).map_or(Ok(default), |s| s.parse())?)
    };
    let k = arg(1, 0.0)? as usize;
    let (cslip, damping, coordinate_damping) = (arg(2, 1.0)?, arg(3, 1.0)?, arg(4, 1.0)?);
    let mut model = Model::default_vehicle();
    model.tyres.iter_mut().for_each(|t| t.params.cslip *= cslip);
    model
        .spring_dampers
        .iter_mut()
        .for_each(|e| e.damping *= damping);
    model
        .coordinate_springs
        .iter_mut()
        .for_each(|e| e.damping *= coordinate_damping);
    let m = Manoeuvre::new(
        &model,
        &Road::Bump(Bump::Sharp),
        &ManoeuvreSettings::default(),
    )?;
    let seat = reference_schedule(&model);
    let mut y = m.initial.y.clone();
    m.simulate_with(&seat, |j, s| {
        if j == k {
            y.copy_from_slice(s)
        }
    })?;
    let t = m.grid.time(k);
    let mut d = VehicleDynamics::new(&model, &m.road, seat, m.initial.seat_preload);
    let len = y.len();
    let mut jac = DMatrix::zeros(len, len);
    let (mut fp, mut fm) = (vec![0.0; len], vec![0.0; len]);
    for j in 0..len {
        let e = 1e-7 * (1.0 + y[j].abs());
        let mut yp = y.clone();
        yp[j] += e;
        d.rhs(t, &yp, &mut fp)?;
        yp[j] -= 2.0 * e;
        d.rhs(t, &yp, &mut fm)?;
        for i in 0..len {
            jac[(i, j)] = (fp[i] - fm[i]) / (2.0 * e);
        }
    }
    let mut ev: Vec<_> = jac.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    println!(
        "t = {t} s (slip stiffness ×{cslip}, body-point damping ×{damping}, coordinate-spring \
         damping ×{coordinate_damping}): fastest eigenvalues"
    );
    println!(
        "{:>10} {:>10} {:>10}  {:>14}",
        "|λ| 1/s", "Re", "Im", "RK4 step ≤ ms"
    );
    for l in ev.iter().take(12) {
        let limit = 2.785 / l.norm() * 1e3;
        println!(
            "{:10.1} {:10.1} {:10.1}  {limit:14.2}",
            l.norm(),
            l.re,
            l.im
        );
    }
    Ok(())
}
