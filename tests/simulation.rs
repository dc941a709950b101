//! Physics tests of the vehicle simulation (docs/design.md#2-the-default-vehicle to
//! #6-initial-state-and-integration): equilibrium standing and rolling, static tyre loads, speed
//! holding, bump timing from geometry, a quarter vehicle's analytic natural frequencies, and a
//! clear error when a simulation fails.

mod common;

use common::{reference_dynamics, sharp_bump};
use seatopt::error::SimulationError;
use seatopt::model::Model;
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::HeightProfile;
use seatopt::simulation::signals::col;
use seatopt::simulation::vehicle::VehicleDynamics;

fn flat_road() -> HeightProfile {
    HeightProfile::flat(-20.0, 40.0).unwrap()
}

fn rms(a: &[f64]) -> f64 {
    (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt()
}

fn tyre_column(m: &Manoeuvre<'_>, tyre: &str, q: &str) -> usize {
    m.signal_names()
        .iter()
        .position(|n| n == &format!("tyre_{tyre}_{q}"))
        .unwrap()
}

#[test]
fn standing_on_a_flat_road_the_vehicle_stays_in_equilibrium_with_the_design_tyre_loads() {
    let mut model = Model::default_vehicle();
    model.drive.as_mut().unwrap().speed = 0.0;
    // At standstill Fiala's slip denominator max(|V_x|, v_min), v_min = 0.1 m/s, makes each
    // tyre a ~7e6 N·s/m longitudinal damper on its wheel: RK4 needs h ≲ 5e-5 s to stay stable
    // there (at 10 km/h the default step is 28× inside that limit).
    let settings = ManoeuvreSettings {
        duration: 1.0,
        step: 2e-5,
        ..Default::default()
    };
    let m = Manoeuvre::on_profile(&model, &flat_road(), &settings).unwrap();
    assert!(m.initial.residual < 1e-6, "residual {}", m.initial.residual);
    let run = m.simulate(&reference_schedule(&model)).unwrap();
    let a = run.signals.column(col::SEAT_ACC);
    assert!(rms(&a) < 1e-6, "seat acceleration RMS {} m/s²", rms(&a));
    // docs/design.md#2-the-default-vehicle: ≈ 25.9 kN per front tyre, 32.2 kN per rear tyre
    // (hand-computed).
    for (tyre, expected) in [
        ("front_left", 25.9e3),
        ("front_right", 25.9e3),
        ("rear_left", 32.2e3),
        ("rear_right", 32.2e3),
    ] {
        let fz = run.signals.get(0, tyre_column(&m, tyre, "fz_N"));
        assert!(
            (fz / expected - 1.0).abs() < 0.01,
            "{tyre}: {fz} N vs {expected} N"
        );
    }
    let total: f64 = ["front_left", "front_right", "rear_left", "rear_right"]
        .iter()
        .map(|t| run.signals.get(0, tyre_column(&m, t, "fz_N")))
        .sum();
    assert!(
        (total - model.total_mass() * model.gravity).abs() < 1e-3,
        "tyre loads {total} N carry the weight"
    );
}

#[test]
fn rolling_on_a_flat_road_holds_the_speed_and_the_seat_is_quiet() {
    let model = Model::default_vehicle();
    let m = Manoeuvre::on_profile(&model, &flat_road(), &ManoeuvreSettings::default()).unwrap();
    assert!(m.initial.residual < 1e-6, "residual {}", m.initial.residual);
    let run = m.simulate(&reference_schedule(&model)).unwrap();
    let speed = run
        .signals
        .column(run.signals.index("forward_speed_mps").unwrap());
    let set = 10.0 / 3.6;
    assert!(
        speed.iter().all(|v| (v / set - 1.0).abs() < 0.005),
        "speed leaves ±0.5 %"
    );
    let a = run.signals.column(col::SEAT_ACC);
    assert!(
        a.iter().all(|v| v.abs() < 0.01),
        "seat acceleration up to {}",
        a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    );
}

/// Distance from point (px, pz) to the segment (ax, az)–(bx, bz).
fn segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dz) = (b.0 - a.0, b.1 - a.1);
    let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dz) / (dx * dx + dz * dz)).clamp(0.0, 1.0);
    ((p.0 - a.0 - t * dx).powi(2) + (p.1 - a.1 - t * dz).powi(2)).sqrt()
}

#[test]
fn over_the_sharp_bump_front_forces_rise_when_the_geometry_says_and_rear_ones_a_wheelbase_later() {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let run = m.simulate(&reference_schedule(&model)).unwrap();
    let s = &run.signals;
    let rise = |tyre: &str| {
        let c = tyre_column(&m, tyre, "fz_N");
        let f0 = s.get(0, c);
        (0..s.rows())
            .find(|&k| s.get(k, c) > 1.01 * f0)
            .map(|k| s.get(k, col::TIME))
            .unwrap()
    };
    // Geometry: the front wheel centre moves at the set speed from its initial x; the tyre,
    // deflected δ0, meets the up-ramp (leading edge 1.0 m ahead of the contact) when the
    // centre's distance to the ramp falls below R0 − δ0.
    let v = 10.0 / 3.6;
    let fz0 = s.get(0, tyre_column(&m, "front_left", "fz_N"));
    let radius = 0.52 - fz0 / 9.0e5;
    let x_contact = s.get(0, tyre_column(&m, "front_left", "contact_x_m"));
    let (edge, top) = ((x_contact + 1.0, 0.0), (x_contact + 1.1, 0.1));
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let t = 0.5 * (lo + hi);
        if segment_distance((x_contact + v * t, radius), edge, top) < radius {
            hi = t
        } else {
            lo = t
        }
    }
    let t_front = rise("front_left");
    assert!(
        t_front > hi && t_front - hi < 0.02,
        "front rise at {t_front} s, geometric contact at {hi} s"
    );
    assert!(
        t_front < 1.0 / v,
        "the tyre meets the bump before its centre is above the edge"
    );
    // The rear tyre meets the bump one wheelbase of travel later: when its contact point
    // first lies on the bump, the frame has moved 3.9 m further than at the front's.
    let on_bump = |tyre: &str| {
        let c = tyre_column(&m, tyre, "contact_z_m");
        (0..s.rows()).find(|&k| s.get(k, c) > 1e-6).unwrap()
    };
    let (kf, kr) = (on_bump("front_left"), on_bump("rear_left"));
    let x = s.index("q_x1_m").unwrap();
    let travel = s.get(kr, x) - s.get(kf, x);
    assert!(
        (travel / 3.9 - 1.0).abs() < 0.01,
        "travel between the axles' contacts {travel} m"
    );
    let delay = s.get(kr, col::TIME) - s.get(kf, col::TIME);
    assert!(
        (delay / (3.9 / v) - 1.0).abs() < 0.05,
        "rear later by {delay} s"
    );
    let c = tyre_column(&m, "rear_left", "fz_N");
    let before = s.get(kr, c);
    let peak = (kr..(kr + 200).min(s.rows()))
        .map(|k| s.get(k, c))
        .fold(0.0, f64::max);
    assert!(
        peak > 1.2 * before,
        "rear tyre load rises over the bump: {before} → {peak} N"
    );
}

#[test]
fn a_quarter_vehicle_has_its_analytic_natural_frequencies() {
    let model = Model::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/vehicles/quarter-vehicle.toml"
    )))
    .unwrap();
    let settings = ManoeuvreSettings {
        duration: 0.1,
        ..Default::default()
    };
    let m = Manoeuvre::on_profile(&model, &flat_road(), &settings).unwrap();
    let mut d = VehicleDynamics::new(&model, &m.road, reference_schedule(&model), 0.0);
    let y0 = m.initial.y.clone();
    let mut dy = vec![0.0; y0.len()];
    // Stiffness seen by the accelerations: K_ij = −∂q̈_i/∂q_j (relative coordinates).
    let h = 1e-7;
    let mut k = [[0.0; 2]; 2];
    for j in 0..2 {
        let mut y = y0.clone();
        y[j] += h;
        d.rhs(0.0, &y, &mut dy).unwrap();
        let plus = [dy[2], dy[3]];
        y[j] -= 2.0 * h;
        d.rhs(0.0, &y, &mut dy).unwrap();
        for i in 0..2 {
            k[i][j] = -(plus[i] - dy[2 + i]) / (2.0 * h);
        }
    }
    let tr = k[0][0] + k[1][1];
    let det = k[0][0] * k[1][1] - k[0][1] * k[1][0];
    let disc = (tr * tr / 4.0 - det).sqrt();
    let mut numeric = [(tr / 2.0 - disc).sqrt(), (tr / 2.0 + disc).sqrt()];
    numeric.sort_by(f64::total_cmp);
    // Analytic: det(K − ω² M) = 0 in absolute coordinates, M = diag(m_s, m_u).
    let (ms, mu, ks, kt): (f64, f64, f64, f64) = (400.0, 50.0, 2.0e4, 2.0e5);
    let b = ks / ms + (ks + kt) / mu;
    let c = ks * kt / (ms * mu);
    let analytic = [
        ((b - (b * b - 4.0 * c).sqrt()) / 2.0).sqrt(),
        ((b + (b * b - 4.0 * c).sqrt()) / 2.0).sqrt(),
    ];
    for (n, a) in numeric.iter().zip(&analytic) {
        assert!(
            (n / a - 1.0).abs() < 0.01,
            "ω = {n} rad/s, analytic {a} rad/s"
        );
    }
}

/// The (time, body, message) of a divergence error; panics on anything else.
fn divergence(
    result: Result<seatopt::simulation::manoeuvre::Run, SimulationError>,
) -> (f64, String, String) {
    match result {
        Err(SimulationError::Diverged {
            time,
            body,
            message,
        }) => (time, body, message),
        other => panic!(
            "expected a divergence error, got {:?}",
            other.map(|r| r.signals.rows())
        ),
    }
}

#[test]
fn a_tyre_pushed_too_deep_stops_with_an_error_naming_the_time_and_the_wheel() {
    let model = Model::default_vehicle();
    let m = Manoeuvre::on_profile(&model, &flat_road(), &ManoeuvreSettings::default()).unwrap();
    let mut y = m.initial.y.clone();
    y[model.coordinate_index("z1").unwrap()] -= 0.3;
    let (time, body, message) =
        divergence(m.simulate_from(&reference_schedule(&model), 0, &y, |_, _| {}));
    assert_eq!(time, 0.0);
    assert!(body.starts_with("wheel_"), "{body}: {message}");
    assert!(message.contains("R0/2"), "{message}");
}

#[test]
fn a_non_finite_state_stops_with_an_error_naming_the_time_and_the_body() {
    let model = Model::default_vehicle();
    let m = Manoeuvre::on_profile(&model, &flat_road(), &ManoeuvreSettings::default()).unwrap();
    let mut y = m.initial.y.clone();
    y[model.dof() + model.coordinate_index("z3").unwrap()] = f64::NAN;
    let (time, body, message) =
        divergence(m.simulate_from(&reference_schedule(&model), 0, &y, |_, _| {}));
    assert_eq!(time, 0.0);
    assert_eq!(body, "seat", "{message}");
    assert!(message.contains("non-finite"), "{message}");
}

/// The reduced solve of the right-hand side equals a direct solve of the augmented (KKT)
/// system of paper eq. 12, [A −Φ; Φᵀ 0] [q̈; r] = [Q − bias; w] with w = δ̈ = 0, at a state
/// with the front tyres on the bump.
#[test]
fn steering_reactions_and_accelerations_solve_the_augmented_system_of_eq_12() {
    use nalgebra::{DMatrix, DVector};
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let seat = reference_schedule(&model);
    let mut y = Vec::new();
    let k = m.grid.step_at_or_before(0.45);
    m.simulate_with(&seat, |i, s| {
        if i == k {
            y = s.to_vec()
        }
    })
    .unwrap();
    let n = model.dof();
    let mut d = VehicleDynamics::new(&model, &m.road, seat, m.initial.seat_preload);
    let mut f = vec![0.0; n];
    d.net_forces(m.grid.time(k), &y, &mut f).unwrap();
    let mut dy = vec![0.0; y.len()];
    d.rhs(m.grid.time(k), &y, &mut dy).unwrap();
    let mut ws = seatopt::simulation::Workspace::new(&model);
    seatopt::simulation::recursive::dynamics(&model, &mut ws, &y[..n], &y[n..2 * n]);
    let p = model.prescribed.len();
    let mut kkt = DMatrix::zeros(n + p, n + p);
    kkt.view_mut((0, 0), (n, n)).copy_from(&ws.mass_matrix);
    for (j, &c) in model.prescribed.iter().enumerate() {
        kkt[(c, n + j)] = -1.0;
        kkt[(n + j, c)] = 1.0;
    }
    let mut rhs = DVector::zeros(n + p);
    rhs.rows_mut(0, n).copy_from_slice(&f);
    let sol = kkt.lu().solve(&rhs).unwrap();
    for i in 0..n {
        assert!(
            (sol[i] - dy[n + i]).abs() < 1e-8 * (1.0 + sol[i].abs()),
            "q̈[{i}]: {} vs {}",
            sol[i],
            dy[n + i]
        );
    }
    for j in 0..p {
        let r = d.out.reactions[j];
        assert!(
            (sol[n + j] - r).abs() < 1e-6 * (1.0 + r.abs()),
            "reaction {j}: {} vs {r}",
            sol[n + j]
        );
    }
    assert!(
        d.out.reactions.iter().any(|r| r.abs() > 1.0),
        "the bump loads the steering: {:?}",
        d.out.reactions
    );
}

#[test]
fn several_mass_matrix_solves_at_once_match_one_at_a_time_bit_for_bit_and_solve_a_ff() {
    use nalgebra::{DMatrix, DVector};
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let mut d = reference_dynamics(&m);
    let n = model.dof();
    let mut dy = vec![0.0; m.initial.y.len()];
    d.rhs(0.0, &m.initial.y, &mut dy).unwrap();
    // Six right-hand sides: a full block of four and a partial one.
    let count = 6;
    let b: Vec<f64> = (0..count * n)
        .map(|k| ((k * 7919) % 113) as f64 / 17.0 - 3.0)
        .collect();
    let mut together = b.clone();
    d.solve_mass_matrix_columns(&mut together, count);
    let mut ws = seatopt::simulation::Workspace::new(&model);
    seatopt::simulation::recursive::dynamics(
        &model,
        &mut ws,
        &m.initial.y[..n],
        &m.initial.y[n..2 * n],
    );
    let free: Vec<usize> = (0..n).filter(|c| !model.prescribed.contains(c)).collect();
    let a_ff = DMatrix::from_fn(free.len(), free.len(), |i, j| {
        ws.mass_matrix[(free[i], free[j])]
    });
    for c in 0..count {
        let column = &b[c * n..][..n];
        let mut alone = column.to_vec();
        d.solve_mass_matrix(&mut alone);
        assert_eq!(&together[c * n..][..n], &alone[..], "column {c}");
        for &p in &model.prescribed {
            assert_eq!(alone[p], 0.0, "prescribed coordinate {p} of column {c}");
        }
        // A_ff x_f = b_f, against the dense mass matrix of the recursive dynamics.
        let x = DVector::from_iterator(free.len(), free.iter().map(|&i| alone[i]));
        let residual =
            &a_ff * x - DVector::from_iterator(free.len(), free.iter().map(|&i| column[i]));
        let scale = free.iter().map(|&i| column[i].abs()).fold(1.0, f64::max);
        assert!(
            residual.amax() < 1e-9 * scale,
            "column {c}: residual {}",
            residual.amax()
        );
    }
}
