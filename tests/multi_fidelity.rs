//! The multi-fidelity method (docs/design.md#12-multi-fidelity-optimisation): the seat-decoupled
//! model reproduces the coupled seat signal at a fixed floor motion; the corrected trust region
//! converges to the FULL model's optimum of a bounded least-squares problem whose cheap model is
//! deliberately biased; and a quick run on the truck improves the reference seat, every reported
//! value a full simulation's.

mod common;

use std::sync::Mutex;

use nalgebra::DMatrix;
use seatopt::model::Model;
use seatopt::objective::criteria::dominant_extrema;
use seatopt::objective::variables::{VariableSet, VariableSettings};
use seatopt::objective::{
    Cost, CriterionForm, CriterionKind, DecoupledObjective, Linearisation, Objective,
    ObjectiveError, PenaltySettings, SampledSignal, SeatObjective, SeatObjectiveSettings,
    LOW_FIDELITY_COST,
};
use seatopt::optimise::gradient::criterion_gradient;
use seatopt::optimise::{Budget, MultiFidelity, Optimiser, Termination};
use seatopt::simulation::manoeuvre::Manoeuvre;
use seatopt::study::starts::StartedAt;

fn rms(a: &[f64]) -> f64 {
    (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt()
}

use common::sharp_bump as sharp;

fn seat_objective<'m>(m: &'m Manoeuvre<'m>, set: VariableSet) -> SeatObjective<'m> {
    let settings = SeatObjectiveSettings::new(CriterionKind::Omega2, VariableSettings::new(set));
    SeatObjective::new(m, settings).unwrap()
}

/// At a fixed floor motion (recorded by the full run at the same x) the 1-DOF seat reproduces the
/// coupled seat signal (docs/design.md#12-multi-fidelity-optimisation asks < 1 % RMS): measured
/// 4.7e-3 relative RMS at the reference seat and 2.7e-3 at the soft schedule on the sharp bump with
/// the default etdrk4-substeps at 4 ms (1.2e-3 and 7.6e-4 with frozen-mass RK4 at 1.25 ms): the two
/// integrations' step errors differ (the floor terms are interpolated at the half steps). A
/// low-fidelity run is charged LOW_FIDELITY_COST in the parent's cost too.
#[test]
fn decoupled_seat_reproduces_the_coupled_signal_at_its_floor_motion() {
    let model = Model::default_vehicle();
    let m = sharp(&model);
    let obj = seat_objective(&m, VariableSet::D3);
    let reference = obj.start();
    // A soft, lightly damped schedule far from the reference, as a second anchor.
    let soft: Vec<f64> = (0..30)
        .map(|j| {
            if j < 15 {
                300.0 + 50.0 * j as f64
            } else {
                2.0e4 + 2.0e3 * (j - 15) as f64
            }
        })
        .collect();
    for (name, x) in [("reference", &reference), ("soft", &soft)] {
        let full = obj.signal(x).unwrap().values;
        let low = DecoupledObjective::at(&obj, x).unwrap().unwrap();
        let error = rms(low.correction()) / rms(&full);
        assert!(error < 6e-3, "{name}: relative RMS error {error:.3e}");
        assert!(
            error > 0.0,
            "{name}: the decoupled run is an independent integration"
        );
        // The corrected model equals the full signal at its anchor.
        let corrected = low.signal(x).unwrap().values;
        assert!(corrected
            .iter()
            .zip(&full)
            .all(|(a, b)| (a - b).abs() < 1e-12));
    }
    // Away from the anchor the seat's reaction on the cabin is missing: a clear difference.
    let low = DecoupledObjective::at(&obj, &reference).unwrap().unwrap();
    let before = obj.cost().simulation_equivalents;
    let off = low.signal(&soft).unwrap().values;
    let charged = obj.cost().simulation_equivalents - before;
    assert!(
        (charged - LOW_FIDELITY_COST).abs() < 1e-12,
        "charged {charged}"
    );
    let full = obj.signal(&soft).unwrap().values;
    let diff: Vec<f64> = off.iter().zip(&full).map(|(a, b)| a - b).collect();
    assert!(
        rms(&diff) / rms(&full) > 1e-2,
        "coupling {:.3e}",
        rms(&diff) / rms(&full)
    );
}

/// a_k(x) = g(x_i − c_i − δ_k), i = k mod 3, δ_k = ±0.1 (k < 3, k ≥ 3), g(r) = r + r³/2, equal
/// weights: each variable's two samples are odd and monotone in it and symmetric about c_i,
/// so the bounded optimum of an even criterion (mean square, Ω2) is x* = clamp(c, 0, 1).
const C: [f64; 3] = [0.3, 1.4, -0.2];
const X_STAR: [f64; 3] = [0.3, 1.0, 0.0];
const SAMPLES: usize = 6;

fn full_signal(x: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
    let mut j = DMatrix::zeros(SAMPLES, 3);
    let a = (0..SAMPLES)
        .map(|k| {
            let delta = if k < 3 { 0.1 } else { -0.1 };
            let (i, r) = (k % 3, x[k % 3] - C[k % 3] - delta);
            j[(k, i)] = 1.0 + 1.5 * r * r;
            r + 0.5 * r.powi(3)
        })
        .collect();
    (a, j)
}

/// The biased cheap model: linear, coupled and shifted, a_k = (x_i − c'_i) + 0.4 (x_{i+1} − c'_{i+1}).
fn cheap_signal(x: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
    let shifted = [C[0] + 0.15, C[1] - 0.1, C[2] + 0.2];
    let mut j = DMatrix::zeros(SAMPLES, 3);
    let a = (0..SAMPLES)
        .map(|k| {
            let (i, i1) = (k % 3, (k + 1) % 3);
            j[(k, i)] = 1.0;
            j[(k, i1)] = 0.4;
            x[i] - shifted[i] + 0.4 * (x[i1] - shifted[i1])
        })
        .collect();
    (a, j)
}

type SignalFn = fn(&[f64]) -> (Vec<f64>, DMatrix<f64>);

/// A box problem on [0, 1]³: a signal function, its form and cost accounting. The full
/// problem charges 1 per signal and 1 + n per linearisation; the cheap one (the full
/// problem's `low_fidelity`, corrected to match at the anchor) 1e-3, also in the parent's cost.
struct LeastSquares<'p> {
    form: CriterionForm,
    model: SignalFn,
    weights: Vec<f64>,
    start: Vec<f64>,
    correction: Vec<f64>,
    charge: f64,
    parent: Option<&'p LeastSquares<'p>>,
    cost: Mutex<Cost>,
}

impl<'p> LeastSquares<'p> {
    fn full(form: CriterionForm) -> Self {
        LeastSquares {
            form,
            model: full_signal,
            weights: vec![1.0 / SAMPLES as f64; SAMPLES],
            start: vec![0.9, 0.2, 0.7],
            correction: vec![0.0; SAMPLES],
            charge: 1.0,
            parent: None,
            cost: Mutex::default(),
        }
    }

    fn add(&self, sims: f64) {
        self.cost.lock().unwrap().simulation_equivalents += sims;
        if let Some(p) = self.parent {
            p.add(sims);
        }
    }

    fn evaluate(&self, x: &[f64], sims: f64) -> (Vec<f64>, DMatrix<f64>) {
        self.add(sims * self.charge);
        let (mut a, j) = (self.model)(x);
        a.iter_mut()
            .zip(&self.correction)
            .for_each(|(a, c)| *a += c);
        (a, j)
    }
}

impl Objective for LeastSquares<'_> {
    fn dimension(&self) -> usize {
        3
    }
    fn lower_bounds(&self) -> &[f64] {
        &[0.0; 3]
    }
    fn upper_bounds(&self) -> &[f64] {
        &[1.0; 3]
    }
    fn start(&self) -> Vec<f64> {
        self.start.clone()
    }
    fn form(&self) -> CriterionForm {
        self.form
    }
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        let values = self.evaluate(x, 1.0).0;
        Ok(SampledSignal {
            extrema: dominant_extrema(&values, 3),
            values,
            weights: self.weights.clone(),
            duration: 1.0,
        })
    }
    fn penalty_settings(&self) -> PenaltySettings {
        PenaltySettings::from_reference(1.0)
    }
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        let (signal, jacobian) = self.evaluate(x, 4.0);
        let extrema = dominant_extrema(&signal, 3);
        Ok(Linearisation {
            signal,
            jacobian,
            weights: self.weights.clone(),
            extrema,
        })
    }
    fn cost(&self) -> Cost {
        *self.cost.lock().unwrap()
    }
    fn low_fidelity(
        &self,
        anchor: &[f64],
    ) -> Option<Result<Box<dyn Objective + '_>, ObjectiveError>> {
        let full = self.evaluate(anchor, 1.0).0;
        let cheap = cheap_signal(anchor).0;
        Some(Ok(Box::new(LeastSquares {
            model: cheap_signal,
            start: anchor.to_vec(),
            correction: full.iter().zip(&cheap).map(|(f, c)| f - c).collect(),
            charge: 1e-3,
            parent: Some(self),
            cost: Mutex::default(),
            weights: self.weights.clone(),
            form: self.form,
        })))
    }
}

/// Projected gradient of `problem`'s criterion at x on [0, 1]³ (∞-norm).
fn projected_gradient(problem: &dyn Objective, x: &[f64]) -> f64 {
    let g = criterion_gradient(&problem.form(), &problem.linearise(x).unwrap());
    (0..3)
        .map(|i| (x[i] - g[i]).clamp(0.0, 1.0) - x[i])
        .fold(0.0, |m: f64, v| m.max(v.abs()))
}

/// The method must reach the TRUE optimum x* = clamp(c), although the cheap model, even
/// corrected to match the full signal at x*, is not stationary there.
#[test]
fn multi_fidelity_converges_to_the_full_optimum_despite_a_biased_cheap_model() {
    let forms = [
        CriterionForm::MeanSquare { duration: 1.0 },
        CriterionForm::Omega2 {
            c: 1.0,
            duration: 1.0,
        },
    ];
    for form in forms {
        let problem = LeastSquares::full(form);
        let cheap = problem.low_fidelity(&X_STAR).unwrap().unwrap();
        let bias = projected_gradient(cheap.as_ref(), &X_STAR);
        assert!(
            bias > 1e-2,
            "{form:?}: the cheap model is stationary at x* ({bias:.3e})"
        );
        assert!(projected_gradient(&problem, &X_STAR) < 1e-12);

        let record = MultiFidelity::default()
            .run(&problem, &Budget::simulations(500.0), &mut [])
            .unwrap();
        let error = record
            .x_best
            .iter()
            .zip(&X_STAR)
            .fold(0.0, |m: f64, (a, b)| m.max((a - b).abs()));
        assert!(
            error < 1e-4,
            "{form:?}: x = {:?} ({})",
            record.x_best,
            record.termination
        );
        assert!(
            matches!(
                record.termination,
                Termination::Converged(_) | Termination::StepTolerance
            ),
            "{form:?}: {}",
            record.termination
        );
        let f_star = problem.value(&X_STAR).unwrap();
        assert!(
            record.criterion_best <= f_star * (1.0 + 1e-6),
            "{form:?}: {} vs {f_star}",
            record.criterion_best
        );
        // The first-order phase was needed: the zeroth-order fixed point is biased.
        assert!(
            record.notes.iter().any(|n| n.contains("first order")),
            "{form:?}: {:?}",
            record.notes
        );
    }
}

/// A quick run on the truck (sharp bump, Ω2, d1: 15 damping nodes): within a budget of three
/// simulation-equivalents (crossed by at most one call: a full Jacobian, 1 + 0.53 n) it
/// improves the reference seat by more than 1 %, and its reported criterion is that of a full
/// simulation at its reported point.
#[test]
fn a_quick_truck_run_improves_the_reference_with_full_values() {
    let model = Model::default_vehicle();
    let m = sharp(&model);
    let obj = seat_objective(&m, VariableSet::D1);
    let record = MultiFidelity::default()
        .run(&obj, &Budget::simulations(3.0), &mut [])
        .unwrap();
    assert!(
        record.criterion_best < 0.99 * record.criterion_start,
        "{record:?}"
    );
    let crossing = 1.0 + 0.6 * 15.0;
    assert!(
        record.evaluations < 3.0 + crossing,
        "{} simulation-equivalents",
        record.evaluations
    );
    let check = seat_objective(&m, VariableSet::D1);
    let full = check.value(&record.x_best).unwrap();
    assert!(
        (full - record.criterion_best).abs() <= 1e-12 * full,
        "{full} vs {}",
        record.criterion_best
    );
    assert!(record.omega_ref_after < record.omega_ref_before);
}

/// A wrapped problem keeps its cheap model: the protocol's Latin-hypercube starts
/// (`study::starts::StartedAt`, docs/design.md#11-certified-optima-and-the-benchmark-protocol) run
/// `multi-fidelity` like the reference start.
#[test]
fn multi_fidelity_runs_from_a_shifted_start() {
    let model = Model::default_vehicle();
    let m = sharp(&model);
    let obj = seat_objective(&m, VariableSet::D1);
    let start = vec![800.0; obj.dimension()];
    let started = StartedAt::new(&obj, start.clone()).unwrap();
    assert!(started.low_fidelity(&start).is_some());
    let record = MultiFidelity::default()
        .run(&started, &Budget::simulations(2.0), &mut [])
        .unwrap();
    let at_start = seat_objective(&m, VariableSet::D1).value(&start).unwrap();
    assert!((record.criterion_start - at_start).abs() <= 1e-12 * at_start);
    assert!(record.criterion_best <= record.criterion_start);
}

/// The certified f* of `case` in studies/best-known.json.
fn certified_f_star(case: &str) -> f64 {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/best-known.json");
    let text = std::fs::read_to_string(path).expect("studies/best-known.json is committed");
    let file: seatopt::study::certify::BestKnownFile = serde_json::from_str(&text).unwrap();
    file.case(case).expect("case in best-known.json").f_star
}

/// The first step's screening of the constant seats on the cheap model (a global start)
/// takes sharp Ω2 d3 from the reference seat into the certified optimum's basin (the soft
/// seat, stiffness at its lower bound): within 1 % of f*. Without the screening the same run
/// stays in the reference's basin, whose local optimum lies about 5 % above f*.
#[test]
fn screening_the_constant_seats_reaches_the_certified_basin() {
    let model = Model::default_vehicle();
    let m = sharp(&model);
    let f_star = certified_f_star("sharp-omega2-d3");
    let obj = seat_objective(&m, VariableSet::D3);
    assert_eq!(obj.candidates().len(), 81);
    let record = MultiFidelity::default()
        .run(&obj, &Budget::simulations(150.0), &mut [])
        .unwrap();
    assert!(
        record.criterion_best <= 1.01 * f_star,
        "{} vs f* = {f_star} ({})",
        record.criterion_best,
        record.termination
    );
    assert!(record.notes.iter().any(|n| n.contains("global start")));
    let local = seat_objective(&m, VariableSet::D3);
    let off = MultiFidelity {
        screen_candidates: false,
        ..MultiFidelity::default()
    }
    .run(&local, &Budget::simulations(150.0), &mut [])
    .unwrap();
    assert!(
        off.criterion_best > 1.02 * f_star,
        "{} vs f* = {f_star}",
        off.criterion_best
    );
    assert!(MultiFidelity::default()
        .with_screen_candidates(0.5)
        .is_err());
}
