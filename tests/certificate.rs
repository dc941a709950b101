//! The certificate of docs/design.md#11-certified-optima-and-the-benchmark-protocol on problems
//! whose signal is linear in x, where the optimum is found by SCP and checked against a grid: it
//! passes at the optimum and fails at the start, check by check.

use std::sync::Mutex;

use nalgebra::{DMatrix, DVector};
use seatopt::objective::criteria::{dominant_extrema, trapezoid_weights};
use seatopt::objective::{
    Cost, CriterionForm, Linearisation, Objective, ObjectiveError, PenaltySettings, SampledSignal,
};
use seatopt::optimise::certificate::{certify, CertificateSettings};
use seatopt::optimise::{Budget, Optimiser, Scp};

/// a(x) = b + M x on [−1, 2]², 301 samples over 3 s, n_e = 3.
struct LinearSignal {
    b: Vec<f64>,
    m: DMatrix<f64>,
    weights: Vec<f64>,
    form: CriterionForm,
    bounds: (Vec<f64>, Vec<f64>),
    cost: Mutex<Cost>,
}

impl LinearSignal {
    fn new(form: CriterionForm) -> Self {
        let t: Vec<f64> = (0..301).map(|k| k as f64 * 0.01).collect();
        let b = t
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
        LinearSignal {
            b,
            m,
            weights: trapezoid_weights(&t),
            form,
            bounds: (vec![-1.0; 2], vec![2.0; 2]),
            cost: Mutex::default(),
        }
    }

    fn a(&self, x: &[f64]) -> Vec<f64> {
        *self.cost.lock().unwrap() = Cost {
            simulation_equivalents: self.cost().simulation_equivalents + 1.0,
            cpu_seconds: 0.0,
        };
        let y = DVector::from_column_slice(&self.b) + &self.m * DVector::from_column_slice(x);
        y.as_slice().to_vec()
    }
}

impl Objective for LinearSignal {
    fn dimension(&self) -> usize {
        2
    }
    fn lower_bounds(&self) -> &[f64] {
        &self.bounds.0
    }
    fn upper_bounds(&self) -> &[f64] {
        &self.bounds.1
    }
    fn start(&self) -> Vec<f64> {
        vec![0.0, 0.0]
    }
    fn form(&self) -> CriterionForm {
        self.form
    }
    fn signal(&self, x: &[f64]) -> Result<SampledSignal, ObjectiveError> {
        let values = self.a(x);
        let extrema = dominant_extrema(&values, 3);
        Ok(SampledSignal {
            values,
            weights: self.weights.clone(),
            extrema,
            duration: 3.0,
        })
    }
    fn penalty_settings(&self) -> PenaltySettings {
        PenaltySettings::from_reference(10.0)
    }
    fn linearise(&self, x: &[f64]) -> Result<Linearisation, ObjectiveError> {
        let signal = self.a(x);
        let extrema = dominant_extrema(&signal, 3);
        Ok(Linearisation {
            signal,
            jacobian: self.m.clone(),
            weights: self.weights.clone(),
            extrema,
        })
    }
    fn cost(&self) -> Cost {
        *self.cost.lock().unwrap()
    }
}

/// Minimum on a 301² grid of [−1, 2]², refined by a 201² grid around the best cell.
fn grid_minimum(p: &LinearSignal) -> f64 {
    let mut best = (vec![0.0, 0.0], f64::INFINITY);
    let (mut lo, mut hi) = p.bounds.clone();
    for cells in [300usize, 200] {
        let h: Vec<f64> = (0..2).map(|j| (hi[j] - lo[j]) / cells as f64).collect();
        for i in 0..=cells {
            for k in 0..=cells {
                let x = vec![lo[0] + i as f64 * h[0], lo[1] + k as f64 * h[1]];
                let f = p.value(&x).unwrap();
                if f < best.1 {
                    best = (x, f);
                }
            }
        }
        lo = (0..2)
            .map(|j| (best.0[j] - h[j]).max(p.bounds.0[j]))
            .collect();
        hi = (0..2)
            .map(|j| (best.0[j] + h[j]).min(p.bounds.1[j]))
            .collect();
    }
    best.1
}

#[test]
fn certificate_passes_at_the_optimum_and_fails_at_the_start() {
    let forms = [
        CriterionForm::Omega2 {
            c: 1.0,
            duration: 3.0,
        },
        CriterionForm::Omega1 { c: 1.0 },
        CriterionForm::OmegaRef { duration: 3.0 },
    ];
    let settings = CertificateSettings::default();
    for form in forms {
        let p = LinearSignal::new(form);
        let f_grid = grid_minimum(&p);
        let r = Scp::default()
            .run(&p, &Budget::simulations(500.0), &mut [])
            .unwrap();
        assert!(
            r.criterion_best <= f_grid * (1.0 + 1e-9),
            "{form:?}: SCP {} above the grid's {f_grid} ({})",
            r.criterion_best,
            r.termination
        );
        let f = r.criterion_best;
        let starts = [f, f * 1.001, f * 1.0049, f * 1.2];
        let c = certify(&p, &r.x_best, &starts, &settings).unwrap();
        assert!(c.passed, "{form:?}: {c:?}");
        assert_eq!(c.f, f);
        assert_eq!(c.starts.value, 3.0);
        assert_eq!(c.projected_gradient.is_some(), !form.uses_extrema());
        // Two starts within 0.5 %: the start check alone fails.
        let c = certify(&p, &r.x_best, &starts[1..], &settings).unwrap();
        assert!(!c.passed && !c.starts.passed && c.model_decrease.passed);
        // At the start point every local check fails.
        let c = certify(&p, &p.start(), &starts, &settings).unwrap();
        assert!(!c.coordinate_moves.passed, "{form:?}: {c:?}");
        assert!(!c.model_decrease.passed, "{form:?}: {c:?}");
        assert!(c.projected_gradient.is_none_or(|g| !g.passed));
        assert!(!c.passed);
    }
}
