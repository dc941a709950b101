//! The inner solver of the multi-fidelity method for the smooth criteria (Ω2, eq. 17, and the
//! mean square): a Gauss–Newton trust region on the cheap corrected model, each step a
//! 30-variable box QP solved by Clarabel (docs/design.md#12-multi-fidelity-optimisation).
//!
//! Ω2 = (C/t_e) S^{1/4} is a monotone function of S = Σ w_k a_k⁴, so S is minimised: with the
//! linearised signal a + J_u Δ its second-order model is
//! S + (J_uᵀ 4 w a³)ᵀ Δ + ½ Δᵀ J_uᵀ diag(12 w a²) J_u Δ, convex, with the exact first and
//! second derivatives of S in a (the signal's own curvature left out). The mean square is
//! quadratic in a, so its model is exact in the signal. This replaces SCP's 3001-cone program
//! per step by a dense n × n QP, which is what makes many cheap inner steps affordable.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus};
use nalgebra::{DMatrix, DVector};

use crate::objective::{CriterionForm, Linearisation, Objective, ObjectiveError};

/// Limits of one inner run.
#[derive(Clone, Copy, Debug)]
pub(crate) struct InnerLimits {
    /// Most Gauss–Newton steps (accepted or not).
    pub iterations: usize,
    /// Stop when the radius (scaled to the problem's own box) falls below this.
    pub min_radius: f64,
}

/// S and its signal weights: (S, ∂S/∂a_k, ∂²S/∂a_k²) for `form`; `None` for non-smooth forms.
fn smooth_terms(form: &CriterionForm, a: &[f64], w: &[f64]) -> Option<(f64, Vec<f64>, Vec<f64>)> {
    match *form {
        CriterionForm::Omega2 { .. } => {
            let s = a.iter().zip(w).map(|(a, w)| w * a.powi(4)).sum();
            let g = a.iter().zip(w).map(|(a, w)| 4.0 * w * a.powi(3)).collect();
            let h = a.iter().zip(w).map(|(a, w)| 12.0 * w * a * a).collect();
            Some((s, g, h))
        }
        CriterionForm::MeanSquare { duration } => {
            let s = a.iter().zip(w).map(|(a, w)| w * a * a).sum::<f64>() / duration;
            let g = a
                .iter()
                .zip(w)
                .map(|(a, w)| 2.0 * w * a / duration)
                .collect();
            let h = w.iter().map(|w| 2.0 * w / duration).collect();
            Some((s, g, h))
        }
        _ => None,
    }
}

/// Whether the inner Gauss–Newton solver handles `form`.
pub(crate) fn handles(form: &CriterionForm) -> bool {
    smooth_terms(form, &[1.0], &[1.0]).is_some()
}

/// The quadratic model of S in the scaled step Δ at `lin`, divided by S: (H, g, S).
fn quadratic_model(
    form: &CriterionForm,
    lin: &Linearisation,
    widths: &[f64],
) -> (DMatrix<f64>, Vec<f64>, f64) {
    let (s, gs, hs) = smooth_terms(form, &lin.signal, &lin.weights).expect("a smooth form");
    let scale = 1.0 / s.max(f64::MIN_POSITIVE);
    let mut ju = lin.jacobian.clone();
    for (j, mut col) in ju.column_iter_mut().enumerate() {
        col *= widths[j];
    }
    let weighted = DMatrix::from_fn(ju.nrows(), ju.ncols(), |r, c| ju[(r, c)] * hs[r] * scale);
    let h = ju.transpose() * weighted;
    let g = ju.transpose() * DVector::from_iterator(gs.len(), gs.iter().map(|v| v * scale));
    (h, g.iter().copied().collect(), s)
}

/// Minimises ½ΔᵀHΔ + gᵀΔ over lower ≤ Δ ≤ upper with Clarabel.
fn box_qp(h: &DMatrix<f64>, g: &[f64], lower: &[f64], upper: &[f64]) -> Result<Vec<f64>, String> {
    let n = g.len();
    let (mut r, mut c, mut v) = (Vec::new(), Vec::new(), Vec::new());
    for col in 0..n {
        for row in 0..=col {
            r.push(row);
            c.push(col);
            v.push(h[(row, col)]);
        }
    }
    let p = CscMatrix::new_from_triplets(n, n, r, c, v);
    let rows: Vec<usize> = (0..2 * n).collect();
    let cols: Vec<usize> = (0..2 * n).map(|k| k / 2).collect();
    let vals: Vec<f64> = (0..2 * n)
        .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let a = CscMatrix::new_from_triplets(2 * n, n, rows, cols, vals);
    let b: Vec<f64> = (0..2 * n)
        .map(|k| {
            if k % 2 == 0 {
                upper[k / 2]
            } else {
                -lower[k / 2]
            }
        })
        .collect();
    let cones = [SupportedConeT::NonnegativeConeT(2 * n)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| format!("Clarabel settings: {e}"))?;
    let mut solver = DefaultSolver::new(&p, g, &a, &b, &cones, settings)
        .map_err(|e| format!("Clarabel setup: {e}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok((0..n)
            .map(|j| solver.solution.x[j].clamp(lower[j], upper[j]))
            .collect()),
        other => Err(format!("Clarabel status {other:?}")),
    }
}

/// The Gauss–Newton trust region on `model` from its start point within its own box, radius
/// in units of `widths` (the outer box): (best point, its criterion).
pub(crate) fn minimise(
    model: &dyn Objective,
    widths: &[f64],
    limits: InnerLimits,
) -> Result<(Vec<f64>, f64), ObjectiveError> {
    let form = model.form();
    let (lo, hi) = (model.lower_bounds().to_vec(), model.upper_bounds().to_vec());
    let mut x = model.start();
    let mut lin = model.linearise(&x)?;
    let mut radius = 1.0;
    for _ in 0..limits.iterations {
        let (h, g, s) = quadratic_model(&form, &lin, widths);
        let lower: Vec<f64> = (0..x.len())
            .map(|j| ((lo[j] - x[j]) / widths[j]).max(-radius))
            .collect();
        let upper: Vec<f64> = (0..x.len())
            .map(|j| ((hi[j] - x[j]) / widths[j]).min(radius))
            .collect();
        let delta = box_qp(&h, &g, &lower, &upper).map_err(ObjectiveError::Invalid)?;
        let d = DVector::from_column_slice(&delta);
        let predicted = -(DVector::from_column_slice(&g).dot(&d) + 0.5 * d.dot(&(&h * &d)));
        if predicted <= 1e-12 {
            break;
        }
        let trial: Vec<f64> = (0..x.len())
            .map(|j| (x[j] + delta[j] * widths[j]).clamp(lo[j], hi[j]))
            .collect();
        let a = model.signal(&trial)?;
        let s_trial = smooth_terms(&form, &a.values, &lin.weights).map_or(f64::INFINITY, |t| t.0);
        let rho = (1.0 - s_trial / s) / predicted;
        if rho > 0.1 {
            x = trial;
            lin = model.linearise(&x)?;
        }
        let hit = delta.iter().any(|v| v.abs() >= radius * (1.0 - 1e-6));
        if rho < 0.25 {
            radius *= 0.5;
        } else if rho > 0.75 && hit {
            radius = (radius * 2.0).min(1.0);
        }
        if radius < limits.min_radius {
            break;
        }
    }
    let value = form.evaluate(&lin.signal, &lin.weights, &lin.extrema);
    Ok((x, value))
}
