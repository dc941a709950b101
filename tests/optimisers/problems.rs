//! The test problems of the optimisers (docs/design.md#9-optimisers): a box problem whose criterion
//! is a CriterionForm of a signal a(x) with a known Jacobian, its instances, independent solutions
//! (active sets, grids), and the harness that checks every run record.

pub use std::sync::atomic::AtomicBool;
pub use std::sync::{Arc, Mutex};

pub use cpu_time::ThreadTime;
pub use nalgebra::{DMatrix, DVector};
pub use seatopt::error::SimulationError;
pub use seatopt::objective::criteria::{dominant_extrema, trapezoid_weights};
pub use seatopt::objective::{
    Cost, CriterionForm, Linearisation, Objective, ObjectiveError, PenaltySettings, SampledSignal,
};
pub use seatopt::optimise::gradient::criterion_gradient;
pub use seatopt::optimise::{
    Budget, Evaluation, Executor, HookeJeeves, Lbfgs, LogObserver, NelderMead, Observer,
    OptimiseError, Optimiser, RunRecord, Scp, TargetObserver, Termination,
};

pub type Model = Box<dyn Fn(&[f64]) -> (Vec<f64>, DMatrix<f64>) + Sync>;

/// A box problem whose criterion is a `CriterionForm` of a signal a(x) with Jacobian J(x).
/// value/penalised/signal cost 1 simulation-equivalent, linearise 1 + n, Ω_ref 1.
pub struct SignalProblem {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub start: Vec<f64>,
    pub form: CriterionForm,
    pub weights: Vec<f64>,
    pub n_e: usize,
    pub model: Model,
    pub c1: f64,
    pub spin: u32,
    pub fails: fn(&[f64]) -> bool,
    pub cost: Mutex<Cost>,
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

    pub fn criterion(&self, a: &[f64]) -> f64 {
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
pub fn rosenbrock(n: usize) -> SignalProblem {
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
pub fn linear(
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
pub fn quadratic_with_active_bounds() -> SignalProblem {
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
pub fn bounded_lsq() -> SignalProblem {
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
pub fn lsq_by_active_sets(p: &SignalProblem) -> (Vec<f64>, f64) {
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
pub fn linear_signal(form: CriterionForm) -> SignalProblem {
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
pub fn grid_minimum(p: &SignalProblem) -> (Vec<f64>, f64) {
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
pub struct Counter {
    pub evaluations: usize,
    pub finished: usize,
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
pub fn run(method: &dyn Optimiser, p: &SignalProblem, budget: Budget) -> RunRecord {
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

pub fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
