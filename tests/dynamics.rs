//! Cross-formulation and physics tests of the multibody core
//! (docs/design.md#1-multibody-formalism): trace vs recursive, symmetry and definiteness, kinetic
//! energy, virtual work, analytic pendulum and free body, energy conservation under gravity.

mod common;

use common::GENERAL_TREE;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rand::{rngs::StdRng, Rng, SeedableRng};
use seatopt::model::Model;
use seatopt::simulation::recursive::{self, add_point_force, point_acceleration};
use seatopt::simulation::trace::{body_pose, trace_dynamics};
use seatopt::simulation::Workspace;

fn random_state(rng: &mut StdRng, n: usize, scale_q: f64, scale_qd: f64) -> (Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|_| rng.gen_range(-scale_q..scale_q)).collect();
    let qd = (0..n).map(|_| rng.gen_range(-scale_qd..scale_qd)).collect();
    (q, qd)
}

fn recursive_dynamics(model: &Model, q: &[f64], qd: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let mut ws = Workspace::new(model);
    recursive::dynamics(model, &mut ws, q, qd);
    (ws.mass_matrix.clone(), ws.bias.clone())
}

fn assert_formulations_agree(model: &Model, seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    for _ in 0..20 {
        let (q, qd) = random_state(&mut rng, model.dof(), 0.6, 2.0);
        let (a_t, b_t) = trace_dynamics(model, &q, &qd);
        let (a_r, b_r) = recursive_dynamics(model, &q, &qd);
        let rel_a = (&a_t - &a_r).norm() / a_t.norm();
        let rel_b = (&b_t - &b_r).norm() / b_t.norm();
        assert!(rel_a < 1e-9, "mass matrices differ: relative {rel_a:e}");
        assert!(rel_b < 1e-9, "bias vectors differ: relative {rel_b:e}");
    }
}

#[test]
fn trace_and_recursive_agree_on_the_default_vehicle() {
    assert_formulations_agree(&Model::default_vehicle(), 1);
}

#[test]
fn leaving_the_wheels_spin_out_of_their_frames_changes_no_dynamics_term() {
    // The simulation's workspace leaves the axisymmetric wheels' spin rotation out of their
    // link frames; the trace formulation keeps every frame exact. Both must give the same A
    // and bias at any wheel angle (spins of many turns included).
    let model = Model::default_vehicle();
    let spin_free = model.spin_symmetric_links();
    let wheels: Vec<&str> = (0..model.links.len())
        .filter(|&i| spin_free[i])
        .map(|i| model.bodies[model.links[i].body].name.as_str())
        .collect();
    assert_eq!(
        wheels,
        [
            "wheel_rear_left",
            "wheel_rear_right",
            "wheel_front_left",
            "wheel_front_right"
        ]
    );
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..10 {
        let (mut q, qd) = random_state(&mut rng, model.dof(), 0.6, 2.0);
        for (i, _) in spin_free.iter().enumerate().filter(|(_, &f)| f) {
            q[model.links[i].coordinate] = rng.gen_range(-40.0..40.0);
        }
        let (a_t, b_t) = trace_dynamics(&model, &q, &qd);
        let mut ws = Workspace::new(&model).with_symmetric_spins(&model);
        recursive::dynamics(&model, &mut ws, &q, &qd);
        let rel_a = (&a_t - &ws.mass_matrix).norm() / a_t.norm();
        let rel_b = (&b_t - &ws.bias).norm() / b_t.norm();
        assert!(rel_a < 1e-9, "mass matrices differ: relative {rel_a:e}");
        assert!(rel_b < 1e-9, "bias vectors differ: relative {rel_b:e}");
    }
    // A wheel whose inertia is not axisymmetric about its spin axis keeps its spin rotation.
    let mut lopsided = model.clone();
    let i = spin_free.iter().position(|&f| f).unwrap();
    let inertia = lopsided.links[i].inertia.as_mut().unwrap();
    inertia.inertia[(0, 0)] *= 1.01;
    assert!(!lopsided.spin_symmetric_links()[i]);
    // So does one whose centre of mass is off the axis.
    let mut off_axis = model.clone();
    off_axis.links[i].inertia.as_mut().unwrap().com.x = 0.01;
    assert!(!off_axis.spin_symmetric_links()[i]);
}

#[test]
fn trace_and_recursive_agree_on_a_general_tree() {
    let model = Model::from_toml_str(GENERAL_TREE, "general").unwrap();
    assert_formulations_agree(&model, 2);
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let model = Model::default_vehicle();
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..10 {
        let (q, qd) = random_state(&mut rng, model.dof(), 0.5, 1.0);
        let (a, _) = recursive_dynamics(&model, &q, &qd);
        assert!((&a - a.transpose()).norm() <= 1e-12 * a.norm());
        let eig = a.clone().symmetric_eigen().eigenvalues;
        assert!(eig.min() > 0.0, "smallest eigenvalue {}", eig.min());
    }
}

/// Kinetic energy of every body from its own CoM velocity and angular velocity, both by
/// central differences of the body poses (homogeneous transformations), independent of A.
fn kinetic_energy_from_bodies(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    let h = 1e-6;
    let shifted = |s: f64| -> Vec<f64> { q.iter().zip(qd).map(|(a, b)| a + s * b).collect() };
    let (qp, qm) = (shifted(h), shifted(-h));
    let mut e = 0.0;
    for (i, body) in model.bodies.iter().enumerate() {
        let (bp, bm, b0) = (
            body_pose(model, i, &qp),
            body_pose(model, i, &qm),
            body_pose(model, i, q),
        );
        let c = body.inertia.com.push(1.0);
        let v = ((bp - bm) * c / (2.0 * h)).xyz();
        let r0: Matrix3<f64> = b0.fixed_view::<3, 3>(0, 0).into();
        let rdot: Matrix3<f64> = ((bp - bm) / (2.0 * h)).fixed_view::<3, 3>(0, 0).into();
        let w_skew = rdot * r0.transpose();
        let w = Vector3::new(w_skew[(2, 1)], w_skew[(0, 2)], w_skew[(1, 0)]);
        let i_world = r0 * body.inertia.inertia * r0.transpose();
        e += 0.5 * body.inertia.mass * v.norm_squared() + 0.5 * w.dot(&(i_world * w));
    }
    e
}

#[test]
fn kinetic_energy_matches_the_bodies_own_velocities() {
    for (model, seed) in [
        (Model::default_vehicle(), 4),
        (Model::from_toml_str(GENERAL_TREE, "g").unwrap(), 5),
    ] {
        let mut rng = StdRng::seed_from_u64(seed);
        for _ in 0..5 {
            let (q, qd) = random_state(&mut rng, model.dof(), 0.5, 1.5);
            let (a, _) = recursive_dynamics(&model, &q, &qd);
            let qdv = DVector::from_column_slice(&qd);
            let e_matrix = 0.5 * (qdv.transpose() * &a * &qdv)[(0, 0)];
            let e_bodies = kinetic_energy_from_bodies(&model, &q, &qd);
            assert!(
                (e_matrix - e_bodies).abs() < 1e-6 * e_bodies,
                "{e_matrix} vs {e_bodies}"
            );
        }
    }
}

#[test]
fn point_force_generalized_forces_match_virtual_work() {
    let model = Model::default_vehicle();
    let mut ws = Workspace::new(&model);
    let mut rng = StdRng::seed_from_u64(6);
    let (q, qd) = random_state(&mut rng, model.dof(), 0.4, 0.1);
    recursive::forward_kinematics(&model, &mut ws, &q, &qd);
    let body = model.body_index("wheel_rear_left").unwrap();
    let link = model.bodies[body].frame.link.unwrap();
    let local = Vector3::new(0.1, 0.05, -0.5);
    let force = Vector3::new(1200.0, -300.0, 25000.0);
    let moment = Vector3::new(50.0, -400.0, 30.0);
    let at = recursive::point_position(&ws, Some(link), &local);
    let mut qg = vec![0.0; model.dof()];
    add_point_force(&model, &ws, link, &at, &force, &moment, &mut qg);
    let h = 1e-6;
    for k in 0..model.dof() {
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[k] += h;
        qm[k] -= h;
        let (bp, bm) = (body_pose(&model, body, &qp), body_pose(&model, body, &qm));
        let dp = ((bp - bm) * local.push(1.0) / (2.0 * h)).xyz();
        let b0 = body_pose(&model, body, &q);
        let r0: Matrix3<f64> = b0.fixed_view::<3, 3>(0, 0).into();
        let dr: Matrix3<f64> = ((bp - bm) / (2.0 * h)).fixed_view::<3, 3>(0, 0).into();
        let w = dr * r0.transpose();
        let dtheta = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        let virtual_work = force.dot(&dp) + moment.dot(&dtheta);
        assert!(
            (qg[k] - virtual_work).abs() < 1e-5 * (1.0 + virtual_work.abs()),
            "coordinate {k}: {} vs {virtual_work}",
            qg[k]
        );
    }
}

const PENDULUM: &str = r#"
name = "pendulum"
gravity = 9.81
[[body]]
name = "bob"
parent = "ground"
joints = [{ kind = "Ry", coordinate = "theta" }]
mass = 2.0
com = [0.0, 0.0, -1.5]
inertia = [0.01, 0.02, 0.01]
"#;

#[test]
fn simple_pendulum_has_its_analytic_mass_and_gravity_terms() {
    let model = Model::from_toml_str(PENDULUM, "pendulum").unwrap();
    let (m, l, iyy, g) = (2.0, 1.5, 0.02, 9.81);
    for theta in [-1.0, 0.0, 0.3, 2.0] {
        let (a_t, b_t) = trace_dynamics(&model, &[theta], &[1.7]);
        let (a_r, b_r) = recursive_dynamics(&model, &[theta], &[1.7]);
        let a_exact = m * l * l + iyy;
        let b_exact = m * g * l * theta.sin();
        for (a, b) in [(a_t[(0, 0)], b_t[0]), (a_r[(0, 0)], b_r[0])] {
            assert!((a - a_exact).abs() < 1e-12 * a_exact);
            assert!((b - b_exact).abs() < 1e-9 * (1.0 + b_exact.abs()));
        }
    }
}

const FREE_BODY: &str = r#"
name = "free body"
[[body]]
name = "box"
parent = "ground"
joints = [
  { kind = "Tx", coordinate = "x" }, { kind = "Ty", coordinate = "y" }, { kind = "Tz", coordinate = "z" },
  { kind = "Rz", coordinate = "psi" }, { kind = "Ry", coordinate = "theta" }, { kind = "Rx", coordinate = "phi" },
]
mass = 7.0
com = [0.3, -0.2, 0.4]
inertia = [1.0, 2.0, 2.5]
products = [0.1, 0.0, -0.2]
"#;

#[test]
fn free_body_centre_of_mass_falls_with_g_whatever_it_spins() {
    let model = Model::from_toml_str(FREE_BODY, "free").unwrap();
    let mut ws = Workspace::new(&model);
    let mut rng = StdRng::seed_from_u64(7);
    for _ in 0..10 {
        let (q, qd) = random_state(&mut rng, 6, 1.0, 3.0);
        recursive::dynamics(&model, &mut ws, &q, &qd);
        let a = ws.mass_matrix.clone();
        let qdd = a.cholesky().unwrap().solve(&(-ws.bias.clone()));
        let link = model.bodies[0].frame.link.unwrap();
        let com = model.links[link].inertia.unwrap().com;
        let acc = point_acceleration(&model, &mut ws, &q, &qd, qdd.as_slice(), link, &com);
        assert!((acc - Vector3::new(0.0, 0.0, -9.81)).norm() < 1e-9, "{acc}");
    }
}

fn potential_energy(model: &Model, q: &[f64]) -> f64 {
    (0..model.bodies.len())
        .map(|i| {
            let b = body_pose(model, i, q);
            let c = (b * model.bodies[i].inertia.com.push(1.0)).xyz();
            model.bodies[i].inertia.mass * model.gravity * c.z
        })
        .sum()
}

#[test]
fn energy_is_conserved_under_gravity_alone() {
    let model = Model::default_vehicle();
    let n = model.dof();
    let mut ws = Workspace::new(&model);
    let mut rng = StdRng::seed_from_u64(8);
    let (q0, qd0) = random_state(&mut rng, n, 0.3, 1.0);
    let mut y: Vec<f64> = q0.iter().chain(&qd0).copied().collect();
    let mut rhs = |y: &[f64]| -> Vec<f64> {
        let (q, qd) = y.split_at(n);
        recursive::dynamics(&model, &mut ws, q, qd);
        let qdd = ws
            .mass_matrix
            .clone()
            .cholesky()
            .unwrap()
            .solve(&(-ws.bias.clone()));
        qd.iter().copied().chain(qdd.iter().copied()).collect()
    };
    let energy = |y: &[f64], model: &Model| {
        let (q, qd) = y.split_at(n);
        let (a, _) = recursive_dynamics(model, q, qd);
        let v = DVector::from_column_slice(qd);
        0.5 * (v.transpose() * a * &v)[(0, 0)] + potential_energy(model, q)
    };
    let e0 = energy(&y, &model);
    let kinetic0 = e0 - potential_energy(&model, &q0);
    let h = 1e-3;
    for _ in 0..3000 {
        let k1 = rhs(&y);
        let y2: Vec<f64> = y.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
        let k2 = rhs(&y2);
        let y3: Vec<f64> = y.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
        let k3 = rhs(&y3);
        let y4: Vec<f64> = y.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        let k4 = rhs(&y4);
        for i in 0..2 * n {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    let drift = (energy(&y, &model) - e0).abs();
    // Tolerance: 1e-6 of the initial kinetic energy over 3 s (RK4 at 1 ms, error O(h⁴)).
    assert!(
        drift < 1e-6 * kinetic0,
        "energy drift {drift} J of {kinetic0} J kinetic"
    );
}
