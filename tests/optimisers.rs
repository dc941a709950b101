//! Optimisers on problems with known minima (DESIGN §9): Rosenbrock as a residual signal
//! (2-D and chained 10-D), a quadratic with active bounds, bounded linear least squares
//! (solved independently by active-set enumeration) and Ω2 / Ω1 of a linear signal (against
//! a fine grid); plus budget, history, interrupt, settings and record bookkeeping.

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use cpu_time::ThreadTime;
use nalgebra::{DMatrix, DVector};
use seatopt::error::SimulationError;
use seatopt::objective::criteria::{dominant_extrema, trapezoid_weights};
use seatopt::objective::{
    Cost, CriterionForm, Linearisation, Objective, ObjectiveError, PenaltySettings, SampledSignal,
};
use seatopt::optimise::gradient::criterion_gradient;
use seatopt::optimise::{
    Budget, Evaluation, Executor, HookeJeeves, Lbfgs, LogObserver, NelderMead, Observer,
    OptimiseError, Optimiser, RunRecord, Scp, TargetObserver, Termination,
};

type Model = Box<dyn Fn(&[f64]) -> (Vec<f64>, DMatrix<f64>) + Sync>;

/// A box problem whose criterion is a `CriterionForm` of a signal a(x) with Jacobian J(x).
/// value/penalised/signal cost 1 simulation-equivalent, linearise 1 + n, Ω_ref 1.
struct SignalProblem {
    lower: Vec<f64>,
    upper: Vec<f64>,
    start: Vec<f64>,
    form: CriterionForm,
    weights: Vec<f64>,
    n_e: usize,
    model: Model,
    c1: f64,
    spin: u32,
    fails: fn(&[f64]) -> bool,
    cost: Mutex<Cost>,
}

impl SignalProblem {
    fn new(
        lower: Vec<f64>,
        upper: Vec<f64>,
        start: Vec<f64>,
        form: CriterionForm,
        weights: Vec<f64>,
        model: Model,
    ) -> Self {
        let mut p = SignalProblem {
            lower,
            upper,
            start,
            form,
            weights,
            n_e: 3,
            model,
            c1: 0.0,
            spin: 0,
            fails: |_| false,
            cost: Mutex::default(),
        };
        let (a, _) = (p.model)(&p.start);
        p.c1 = 10.0 * p.criterion(&a).max(1.0);
        p
    }

    fn criterion(&self, a: &[f64]) -> f64 {
        self.form
            .evaluate(a, &self.weights, &dominant_extrema(a, self.n_e))
    }

    /// Charges `sims` and the calling thread's CPU time of `f`.
    fn charge<T>(&self, sims: f64, f: impl FnOnce() -> T) -> T {
        let t0 = ThreadTime::now();
        let mut acc = 0.0_f64;
        for k in 0..self.spin {
            acc += (k as f64).sqrt();
        }
        std::hint::black_box(acc);
        let out = f();
        let mut c = self.cost.lock().unwrap();
        c.simulation_equivalents += sims;
        c.cpu_seconds += t0.elapsed().as_secs_f64();
        out
    }

    /// Dimension check; where `fails`, the "simulation" fails (charged one simulation).
    fn check(&self, x: &[f64]) -> Result<(), ObjectiveError> {
        if x.len() != self.lower.len() {
            return Err(ObjectiveError::Dimension {
                expected: self.lower.len(),
                got: x.len(),
            });
        }
        if (self.fails)(x) {
            self.charge(1.0, || ());
            return Err(SimulationError::Diverged {
                time: 0.0,
                body: "test".into(),
                message: format!("diverged at {x:?}"),
            }
            .into());
        }
        Ok(())
    }
}

impl Objective for SignalProblem {
    fn dimension(&self) -> usize {
        self.lower.len()
    }
    fn lower_bounds(&self) -> &[f64] {
        &self.lower
    }
    fn upper_bounds(&self) -> &[f64] {
        &self.upper
    }
    fn start(&self) -> Vec<f64> {
        self.start.clone()
    }
    fn form(&self) -> CriterionForm {
        self.form
    }
    fn penalty_settings(&self) -> PenaltySettings {
        PenaltySettings {
            c1: self.c1,
            c2: 10.0,
        }
    }
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        self.check(x)?;
        let a = self.charge(1.0, || (self.model)(x).0);
        Ok(SampledSignal {
            extrema: dominant_extrema(&a, self.n_e),
            weights: self.weights.clone(),
            duration: self.weights.iter().sum(),
            values: a,
        })
    }
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        self.check(x)?;
        let (signal, jacobian) = self.charge(1.0 + x.len() as f64, || (self.model)(x));
        let extrema = dominant_extrema(&signal, self.n_e);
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
}

/// Chained Rosenbrock residuals r = (10(x_{i+1} − x_i²), 1 − x_i), MeanSquare over unit weights.
fn rosenbrock(n: usize) -> SignalProblem {
    let model: Model = Box::new(move |x: &[f64]| {
        let mut a = Vec::new();
        let mut j = DMatrix::zeros(2 * (n - 1), n);
        for i in 0..n - 1 {
            a.push(10.0 * (x[i + 1] - x[i] * x[i]));
            j[(2 * i, i)] = -20.0 * x[i];
            j[(2 * i, i + 1)] = 10.0;
            a.push(1.0 - x[i]);
            j[(2 * i + 1, i)] = -1.0;
        }
        (a, j)
    });
    let start = (0..n)
        .map(|i| if i % 2 == 0 { -1.2 } else { 1.0 })
        .collect();
    let form = CriterionForm::MeanSquare { duration: 1.0 };
    SignalProblem::new(
        vec![-2.0; n],
        vec![2.0; n],
        start,
        form,
        vec![1.0; 2 * (n - 1)],
        model,
    )
}

/// a(x) = b + M x with the given form and weights.
fn linear(
    b: Vec<f64>,
    m: DMatrix<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    start: Vec<f64>,
    form: CriterionForm,
    w: Vec<f64>,
) -> SignalProblem {
    let mm = m.clone();
    let model: Model = Box::new(move |x: &[f64]| {
        let a = DVector::from_column_slice(&b) + &mm * DVector::from_column_slice(x);
        (a.as_slice().to_vec(), mm.clone())
    });
    SignalProblem::new(lower, upper, start, form, w, model)
}

/// Σ (d_i (x_i − c_i))² on [0, 1]⁴ with c outside the box in three coordinates:
/// minimum at clamp(c) = (1, 0, 0.4, 1), value 0.25 + 0.36 + 16 = 16.61.
fn quadratic_with_active_bounds() -> SignalProblem {
    let c = [1.5, -0.3, 0.4, 2.0];
    let m = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 2.0, 3.0, 4.0]));
    let b: Vec<f64> = (0..4).map(|i| -m[(i, i)] * c[i]).collect();
    linear(
        b,
        m,
        vec![0.0; 4],
        vec![1.0; 4],
        vec![0.5; 4],
        CriterionForm::MeanSquare { duration: 1.0 },
        vec![1.0; 4],
    )
}

/// Bounded least squares: 8 samples, 3 variables, trapezoid weights, two bounds active.
fn bounded_lsq() -> SignalProblem {
    let t: Vec<f64> = (0..8).map(|k| k as f64 * 0.25).collect();
    let m = DMatrix::from_fn(8, 3, |r, c| {
        ((r + 1) as f64 * (c + 1) as f64 * 0.7).sin() + if r == c { 1.0 } else { 0.0 }
    });
    let b: Vec<f64> = (0..8).map(|r| 3.0 * (r as f64 * 0.9).cos() - 1.0).collect();
    linear(
        b,
        m,
        vec![0.0, -1.0, -1.0],
        vec![1.0, 1.0, 0.3],
        vec![0.5, 0.0, 0.0],
        CriterionForm::MeanSquare { duration: 1.75 },
        trapezoid_weights(&t),
    )
}

/// The bounded LSQ minimum by enumerating every active set (each variable at lo, hi or free).
fn lsq_by_active_sets(p: &SignalProblem) -> (Vec<f64>, f64) {
    let n = p.lower.len();
    let (b, m) = (p.model)(&vec![0.0; n]);
    let mut best = (Vec::new(), f64::INFINITY);
    for code in 0..3usize.pow(n as u32) {
        let state: Vec<usize> = (0..n).map(|j| code / 3usize.pow(j as u32) % 3).collect();
        let mut x = vec![0.0; n];
        let free: Vec<usize> = (0..n).filter(|&j| state[j] == 2).collect();
        for j in 0..n {
            x[j] = match state[j] {
                0 => p.lower[j],
                1 => p.upper[j],
                _ => 0.0,
            };
        }
        if !free.is_empty() {
            let w = DMatrix::from_diagonal(&DVector::from_vec(p.weights.clone()));
            let r0 = DVector::from_vec(b.clone()) + &m * DVector::from_vec(x.clone());
            let mf = m.select_columns(&free);
            let lhs = mf.transpose() * &w * &mf;
            let rhs = -(mf.transpose() * &w * r0);
            let sol = lhs.lu().solve(&rhs).unwrap();
            for (k, &j) in free.iter().enumerate() {
                x[j] = sol[k];
            }
        }
        if (0..n).all(|j| p.lower[j] - 1e-12 <= x[j] && x[j] <= p.upper[j] + 1e-12) {
            let f = p.criterion(&(p.model)(&x).0);
            if f < best.1 {
                best = (x, f);
            }
        }
    }
    best
}

/// A 301-sample signal on [0, 3] s, linear in 2 variables, bounds [-1, 2]².
fn linear_signal(form: CriterionForm) -> SignalProblem {
    let t: Vec<f64> = (0..301).map(|k| k as f64 * 0.01).collect();
    let b: Vec<f64> = t
        .iter()
        .map(|t| 6.0 * (2.1 * t).sin() + 2.0 * (7.3 * t).sin() + 1.5 * (4.4 * t).sin() + 1.0)
        .collect();
    let m = DMatrix::from_fn(301, 2, |r, c| {
        if c == 0 {
            -4.0 * (2.1 * t[r]).sin()
        } else {
            -(7.3 * t[r]).sin() - 0.5
        }
    });
    linear(
        b,
        m,
        vec![-1.0; 2],
        vec![2.0; 2],
        vec![0.0; 2],
        form,
        trapezoid_weights(&t),
    )
}

/// Minimum of `p` (2 variables) on a 301² grid, refined by a 201² grid around the best cell.
fn grid_minimum(p: &SignalProblem) -> (Vec<f64>, f64) {
    let mut best = (vec![0.0, 0.0], f64::INFINITY);
    let (mut lo, mut hi) = (p.lower.clone(), p.upper.clone());
    for cells in [300usize, 200] {
        let h: Vec<f64> = (0..2).map(|j| (hi[j] - lo[j]) / cells as f64).collect();
        for i in 0..=cells {
            for k in 0..=cells {
                let x = vec![lo[0] + i as f64 * h[0], lo[1] + k as f64 * h[1]];
                let f = p.criterion(&(p.model)(&x).0);
                if f < best.1 {
                    best = (x, f);
                }
            }
        }
        lo = (0..2).map(|j| (best.0[j] - h[j]).max(p.lower[j])).collect();
        hi = (0..2).map(|j| (best.0[j] + h[j]).min(p.upper[j])).collect();
    }
    best
}

/// Counts observer calls.
#[derive(Default)]
struct Counter {
    evaluations: usize,
    finished: usize,
}

impl Observer for Counter {
    fn on_evaluation(&mut self, e: &Evaluation<'_>) {
        self.evaluations += usize::from(e.history.is_some());
    }
    fn on_finish(&mut self, _record: &RunRecord) {
        self.finished += 1;
    }
}

/// Runs `method` and checks the invariants every record must satisfy.
fn run(method: &dyn Optimiser, p: &SignalProblem, budget: Budget) -> RunRecord {
    let mut counter = Counter::default();
    let r = Executor::new(budget)
        .run(method, p, &mut [&mut counter])
        .unwrap();
    assert_eq!(
        counter.evaluations,
        r.history.len(),
        "{}: one history point per call",
        r.optimiser
    );
    assert_eq!(counter.finished, 1);
    assert!(
        (0..p.lower.len()).all(|j| p.lower[j] <= r.x_best[j] && r.x_best[j] <= p.upper[j]),
        "{}: x_best {:?} outside bounds",
        r.optimiser,
        r.x_best
    );
    assert!(
        (r.criterion_best - p.criterion(&(p.model)(&r.x_best).0)).abs()
            <= 1e-12 * (1.0 + r.criterion_best.abs())
    );
    for w in r.history.windows(2) {
        assert!(
            w[1].best_criterion <= w[0].best_criterion,
            "{}: best criterion rose",
            r.optimiser
        );
        assert!(
            w[1].simulation_equivalents >= w[0].simulation_equivalents
                && w[1].cpu_seconds >= w[0].cpu_seconds
        );
    }
    let last = r.history.last().unwrap();
    assert_eq!(last.best_criterion, r.criterion_best);
    assert!(
        (last.simulation_equivalents - r.evaluations).abs() < 1e-9,
        "Ω_ref calls are not counted"
    );
    assert!(r.cpu_seconds >= last.cpu_seconds);
    eprintln!(
        "{:<12} f = {:.6e} (start {:.4e}) evals = {:>6} iters = {:>5} ({})",
        r.optimiser,
        r.criterion_best,
        r.criterion_start,
        r.evaluations,
        r.iterations,
        r.termination
    );
    r
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn rosenbrock_matches_argmin_testfunctions() {
    for n in [2, 10] {
        let p = rosenbrock(n);
        for x in [
            p.start(),
            vec![0.3; n],
            (0..n).map(|i| 0.1 * i as f64 - 0.4).collect(),
        ] {
            let f = p.value(&x).unwrap();
            let reference = argmin_testfunctions::rosenbrock(&x);
            assert!(
                (f - reference).abs() < 1e-12 * (1.0 + reference),
                "n={n}: {f} vs {reference}"
            );
            let g = criterion_gradient(&p.form(), &p.linearise(&x).unwrap());
            let dg = argmin_testfunctions::rosenbrock_derivative(&x);
            assert!(dist(&g, &dg) < 1e-10 * (1.0 + dg.iter().fold(0.0_f64, |m, v| m.max(v.abs()))));
        }
    }
}

#[test]
fn rosenbrock_2d_every_method_reaches_the_minimum() {
    let p = rosenbrock(2);
    let one = [1.0, 1.0];
    let hj = run(&HookeJeeves::default(), &p, Budget::simulations(5000.0));
    assert!(hj.criterion_best < 1e-3 && dist(&hj.x_best, &one) < 0.05 && hj.evaluations < 2000.0);
    let nm = run(
        &NelderMead::default()
            .with_relative_sd_tolerance(1e-14)
            .unwrap(),
        &p,
        Budget::simulations(2000.0),
    );
    assert!(nm.criterion_best < 1e-9 && dist(&nm.x_best, &one) < 1e-4 && nm.evaluations < 500.0);
    let lb = run(&Lbfgs::default(), &p, Budget::simulations(2000.0));
    assert!(lb.criterion_best < 1e-12 && dist(&lb.x_best, &one) < 1e-6 && lb.evaluations < 300.0);
    let scp = run(&Scp::default(), &p, Budget::simulations(2000.0));
    assert!(
        scp.criterion_best < 1e-14 && dist(&scp.x_best, &one) < 1e-7 && scp.evaluations < 300.0
    );
    assert!(
        matches!(scp.termination, Termination::Converged(_)),
        "{}",
        scp.termination
    );
}

#[test]
fn rosenbrock_10d_gradient_methods_and_pattern_search() {
    let p = rosenbrock(10);
    let one = [1.0; 10];
    let lb = run(&Lbfgs::default(), &p, Budget::simulations(20000.0));
    assert!(lb.criterion_best < 1e-10 && dist(&lb.x_best, &one) < 1e-5 && lb.evaluations < 3000.0);
    let scp = run(&Scp::default(), &p, Budget::simulations(20000.0));
    assert!(
        scp.criterion_best < 1e-12 && dist(&scp.x_best, &one) < 1e-6 && scp.evaluations < 3000.0
    );
    let hj = run(&HookeJeeves::default(), &p, Budget::simulations(100000.0));
    assert!(hj.criterion_best < 0.05 && hj.criterion_best < 1e-3 * hj.criterion_start);
}

#[test]
fn quadratic_with_active_bounds_reaches_the_clamped_minimum() {
    let p = quadratic_with_active_bounds();
    let (x_star, f_star) = (vec![1.0, 0.0, 0.4, 1.0], 16.61);
    // (x tolerance, relative f tolerance, most simulation-equivalents)
    let tol = [
        (2e-3, 1e-3, 200.0),
        (1e-3, 1e-6, 3000.0),
        (1e-6, 1e-10, 200.0),
        (1e-9, 1e-10, 50.0),
    ];
    let methods: [&dyn Optimiser; 4] = [
        &HookeJeeves::default(),
        &NelderMead::default(),
        &Lbfgs::default(),
        &Scp::default(),
    ];
    for (m, (tx, tf, evals)) in methods.into_iter().zip(tol) {
        let r = run(m, &p, Budget::simulations(5000.0));
        assert!(
            r.evaluations < evals,
            "{}: {} evaluations",
            r.optimiser,
            r.evaluations
        );
        assert!(
            dist(&r.x_best, &x_star) < tx,
            "{}: {:?}",
            r.optimiser,
            r.x_best
        );
        assert!(
            (r.criterion_best - f_star).abs() < tf * f_star,
            "{}: {}",
            r.optimiser,
            r.criterion_best
        );
    }
}

#[test]
fn scp_solves_bounded_least_squares_in_one_accepted_step() {
    let p = bounded_lsq();
    let (x_star, f_star) = lsq_by_active_sets(&p);
    let active = (0..3)
        .filter(|&j| x_star[j] == p.lower[j] || x_star[j] == p.upper[j])
        .count();
    assert!(
        (1..3).contains(&active),
        "test problem should have active and free bounds: {x_star:?}"
    );
    let scp = Scp::default().with_initial_radius(1.0).unwrap();
    let r = run(&scp, &p, Budget::unlimited());
    // history: [linearise at start, value at the first trial, ...]: the first trial is x*.
    assert!(
        (r.history[1].best_criterion - f_star).abs() < 1e-9 * f_star,
        "{} vs {f_star}",
        r.history[1].best_criterion
    );
    assert!(
        dist(&r.x_best, &x_star) < 1e-7,
        "{:?} vs {x_star:?}",
        r.x_best
    );
    assert!(matches!(r.termination, Termination::Converged(_)));
    assert!(
        r.iterations <= 2,
        "one accepted step, then convergence: {} iterations",
        r.iterations
    );
}

#[test]
fn scp_omega2_agrees_with_a_fine_grid() {
    let p = linear_signal(CriterionForm::Omega2 {
        c: 1.0,
        duration: 3.0,
    });
    let (x_grid, f_grid) = grid_minimum(&p);
    let r = run(&Scp::default(), &p, Budget::simulations(500.0));
    assert!(
        r.criterion_best <= f_grid * (1.0 + 1e-9),
        "{} vs grid {f_grid}",
        r.criterion_best
    );
    assert!(r.criterion_best >= f_grid * (1.0 - 1e-4));
    assert!(
        dist(&r.x_best, &x_grid) < 2e-3,
        "{:?} vs {x_grid:?}",
        r.x_best
    );
    let lb = run(&Lbfgs::default(), &p, Budget::simulations(500.0));
    assert!((lb.criterion_best - r.criterion_best).abs() < 1e-6 * r.criterion_best);
}

#[test]
fn scp_omega1_and_omega_ref_improve_towards_the_grid_minimum() {
    for form in [
        CriterionForm::Omega1 { c: 1.0 },
        CriterionForm::OmegaRef { duration: 3.0 },
    ] {
        let p = linear_signal(form);
        let (_, f_grid) = grid_minimum(&p);
        let r = run(&Scp::default(), &p, Budget::simulations(500.0));
        eprintln!("{form:?}: grid {f_grid}");
        assert!(r.criterion_best < r.criterion_start);
        assert!(
            r.criterion_best <= f_grid * 1.005,
            "{form:?}: {} vs grid {f_grid}",
            r.criterion_best
        );
    }
}

#[test]
fn budget_is_respected_by_every_method() {
    let p = rosenbrock(10);
    let methods: [&dyn Optimiser; 4] = [
        &HookeJeeves::default(),
        &NelderMead::default(),
        &Lbfgs::default(),
        &Scp::default(),
    ];
    for m in methods {
        let r = run(m, &p, Budget::simulations(60.0));
        assert_eq!(
            r.termination,
            Termination::SimulationBudgetSpent,
            "{}",
            r.optimiser
        );
        assert!(
            r.evaluations >= 60.0 && r.evaluations < 60.0 + 11.0,
            "{}: {}",
            r.optimiser,
            r.evaluations
        );
    }
}

#[test]
fn cpu_budget_stops_the_run() {
    let mut p = rosenbrock(10);
    p.spin = 200_000;
    let budget = Budget {
        max_simulation_equivalents: None,
        max_cpu_seconds: Some(0.05),
    };
    let r = run(&HookeJeeves::default(), &p, budget);
    assert_eq!(r.termination, Termination::CpuBudgetSpent);
    eprintln!(
        "run cpu {} objective cpu {}",
        r.cpu_seconds,
        p.cost().cpu_seconds
    );
    assert!(r.cpu_seconds >= 0.05 && r.cpu_seconds >= p.cost().cpu_seconds * 0.9);
}

#[test]
fn interrupt_flag_ends_the_run_after_the_start() {
    let p = rosenbrock(2);
    let flag = Arc::new(AtomicBool::new(true));
    let r = Executor::new(Budget::unlimited())
        .with_interrupt(flag)
        .run(&HookeJeeves::default(), &p, &mut [])
        .unwrap();
    assert_eq!(r.termination, Termination::Interrupted);
    assert_eq!(r.evaluations, 1.0);
    assert_eq!(r.x_best, p.start());
    assert_eq!(r.delta_percent, 0.0);
}

#[test]
fn bad_settings_budgets_and_problems_are_refused_with_names() {
    let e = Scp::default()
        .with_radius_limits(0.5, 0.2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("SCP") && e.contains("initial_radius"), "{e}");
    let e = Lbfgs::default()
        .with_line_search(0.5, 0.1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("L-BFGS") && e.contains("c2") && e.contains("0.1"),
        "{e}"
    );
    let e = Lbfgs::default().with_memory(0).unwrap_err().to_string();
    assert!(e.contains("memory"), "{e}");
    let p = rosenbrock(2);
    let e = HookeJeeves::default()
        .run(&p, &Budget::simulations(-1.0), &mut [])
        .unwrap_err();
    assert!(
        matches!(
            e,
            OptimiseError::InvalidBudget {
                field: "max_simulation_equivalents",
                ..
            }
        ),
        "{e}"
    );
    let mut outside = rosenbrock(2);
    outside.start = vec![3.0, 0.0];
    let e = NelderMead::default()
        .run(&outside, &Budget::unlimited(), &mut [])
        .unwrap_err()
        .to_string();
    assert!(e.contains("x1") && e.contains('3'), "{e}");
    assert!(Executor::new(Budget::unlimited())
        .with_max_iterations(0)
        .is_err());
}

#[test]
fn iteration_limit_log_and_record_round_trip() {
    let p = rosenbrock(2);
    let mut log = LogObserver::new(Vec::new(), 5);
    let exec = Executor::new(Budget::unlimited())
        .with_max_iterations(4)
        .unwrap();
    let r = exec
        .run(&NelderMead::default(), &p, &mut [&mut log])
        .unwrap();
    assert_eq!(r.termination, Termination::MaxIterations);
    assert_eq!(r.iterations, 4);
    let text = String::from_utf8(log.into_inner()).unwrap();
    assert_eq!(text.lines().count(), 2 + r.history.len() / 5, "{text}");
    assert!(text.contains("iteration limit reached"));
    let json = serde_json::to_string(&r).unwrap();
    let back: RunRecord = serde_json::from_str(&json).unwrap();
    assert_eq!(back, r);
    assert!((r.omega_ref_before - p.omega_ref(&p.start()).unwrap()).abs() < 1e-12);
}

#[test]
fn failed_simulations_are_rejected_points_for_pattern_search() {
    let mut p = quadratic_with_active_bounds();
    p.fails = |x| x[0] > 0.75;
    let r = run(&HookeJeeves::default(), &p, Budget::simulations(3000.0));
    assert_eq!(r.termination, Termination::StepTolerance);
    assert!(r.x_best[0] <= 0.75 && r.x_best[0] > 0.74, "{:?}", r.x_best);
    assert!(
        dist(&r.x_best[1..], &[0.0, 0.4, 1.0]) < 2e-3,
        "{:?}",
        r.x_best
    );
}

/// Ω2 at a realistic size (3001 samples, 30 variables, one SOC per sample): SCP and L-BFGS
/// agree (Ω2 of an affine signal is convex, so both must find its minimum).
#[test]
fn scp_omega2_at_realistic_size_agrees_with_lbfgs() {
    let n = 30;
    let t: Vec<f64> = (0..3001).map(|k| k as f64 * 0.001).collect();
    let b: Vec<f64> = t
        .iter()
        .map(|t| 8.0 * (9.0 * t).sin() * (-t).exp() + 2.0 * (31.0 * t).sin())
        .collect();
    let m = DMatrix::from_fn(3001, n, |r, c| {
        let d = (t[r] - 0.1 * (c + 1) as f64) / 0.15;
        (-d * d).exp() * (5.0 + c as f64) * (9.0 * t[r]).sin() * 0.3
    });
    let form = CriterionForm::Omega2 {
        c: 1.0,
        duration: 3.0,
    };
    let (lo, hi, x0) = (vec![-1.0; n], vec![1.0; n], vec![0.0; n]);
    let p = linear(b, m, lo, hi, x0, form, trapezoid_weights(&t));
    let scp = run(&Scp::default(), &p, Budget::simulations(2000.0));
    let lb = run(&Lbfgs::default(), &p, Budget::simulations(20000.0));
    assert!((scp.criterion_best - lb.criterion_best).abs() < 1e-7 * lb.criterion_best);
    assert!(scp.criterion_best < 0.7 * scp.criterion_start && scp.evaluations < 300.0);
}

/// Every event of a run, as an observer sees it.
#[derive(Default)]
struct EventLog {
    events: Vec<(
        Vec<f64>,
        Option<f64>,
        bool,
        bool,
        Option<(Vec<f64>, f64)>,
        Cost,
    )>,
}

impl Observer for EventLog {
    fn on_evaluation(&mut self, e: &Evaluation<'_>) {
        let best = e.best.map(|(x, f)| (x.to_vec(), f));
        self.events
            .push((e.x.to_vec(), e.value, e.feasible, e.improved, best, e.cost));
    }
}

#[test]
fn observers_see_x_the_best_point_and_the_cost_and_record_target_hits() {
    let p = quadratic_with_active_bounds();
    let mut log = EventLog::default();
    let f_start = p.value(&p.start()).unwrap();
    // Three targets: reached at the start, reached later, never reached.
    let mut targets = TargetObserver::new(&[f_start, 0.5 * f_start, -1.0]);
    let r = Executor::new(Budget::simulations(400.0))
        .run(&HookeJeeves::default(), &p, &mut [&mut log, &mut targets])
        .unwrap();
    // The best point in each event is the minimum over the feasible values seen so far.
    let mut best: Option<(Vec<f64>, f64)> = None;
    for (x, value, feasible, improved, seen, _) in &log.events {
        assert_eq!(
            *feasible,
            p.lower
                .iter()
                .zip(&p.upper)
                .zip(x)
                .all(|((l, u), v)| l <= v && v <= u)
        );
        let better = *feasible && value.is_some_and(|v| best.as_ref().is_none_or(|b| v < b.1));
        if better {
            best = Some((x.clone(), value.unwrap()));
        }
        assert_eq!(*improved, better);
        assert_eq!(seen, &best);
    }
    assert_eq!(best.unwrap(), (r.x_best.clone(), r.criterion_best));
    let costs: Vec<f64> = log
        .events
        .iter()
        .map(|e| e.5.simulation_equivalents)
        .collect();
    assert!(costs.windows(2).all(|w| w[1] >= w[0]));
    assert!((costs.last().unwrap() - r.evaluations).abs() < 1e-9);
    // Target hits agree with the history: the first point whose best reaches the target.
    let hits = targets.hits();
    assert_eq!(hits[0].unwrap().calls, 1);
    assert!(hits[2].is_none());
    let hit = hits[1].expect("half the start value is reached");
    let first = r
        .history
        .iter()
        .position(|h| h.best_criterion <= 0.5 * f_start)
        .unwrap();
    assert_eq!(
        hit.simulation_equivalents,
        r.history[first].simulation_equivalents
    );
    assert_eq!(hit.cpu_seconds, r.history[first].cpu_seconds);
    assert!(hit.value <= 0.5 * f_start && hit.calls == first + 1);
}
