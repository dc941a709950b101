//! The seat objective (docs/design.md#9-optimisers): restarts reproduce full runs bit for bit, the
//! restarted Jacobian matches central differences of full simulations, and its cost is below 0.6 n.

mod common;

use common::{restarted_and_full_signals, sharp_bump};
use seatopt::model::Model;
use seatopt::objective::variables::{VariableSet, VariableSettings};
use seatopt::objective::{CriterionKind, Objective, SeatObjective, SeatObjectiveSettings};
use seatopt::simulation::manoeuvre::reference_schedule;

#[test]
fn a_restart_from_a_stored_state_reproduces_the_full_run_bit_for_bit() {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let seat = reference_schedule(&model);
    let start = m.grid.step_at_or_before(1.2);
    let (restarted, full) = restarted_and_full_signals(&m, &seat, start);
    assert_eq!(restarted.len(), full.len());
    assert!(restarted
        .iter()
        .zip(&full)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn restarted_jacobian_matches_central_differences_and_costs_under_0_6_n() {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let settings = SeatObjectiveSettings::new(
        CriterionKind::Omega2,
        VariableSettings::new(VariableSet::D3),
    );
    let obj = SeatObjective::new(&m, settings).unwrap();
    let mut x = obj.start();
    // A non-trivial point inside the box.
    for (i, v) in x.iter_mut().enumerate() {
        *v *= 1.0 + 0.2 * ((i as f64) * 0.7).sin();
    }
    let before = obj.cost();
    let lin = obj.linearise(&x).unwrap();
    let spent = obj.cost().simulation_equivalents - before.simulation_equivalents;
    let n = obj.dimension() as f64;
    // One base run plus Σ (t_e − t_{i−1}) / t_e over the columns, each restarted at the last
    // step at or before t_{i−1} = 0.2 (i − 1) s (step 50 (i − 1) of 750) that is a multiple of
    // the default integrator's mass-refresh interval of 4 steps: 1 + 2·(11 250 − 5 236)/750
    // = 17.0373 for d3 (a restart at t_{i−1} itself would give 1 + 2·8 = 17).
    let starts = (0..15).map(|k| 50 * k - (50 * k) % 4);
    let expected = 1.0 + 2.0 * starts.map(|s| (750 - s) as f64 / 750.0).sum::<f64>();
    assert!((expected - (1.0 + 2.0 * 6014.0 / 750.0)).abs() < 1e-12);
    assert!(
        (spent - expected).abs() < 1e-9,
        "spent {spent}, expected {expected}"
    );
    assert!(
        spent - 1.0 < 0.6 * n,
        "Jacobian cost {} ≥ 0.6 n",
        spent - 1.0
    );
    for j in [0, 7, 14, 15, 22, 29] {
        let (lo, hi) = (obj.lower_bounds()[j], obj.upper_bounds()[j]);
        let h = 1e-4 * (hi - lo);
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[j] += h;
        xm[j] -= h;
        let (ap, am) = (
            obj.signal(&xp).unwrap().values,
            obj.signal(&xm).unwrap().values,
        );
        let central: Vec<f64> = ap
            .iter()
            .zip(&am)
            .map(|(p, q)| (p - q) / (2.0 * h))
            .collect();
        let col = lin.jacobian.column(j);
        let diff: f64 = central
            .iter()
            .zip(col.iter())
            .map(|(c, r)| (c - r).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm: f64 = central.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert!(norm > 0.0, "column {j} is zero");
        assert!(
            diff / norm < 1e-4,
            "column {j}: relative difference {:e}",
            diff / norm
        );
    }
}
