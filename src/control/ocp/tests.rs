//! Tests of the transcription and its SCP on a synthetic floor motion (a 2.5 Hz cabin
//! pulse under a 105 kg seat): consistency with the decoupled model's integrator, the
//! sparse subproblem against the dense condensed one and a brute-force grid, SCP against a
//! direct search, and the first-order conditions at the converged point.

use nalgebra::DMatrix;

use super::controls::Controls;
use super::scp::{self, criticality, ScpSettings};
use super::transcription::{Trajectory, Transcription, TravelBound};
use crate::objective::criteria::lobes;
use crate::objective::variables::{DecisionVariables, VariableSet, VariableSettings};
use crate::objective::{CriterionForm, CriterionKind, Scoring};
use crate::optimise::peak_model::Peaks;
use crate::optimise::scp_model::{self, grid_minimum, ClarabelLimits, Subproblem};
use crate::simulation::decoupled_seat::{DecoupledSeat, SeatOutput};
use crate::simulation::integrator::TimeGrid;

const LIMITS: ClarabelLimits = ClarabelLimits {
    max_iter: 200,
    tolerance: 1e-10,
};

/// A seat (m = 105 kg, preload m g) on a floor that rises in a 2.5 Hz pulse over `duration`.
fn synthetic(step: f64, duration: f64) -> DecoupledSeat {
    let grid = TimeGrid::new(step, duration).unwrap();
    let (m, g) = (105.0, 9.81);
    let acc = |t: f64| {
        4.0 * (2.0 * std::f64::consts::PI * 2.5 * t).sin()
            * (-((t - 0.3 * duration) / (0.25 * duration)).powi(2)).exp()
    };
    let n = grid.steps + 1;
    let a: Vec<f64> = (0..n).map(|k| acc(grid.time(k))).collect();
    let floor = [
        a.iter().map(|a| -g - a).collect(),
        vec![0.0; n],
        a.clone(),
        vec![1.0; n],
        vec![0.0; n],
        vec![0.0; n],
    ];
    DecoupledSeat::new(grid, m, m * g, [0.0, 0.0], floor)
}

fn variables(n_d: usize, duration: f64) -> DecisionVariables {
    let mut s = VariableSettings::new(VariableSet::D3);
    s.n_d = n_d;
    s.duration = duration;
    DecisionVariables::new(&s).unwrap()
}

/// The three criteria under the paper's scoring with n_e = 4 (a short signal).
fn forms(scoring: &Scoring) -> [CriterionForm; 3] {
    [
        scoring.form(CriterionKind::Omega1),
        scoring.form(CriterionKind::Omega2),
        scoring.form(CriterionKind::OmegaRef),
    ]
}

/// The dense condensed reference: the signal's Jacobian in scaled variables by central
/// differences of the decoupled model itself.
fn dense_jacobian(p: &Transcription<'_>, traj: &Trajectory) -> DMatrix<f64> {
    let (lo, hi) = (p.lower_bounds(), p.upper_bounds());
    let cols: Vec<Vec<f64>> = (0..p.dimension())
        .map(|j| {
            let h = 1e-6 * (hi[j] - lo[j]);
            let mut xp = traj.x.clone();
            let mut xm = traj.x.clone();
            xp[j] += h;
            xm[j] -= h;
            let (ap, am) = (p.trajectory(&xp).unwrap(), p.trajectory(&xm).unwrap());
            ap.signal
                .iter()
                .zip(&am.signal)
                .map(|(a, b)| (a - b) / (2.0 * h) * (hi[j] - lo[j]))
                .collect()
        })
        .collect();
    DMatrix::from_fn(traj.signal.len(), cols.len(), |r, c| cols[c][r])
}

/// The transcription's RK4 step reproduces the decoupled model's trajectory.
#[test]
fn collocation_steps_are_the_decoupled_integrator() {
    let seat = synthetic(0.005, 0.6);
    let vars = variables(4, 0.6);
    let scoring = Scoring::new(4, 1.0, &seat.grid).unwrap();
    let corr = vec![0.0; seat.grid.steps + 1];
    let form = scoring.form(CriterionKind::Omega1);
    let p =
        Transcription::new(&seat, SeatOutput::Absolute, &corr, &vars, (&scoring, form)).unwrap();
    let x: Vec<f64> = (0..8)
        .map(|j| {
            if j < 4 {
                300.0 + 700.0 * j as f64
            } else {
                2e4 + 3e4 * (j - 4) as f64
            }
        })
        .collect();
    let traj = p.trajectory(&x).unwrap();
    for k in 0..seat.grid.steps {
        let next = p.next_state(&traj, k);
        for (got, want) in next.iter().zip(traj.states[k + 1]) {
            assert!((got - want).abs() <= 1e-12 * (1.0 + want.abs()), "step {k}");
        }
    }
}

/// On a small horizon the sparse transcribed subproblem (controls, states and outputs as
/// variables, exact tangents) has the same minimum as the dense condensed subproblem of
/// `scp_model` built from a finite-difference Jacobian of the model; with two variables
/// both match a brute-force grid of the dense model.
#[test]
fn sparse_subproblem_matches_the_dense_reference() {
    let seat = synthetic(0.005, 0.6);
    let scoring = Scoring::new(4, 1.0, &seat.grid).unwrap();
    let corr: Vec<f64> = (0..=seat.grid.steps)
        .map(|k| 0.05 * (k as f64 * 0.1).cos())
        .collect();
    for n_d in [1, 3] {
        let vars = variables(n_d, 0.6);
        for form in forms(&scoring) {
            let p = Transcription::new(&seat, SeatOutput::Absolute, &corr, &vars, (&scoring, form))
                .unwrap();
            let traj = p.trajectory(&vars.start()).unwrap();
            let lin = p.linearise(&traj);
            let radius = 0.3;
            let sparse = p.step(&traj, &lin, (radius, 1e6), LIMITS).unwrap();
            let jac = dense_jacobian(&p, &traj);
            let (lo, hi) = (vars.lower_bounds(), vars.upper_bounds());
            let lower: Vec<f64> = (0..lo.len())
                .map(|j| (-(traj.x[j] - lo[j]) / (hi[j] - lo[j])).max(-radius))
                .collect();
            let upper: Vec<f64> = (0..lo.len())
                .map(|j| ((hi[j] - traj.x[j]) / (hi[j] - lo[j])).min(radius))
                .collect();
            let lb = lobes(&traj.signal);
            let sp = Subproblem {
                form,
                signal: &traj.signal,
                jacobian: &jac,
                weights: scoring.weights(),
                peaks: Peaks {
                    lobes: &lb,
                    count: scoring.extrema(&traj.signal).len(),
                },
                lower: &lower,
                upper: &upper,
                value: traj.value,
            };
            let dense = scp_model::solve(&sp, LIMITS).unwrap();
            let tol = 1e-6 * traj.value;
            assert!(
                (sparse.model - dense.model).abs() < tol,
                "n_d {n_d} {form:?}: sparse {} dense {}",
                sparse.model,
                dense.model
            );
            assert!(
                sparse.model < 0.99 * traj.value,
                "{form:?}: the step must help"
            );
            if n_d == 1 {
                let g = grid_minimum(&sp, 120);
                assert!(
                    sparse.model <= g + tol && sparse.model >= g * (1.0 - 1e-4),
                    "{form:?}"
                );
            }
        }
    }
}

/// SCP on a constant seat (n_d = 1, two variables) from a 3 × 3 lattice of starts reaches
/// the minimum of a direct search (a 41 × 41 grid refined three times about its best cell)
/// of the decoupled criterion. (One start is not enough: from the reference seat SCP stops
/// at the stiff, heavily damped corner, a genuine local minimum of this floor motion.)
#[test]
fn scp_matches_a_direct_search_on_a_constant_seat() {
    let seat = synthetic(0.005, 1.0);
    let scoring = Scoring::new(4, 1.0, &seat.grid).unwrap();
    let corr = vec![0.0; seat.grid.steps + 1];
    let vars = variables(1, 1.0);
    for form in forms(&scoring) {
        let p = Transcription::new(&seat, SeatOutput::Absolute, &corr, &vars, (&scoring, form))
            .unwrap();
        let (lo0, hi0) = (vars.lower_bounds(), vars.upper_bounds());
        let mut v = f64::INFINITY;
        for (a, b) in [1.0, 3.0, 5.0]
            .iter()
            .flat_map(|a| [1.0, 3.0, 5.0].map(|b| (*a, b)))
        {
            let x0 = vec![
                lo0[0] + a / 6.0 * (hi0[0] - lo0[0]),
                lo0[1] + b / 6.0 * (hi0[1] - lo0[1]),
            ];
            let out = scp::run(&p, &x0, &ScpSettings::default()).unwrap();
            assert!(
                out.best.value <= out.history[0],
                "{form:?}: SCP is monotone"
            );
            v = v.min(out.best.value);
        }
        let f = |x: &[f64]| p.trajectory(x).unwrap().value;
        let (mut lo, mut hi) = (vars.lower_bounds().to_vec(), vars.upper_bounds().to_vec());
        let mut best = (vars.start(), f(&vars.start()));
        for _ in 0..4 {
            let h: Vec<f64> = (0..2).map(|j| (hi[j] - lo[j]) / 40.0).collect();
            for i in 0..=40 {
                for k in 0..=40 {
                    let x = vec![lo[0] + i as f64 * h[0], lo[1] + k as f64 * h[1]];
                    let v = f(&x);
                    if v < best.1 {
                        best = (x, v);
                    }
                }
            }
            for j in 0..2 {
                lo[j] = (best.0[j] - 2.0 * h[j]).max(vars.lower_bounds()[j]);
                hi[j] = (best.0[j] + 2.0 * h[j]).min(vars.upper_bounds()[j]);
            }
        }
        assert!(
            v <= best.1 * (1.0 + 2e-3),
            "{form:?}: SCP {v} direct search {}",
            best.1
        );
    }
}

/// At SCP's converged point on a 12-node schedule: the convex model over a small ball
/// predicts no decrease (criticality < 1e-5 for every criterion), and for the smooth Ω2
/// the box-projected gradient by central differences is below 1e-3·f in scaled variables.
#[test]
fn converged_point_satisfies_first_order_conditions() {
    let seat = synthetic(0.005, 1.0);
    let scoring = Scoring::new(4, 1.0, &seat.grid).unwrap();
    let corr = vec![0.0; seat.grid.steps + 1];
    let vars = variables(6, 1.0);
    for form in forms(&scoring) {
        let p = Transcription::new(&seat, SeatOutput::Absolute, &corr, &vars, (&scoring, form))
            .unwrap();
        let s = ScpSettings {
            max_iterations: 200,
            relative_tolerance: 1e-9,
            ..ScpSettings::default()
        };
        let out = scp::run(&p, &vars.start(), &s).unwrap();
        let chi = criticality(&p, &out.best, 1e-3, &s).unwrap();
        assert!(
            chi < 1e-5,
            "{form:?}: criticality {chi}, stop {:?}",
            out.stop
        );
        if matches!(form, CriterionForm::Omega2 { .. }) {
            let x = &out.best.x;
            let (lo, hi) = (vars.lower_bounds(), vars.upper_bounds());
            for j in 0..x.len() {
                let w = hi[j] - lo[j];
                let h = 1e-6 * w;
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[j] = (x[j] + h).min(hi[j]);
                xm[j] = (x[j] - h).max(lo[j]);
                let g = (p.trajectory(&xp).unwrap().value - p.trajectory(&xm).unwrap().value)
                    / (xp[j] - xm[j])
                    * w;
                let projected = if x[j] <= lo[j] + 1e-9 * w {
                    g.min(0.0)
                } else if x[j] >= hi[j] - 1e-9 * w {
                    g.max(0.0)
                } else {
                    g
                };
                assert!(
                    projected.abs() <= 1e-3 * out.best.value,
                    "Ω2 gradient {j}: {g}"
                );
            }
        }
    }
}

/// The dense condensed subproblem of `scp_model` at `traj` within `radius` (the reference of
/// the sparse one).
fn dense_minimum(
    p: &Transcription<'_>,
    traj: &Trajectory,
    scoring: &Scoring,
    form: CriterionForm,
    radius: f64,
) -> f64 {
    let jac = dense_jacobian(p, traj);
    let (lo, hi) = (p.lower_bounds(), p.upper_bounds());
    let lower: Vec<f64> = (0..lo.len())
        .map(|j| (-(traj.x[j] - lo[j]) / (hi[j] - lo[j])).max(-radius))
        .collect();
    let upper: Vec<f64> = (0..lo.len())
        .map(|j| ((hi[j] - traj.x[j]) / (hi[j] - lo[j])).min(radius))
        .collect();
    let lb = lobes(&traj.signal);
    let sp = Subproblem {
        form,
        signal: &traj.signal,
        jacobian: &jac,
        weights: scoring.weights(),
        peaks: Peaks {
            lobes: &lb,
            count: scoring.extrema(&traj.signal).len(),
        },
        lower: &lower,
        upper: &upper,
        value: traj.value,
    };
    scp_model::solve(&sp, LIMITS).unwrap().model
}

/// With lagged commands (three per parameter through a 20 ms lag, the realised values as
/// lag states in equality rows) the sparse subproblem has the same minimum as the dense
/// condensed one built from a finite-difference Jacobian with respect to the commands.
#[test]
fn lagged_subproblem_matches_the_dense_reference() {
    let seat = synthetic(0.005, 0.6);
    let scoring = Scoring::new(4, 1.0, &seat.grid).unwrap();
    let corr = vec![0.0; seat.grid.steps + 1];
    let vars = variables(2 * seat.grid.steps, 0.6);
    let lagged = Controls::Lagged {
        period_steps: 40,
        tau: 0.02,
    };
    let x = [800.0, 2500.0, 1200.0, 5e4, 1.1e5, 7e4];
    for form in forms(&scoring) {
        let p = Transcription::new(&seat, SeatOutput::Absolute, &corr, &vars, (&scoring, form))
            .unwrap()
            .with_controls(lagged)
            .unwrap();
        assert_eq!(p.dimension(), 6);
        let traj = p.trajectory(&x).unwrap();
        let lin = p.linearise(&traj);
        let sparse = p.step(&traj, &lin, (0.3, 1e6), LIMITS).unwrap();
        let dense = dense_minimum(&p, &traj, &scoring, form, 0.3);
        assert!(
            (sparse.model - dense).abs() < 1e-6 * traj.value,
            "{form:?}: sparse {} dense {dense}",
            sparse.model
        );
        assert!(
            sparse.model < 0.99 * traj.value,
            "{form:?}: the step must help"
        );
    }
}

/// A travel bound at 80 % of the unconstrained optimum's travel holds at SCP's solution
/// (to 1e-4 of the bound), costs criterion rather than gaining any, and is exact: ten
/// times the penalty weight gives the same point.
#[test]
fn travel_bound_holds_at_the_solution() {
    let seat = synthetic(0.005, 1.0);
    let scoring = Scoring::new(4, 1.0, &seat.grid).unwrap();
    let corr = vec![0.0; seat.grid.steps + 1];
    let vars = variables(6, 1.0);
    let form = scoring.form(CriterionKind::Omega1);
    let s = ScpSettings {
        max_iterations: 200,
        relative_tolerance: 1e-9,
        ..ScpSettings::default()
    };
    let free =
        Transcription::new(&seat, SeatOutput::Absolute, &corr, &vars, (&scoring, form)).unwrap();
    let free_best = scp::run(&free, &vars.start(), &s).unwrap().best;
    let bound = 0.8 * free_best.travel;
    let bounded = |weight: f64| {
        let p = Transcription::new(&seat, SeatOutput::Absolute, &corr, &vars, (&scoring, form))
            .unwrap()
            .with_travel_bound(TravelBound {
                max_travel: bound,
                correction: &[],
                penalty: weight * free_best.criterion / bound,
            })
            .unwrap();
        scp::run(&p, &vars.start(), &s).unwrap().best
    };
    let best = bounded(100.0);
    assert!(
        best.travel <= bound * (1.0 + 1e-4),
        "travel {} bound {bound}",
        best.travel
    );
    assert!(best.criterion >= free_best.criterion * (1.0 - 1e-6));
    let stiffer = bounded(1000.0);
    assert!(
        (stiffer.criterion - best.criterion).abs() < 1e-3 * best.criterion,
        "penalty 100: {}, 1000: {}",
        best.criterion,
        stiffer.criterion
    );
}
