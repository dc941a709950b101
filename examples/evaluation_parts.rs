//! Times the parts of one right-hand-side evaluation of the truck (docs/speed.md, "Where the
//! time goes"): the full evaluation `VehicleDynamics::rhs` (kinematics, Newton–Euler bias,
//! forces, CRBA mass matrix, reduced LᵀDL factorisation and solve, steering reactions) and
//! the frozen-mass one that ETDRK4's three later stages use, then each algorithm alone, at
//! the sharp-bump manoeuvre's initial state and with the front tyres on the bump (0.42 s).
//! Each figure is the best of five means over `CALLS` calls, in µs per call, so it is
//! steadier than a single run but, like every timing on a shared machine, noisy; the
//! instruction counts of callgrind are the figures that resolve small changes.
//!
//! `cargo run --release --example evaluation_parts [CALLS]` (default 20 000)

use std::hint::black_box;
use std::time::Instant;

use nalgebra::Vector3;
use seatopt::model::Model;
use seatopt::simulation::contact::contact_point;
use seatopt::simulation::forces;
use seatopt::simulation::linalg::{ltdl_solve_factored, ltdl_solve_in_place};
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::recursive;
use seatopt::simulation::road::{Bump, Road};
use seatopt::simulation::tyre::{fiala, longitudinal_slip_stiffness, TyreKinematics};
use seatopt::simulation::vehicle::VehicleDynamics;

/// Best of five means of `calls` calls of `f`, µs per call, after a warm-up.
fn time(calls: usize, mut f: impl FnMut()) -> f64 {
    (0..calls / 10).for_each(|_| f());
    (0..5)
        .map(|_| {
            let start = Instant::now();
            (0..calls).for_each(|_| f());
            start.elapsed().as_secs_f64() / calls as f64 * 1e6
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let calls: usize = std::env::args().nth(1).map_or(Ok(20_000), |s| s.parse())?;
    let model = Model::default_vehicle();
    let m = Manoeuvre::new(
        &model,
        &Road::Bump(Bump::Sharp),
        &ManoeuvreSettings::default(),
    )?;
    let seat = reference_schedule(&model);
    let n = model.dof();
    // The state with the front tyres on the bump, from the reference run's stored states.
    let on_bump_time = 0.42;
    let k_on_bump = m.grid.step_at_or_before(on_bump_time);
    let mut on_bump = Vec::new();
    m.simulate_with(&seat, |k, y| {
        if k == k_on_bump {
            on_bump = y.to_vec()
        }
    })?;
    let t_on_bump = m.grid.time(k_on_bump);
    println!("µs per call, best of 5 means of {calls} calls");
    println!(
        "{:<46} {:>13} {:>13}",
        "part", "initial state", "on the bump"
    );
    let mut rows: Vec<(String, [f64; 2])> = Vec::new();
    for (column, (t, y)) in [(0.0, &m.initial.y), (t_on_bump, &on_bump)]
        .into_iter()
        .enumerate()
    {
        let mut d = VehicleDynamics::new(&model, &m.road, seat.clone(), m.initial.seat_preload);
        let mut dy = vec![0.0; d.state_len()];
        let (q, qd) = (y[..n].to_vec(), y[n..2 * n].to_vec());
        let mut row = |name: &str, us: f64| match rows.iter_mut().find(|(r, _)| r == name) {
            Some((_, v)) => v[column] = us,
            None => {
                let mut v = [f64::NAN; 2];
                v[column] = us;
                rows.push((name.to_string(), v));
            }
        };
        row(
            "rhs (full evaluation)",
            time(calls, || d.rhs(t, black_box(y), &mut dy).unwrap()),
        );
        row(
            "rhs_frozen_mass (ETDRK4's later stages)",
            time(calls, || {
                d.rhs_frozen_mass(t, black_box(y), &mut dy).unwrap()
            }),
        );
        let mut us = time(calls, || {
            recursive::forward_kinematics(&model, &mut d.ws, black_box(&q), &qd)
        });
        row("  forward kinematics", us);
        us = time(calls, || {
            recursive::inverse_dynamics(&model, &mut d.ws, black_box(&qd), None, true)
        });
        row("  Newton-Euler bias", us);
        let mut q_gen = vec![0.0; n];
        us = time(calls, || {
            forces::add_spring_dampers(&model, &mut d.ws, &q, black_box(&qd), &mut q_gen)
        });
        row("  spring-dampers", us);
        let mut tyres = d.out.tyres.clone();
        us = time(calls, || {
            forces::add_tyre_forces(&model, &mut d.ws, &m.road, t, black_box(&mut tyres)).unwrap()
        });
        row("  tyres (4: contact, Fiala, slip damping)", us);
        us = time(calls, || {
            recursive::add_external_forces(&model, &mut d.ws, black_box(&mut q_gen))
        });
        row("  external forces to Q", us);
        us = time(calls, || recursive::mass_matrix_packed(&model, &mut d.ws));
        row("  CRBA mass matrix (packed)", us);
        let tree = d.ws.tree.clone();
        let (diag0, lower0) = (d.ws.mass_diag.clone(), d.ws.mass_lower.clone());
        let (mut diag, mut lower, mut b) = (diag0.clone(), lower0.clone(), vec![1.0; n]);
        us = time(calls, || {
            diag.copy_from_slice(&diag0);
            lower.copy_from_slice(&lower0);
            b.fill(1.0);
            assert!(ltdl_solve_in_place(
                &mut diag,
                &mut lower,
                &tree,
                black_box(&mut b)
            ));
        });
        row("  LTDL factorisation + solve (all 20 links)", us);
        us = time(calls, || {
            ltdl_solve_factored(&diag, &lower, &tree, black_box(&mut b))
        });
        row("  LTDL solve with the factors", us);
        // One tyre: the front left, at its wheel centre and spin axis of this state.
        let tyre = &model.tyres[0];
        let l = tyre.link;
        let centre = d.ws.rotation[l] * tyre.centre + d.ws.position[l];
        let axis: Vector3<f64> = d.ws.rotation[l] * tyre.spin_axis;
        us = time(calls, || {
            black_box(contact_point(
                &m.road,
                black_box(&centre),
                &axis,
                tyre.params.r0,
            ));
        });
        row("  one tyre's contact search", us);
        let o = &tyres[0];
        let kin = TyreKinematics {
            penetration: o.penetration,
            penetration_rate: 0.0,
            vx: qd[0],
            vy: 0.0,
            omega: qd[0] / tyre.params.r0,
        };
        us = time(calls, || {
            black_box(fiala(&tyre.params, black_box(&kin)));
        });
        row("  one tyre's Fiala forces", us);
        let f = fiala(&tyre.params, &kin);
        us = time(calls, || {
            black_box(longitudinal_slip_stiffness(&tyre.params, black_box(&f)));
        });
        row("  one tyre's slip stiffness", us);
    }
    for (name, [a, b]) in &rows {
        println!("{name:<46} {a:>13.3} {b:>13.3}");
    }
    Ok(())
}
