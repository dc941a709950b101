//! The convex subproblem of sequential convex programming (docs/design.md#9-optimisers), solved by
//! Clarabel: minimise the criterion's exact convex form of the linearised signal y = a + J_u Δ over
//! the scaled step Δ, subject to per-variable bounds (box ∩ ℓ∞ trust region).
//!
//! - mean square: a QP condensed to the n step variables;
//! - Ω1 and Ω_ref: the sum of the k largest lobe peaks (squared for Ω1) over every sample
//!   of each lobe, in exact LP/SOC form (see `peak_model`), plus Ω_ref's mean-square QP;
//! - Ω2: minimise Σ w_k v_k² with v_k ≥ y_k², each written as the standard second-order cone
//!   ‖(v_k − c, 2√c y_k)‖ ≤ v_k + c (any c > 0). At the optimum v_k = y_k², so Σ w v² =
//!   Σ w y⁴, and Ω2 is a monotone function of it: same minimiser. (Chosen over power cones:
//!   one cone type, a quadratic objective, Clarabel's best-tested path; an epigraph form,
//!   min t with one (m+1)-cone over √w v, took about twice Clarabel's iterations.)
//!
//! Scaling: Δ is in scaled units ([0, 1] per variable); quadratic objectives are divided by
//! Ω(x_k); for Ω2 the signal is divided by max|a|, the weights normalised so the objective
//! is 1 at Δ = 0, and c is the typical size of y², so the Ω2 program is well scaled by
//! construction: Clarabel runs it without equilibration and iterative refinement (measured
//! on the fire-truck subproblems, 3001 samples × 30 variables: 15 IPM iterations instead of
//! 18, each about a third cheaper), falling back to its full defaults on any status other
//! than `Solved`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::DMatrix;

use super::conic_criteria;
use super::peak_model::{self, Peaks};
use crate::objective::CriterionForm;

/// The data of one subproblem.
pub(crate) struct Subproblem<'d> {
    /// Criterion structure.
    pub form: CriterionForm,
    /// Signal a at x_k.
    pub signal: &'d [f64],
    /// Jacobian in scaled variables, J·diag(hi − lo).
    pub jacobian: &'d DMatrix<f64>,
    /// Quadrature weights.
    pub weights: &'d [f64],
    /// Lobes of the signal and the number of largest peaks that count (Ω1, Ω_ref).
    pub peaks: Peaks<'d>,
    /// Lower bounds on Δ.
    pub lower: &'d [f64],
    /// Upper bounds on Δ.
    pub upper: &'d [f64],
    /// Ω(x_k), for scaling the objective (kept away from 0 by the caller).
    pub value: f64,
}

/// Clarabel's limits for one subproblem.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ClarabelLimits {
    /// Iteration limit.
    pub max_iter: u32,
    /// Absolute and relative gap and feasibility tolerance.
    pub tolerance: f64,
}

/// A solved subproblem.
pub(crate) struct Step {
    /// The step Δ, clipped to its bounds.
    pub delta: Vec<f64>,
    /// Convex model value Ω(a + J_u Δ) with the lobes of a.
    pub model: f64,
    /// Clarabel's status when not fully `Solved`.
    pub note: Option<String>,
}

/// Problem data in Clarabel's form: ½ xᵀPx + qᵀx, Ax + s = b, s ∈ cones.
#[derive(Default)]
pub(crate) struct Conic {
    p: (Vec<usize>, Vec<usize>, Vec<f64>),
    /// Linear objective, one entry per variable.
    pub q: Vec<f64>,
    a: (Vec<usize>, Vec<usize>, Vec<f64>),
    b: Vec<f64>,
    /// Cones of the rows, in row order.
    pub cones: Vec<SupportedConeT<f64>>,
}

impl Conic {
    /// A row `entries`·x + s = `rhs` (its cone is added separately).
    pub fn row(&mut self, entries: impl IntoIterator<Item = (usize, f64)>, rhs: f64) {
        let r = self.b.len();
        for (c, v) in entries {
            self.a.0.push(r);
            self.a.1.push(c);
            self.a.2.push(v);
        }
        self.b.push(rhs);
    }

    /// P entry (r, c) with r ≤ c (upper triangle).
    pub(crate) fn p_entry(&mut self, r: usize, c: usize, v: f64) {
        self.p.0.push(r);
        self.p.1.push(c);
        self.p.2.push(v);
    }

    /// Adds the dense quadratic ½ΔᵀHΔ + gᵀΔ on the first n variables.
    fn quadratic(&mut self, h: &DMatrix<f64>, g: &[f64]) {
        for c in 0..h.ncols() {
            for r in 0..=c {
                if h[(r, c)] != 0.0 {
                    self.p_entry(r, c, h[(r, c)]);
                }
            }
            self.q[c] += g[c];
        }
    }

    /// Solves with Clarabel; the first `n` primal values, or the failing status.
    ///
    /// With `lean`, Clarabel first runs without equilibration and iterative refinement
    /// (the Ω2 cone program is scaled by construction, see [`omega2_conic`]); any status other
    /// than `Solved` is then re-solved with Clarabel's full defaults, whose status decides.
    pub(crate) fn solve(
        self,
        n: usize,
        limits: ClarabelLimits,
        lean: bool,
    ) -> Result<(Vec<f64>, Option<String>), String> {
        let nvar = self.q.len();
        let p = CscMatrix::new_from_triplets(nvar, nvar, self.p.0, self.p.1, self.p.2);
        let a = CscMatrix::new_from_triplets(self.b.len(), nvar, self.a.0, self.a.1, self.a.2);
        let run = |lean: bool| -> Result<(SolverStatus, Vec<f64>), String> {
            let settings = DefaultSettingsBuilder::default()
                .verbose(false)
                .max_iter(limits.max_iter)
                .tol_gap_abs(limits.tolerance)
                .tol_gap_rel(limits.tolerance)
                .tol_feas(limits.tolerance)
                .equilibrate_enable(!lean)
                .iterative_refinement_enable(!lean)
                .build()
                .map_err(|e| format!("Clarabel settings: {e}"))?;
            let mut solver = DefaultSolver::new(&p, &self.q, &a, &self.b, &self.cones, settings)
                .map_err(|e| format!("Clarabel setup: {e}"))?;
            solver.solve();
            let sol = solver.solution;
            Ok((sol.status, sol.x))
        };
        let mut retried = None;
        let (mut status, mut x) = run(lean)?;
        if lean && status != SolverStatus::Solved {
            retried = Some(status);
            (status, x) = run(false)?;
        }
        let retry =
            retried.map(|s| format!("lean Clarabel run ended {s:?}, re-solved with defaults; "));
        match status {
            SolverStatus::Solved => Ok((x[..n].to_vec(), retry)),
            SolverStatus::AlmostSolved => Ok((
                x[..n].to_vec(),
                Some(format!(
                    "{}subproblem solved to reduced accuracy (Clarabel AlmostSolved)",
                    retry.unwrap_or_default()
                )),
            )),
            other => Err(format!(
                "{}Clarabel status {other:?}",
                retry.unwrap_or_default()
            )),
        }
    }
}

/// Solves `sp` with Clarabel within `limits`.
pub(crate) fn solve(sp: &Subproblem<'_>, limits: ClarabelLimits) -> Result<Step, String> {
    let n = sp.jacobian.ncols();
    let (conic, lean) = match sp.form {
        CriterionForm::Omega2 { .. } => (omega2_conic(sp), true),
        _ => (quadratic_conic(sp), false),
    };
    let (x, note) = conic.solve(n, limits, lean)?;
    if x.iter().any(|v| !v.is_finite()) {
        return Err("Clarabel returned a non-finite step".into());
    }
    let delta: Vec<f64> = (0..n)
        .map(|j| x[j].clamp(sp.lower[j], sp.upper[j]))
        .collect();
    let model = model_value(sp, &delta);
    Ok(Step { delta, model, note })
}

/// The convex model Ω(a + J_u Δ): for Ω1 and Ω_ref the extrema terms are the k largest
/// peaks of the lobes of a (each peak the largest |y| over its lobe's samples).
pub(crate) fn model_value(sp: &Subproblem<'_>, delta: &[f64]) -> f64 {
    let y = peak_model::linearised(sp.signal, sp.jacobian, delta);
    match sp.form {
        CriterionForm::Omega1 { c } => c * sp.peaks.top_sum(&y, |p| p * p),
        CriterionForm::OmegaRef { duration } => {
            crate::objective::criteria::mean_square(&y, sp.weights, duration)
                + sp.peaks.top_sum(&y, |p| p)
        }
        form => form.evaluate(&y, sp.weights, &[]),
    }
}

/// Bounds lower ≤ Δ ≤ upper as nonnegative rows.
fn bound_rows(c: &mut Conic, sp: &Subproblem<'_>) -> usize {
    for j in 0..sp.lower.len() {
        c.row([(j, 1.0)], sp.upper[j]);
        c.row([(j, -1.0)], -sp.lower[j]);
    }
    2 * sp.lower.len()
}

/// Mean square and Ω_ref's mean-square part as a QP in Δ, Ω1's and Ω_ref's peak terms
/// as the sum-of-largest program of `peak_model`; the objective is divided by Ω(x_k).
fn quadratic_conic(sp: &Subproblem<'_>) -> Conic {
    let (n, j) = (sp.jacobian.ncols(), sp.jacobian);
    let scale = 1.0 / sp.value.abs().max(f64::MIN_POSITIVE);
    let mut conic = Conic {
        q: vec![0.0; n],
        ..Conic::default()
    };
    let duration = match sp.form {
        CriterionForm::MeanSquare { duration } | CriterionForm::OmegaRef { duration } => {
            Some(duration)
        }
        _ => None,
    };
    if let Some(duration) = duration {
        let factor: Vec<f64> = sp.weights.iter().map(|w| 2.0 * w / duration).collect();
        let weighted = DMatrix::from_fn(j.nrows(), n, |r, c| j[(r, c)] * factor[r] * scale);
        let h = j.transpose() * &weighted;
        let g: Vec<f64> = (0..n)
            .map(|c| {
                weighted
                    .column(c)
                    .iter()
                    .zip(sp.signal)
                    .map(|(x, a)| x * a)
                    .sum()
            })
            .collect();
        conic.quadratic(&h, &g);
    }
    let mut nonneg = bound_rows(&mut conic, sp);
    let sigma = sp.signal.iter().fold(0.0_f64, |s, a| s.max(a.abs()));
    let sigma = if sigma > 0.0 { sigma } else { 1.0 };
    let cones = match sp.form {
        CriterionForm::Omega1 { c } => {
            let w = c * sigma * sigma * scale;
            peak_model::add_top_sum(
                &mut conic,
                &mut nonneg,
                &sp.peaks,
                (sp.signal, j, sigma),
                (sp.lower, sp.upper),
                true,
                w,
            )
        }
        CriterionForm::OmegaRef { .. } => peak_model::add_top_sum(
            &mut conic,
            &mut nonneg,
            &sp.peaks,
            (sp.signal, j, sigma),
            (sp.lower, sp.upper),
            false,
            sigma * scale,
        ),
        _ => Vec::new(),
    };
    conic.cones.push(SupportedConeT::NonnegativeConeT(nonneg));
    conic.cones.extend(cones);
    conic
}

/// Ω2 as Σ w̃ v² / S̃0 with v_k ≥ ỹ_k² (second-order cones), ỹ = (a + J_u Δ)/max|a|.
///
/// Each cone is (v_k + c, v_k − c, 2√c ỹ_k) ∈ SOC(3), i.e. 4c v_k ≥ 4c ỹ_k², with c = √S̃0,
/// the size of a typical ỹ² (S̃0 = Σ w̃ ỹ⁴ at Δ = 0), so the cone's entries are of one
/// magnitude. Structural zeros of J (a node does not act before t_{i−1}) are left out of A:
/// about half its entries, and half of Clarabel's factorisation work.
fn omega2_conic(sp: &Subproblem<'_>) -> Conic {
    let (n, m, j) = (sp.jacobian.ncols(), sp.signal.len(), sp.jacobian);
    let sigma = sp.signal.iter().fold(0.0_f64, |s, a| s.max(a.abs()));
    let sigma = if sigma > 0.0 { sigma } else { 1.0 };
    let s0 = conic_criteria::omega2_scale(sp.signal.iter().map(|a| a / sigma), sp.weights);
    let mut conic = Conic {
        q: vec![0.0; n + m],
        ..Conic::default()
    };
    let nonneg = bound_rows(&mut conic, sp);
    conic.cones.push(SupportedConeT::NonnegativeConeT(nonneg));
    // f·ỹ_k = f·(a_k + J_k Δ)/σ.
    let signal = |k: usize, f: f64| {
        let g = f / sigma;
        let entries = (0..n)
            .map(|col| (col, j[(k, col)] * g))
            .filter(|(_, v)| *v != 0.0)
            .collect();
        (entries, sp.signal[k] * g)
    };
    conic_criteria::omega2_cones(&mut conic, n, sp.weights, s0, &signal);
    conic
}

/// Minimum of the convex model of a two-variable subproblem over its box, by a grid of
/// n × n cells refined four times about the best point (a brute-force reference for tests).
#[cfg(test)]
pub(crate) fn grid_minimum(sp: &Subproblem<'_>, n: usize) -> f64 {
    let (mut lo, mut hi) = (sp.lower.to_vec(), sp.upper.to_vec());
    let mut best = (vec![0.0; 2], f64::INFINITY);
    for _ in 0..4 {
        let h: Vec<f64> = (0..2).map(|j| (hi[j] - lo[j]) / n as f64).collect();
        for i in 0..=n {
            for k in 0..=n {
                let d = vec![lo[0] + i as f64 * h[0], lo[1] + k as f64 * h[1]];
                let f = model_value(sp, &d);
                if f < best.1 {
                    best = (d, f);
                }
            }
        }
        lo = (0..2)
            .map(|j| (best.0[j] - 2.0 * h[j]).max(sp.lower[j]))
            .collect();
        hi = (0..2)
            .map(|j| (best.0[j] + 2.0 * h[j]).min(sp.upper[j]))
            .collect();
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minimum of the model over the bounds by a grid refined three times.
    fn grid(sp: &Subproblem<'_>) -> f64 {
        grid_minimum(sp, 200)
    }

    /// Each form's conic model is minimised exactly: Clarabel's step matches a grid search
    /// of the model of Ω(a + JΔ), and respects the bounds.
    #[test]
    fn every_form_matches_a_grid_of_its_model() {
        let m = 60;
        let signal: Vec<f64> = (0..m).map(|k| 5.0 * (k as f64 * 0.2).sin() + 1.0).collect();
        let jac = DMatrix::from_fn(m, 2, |r, c| {
            if c == 0 {
                -3.0 * (r as f64 * 0.2).sin()
            } else {
                (r as f64 * 0.05).cos()
            }
        });
        let weights = vec![0.05; m];
        let lobes = crate::objective::criteria::lobes(&signal);
        let (lower, upper) = (vec![-0.2, -1.0], vec![1.0, 0.5]);
        let forms = [
            CriterionForm::MeanSquare { duration: 3.0 },
            CriterionForm::Omega1 { c: 2.0 },
            CriterionForm::OmegaRef { duration: 3.0 },
            CriterionForm::Omega2 {
                c: 1.0,
                duration: 3.0,
            },
        ];
        for form in forms {
            let mut sp = Subproblem {
                form,
                signal: &signal,
                jacobian: &jac,
                weights: &weights,
                peaks: Peaks {
                    lobes: &lobes,
                    count: 3,
                },
                lower: &lower,
                upper: &upper,
                value: 1.0,
            };
            sp.value = model_value(&sp, &[0.0, 0.0]);
            let limits = ClarabelLimits {
                max_iter: 200,
                tolerance: 1e-10,
            };
            let step = solve(&sp, limits).unwrap();
            let g = grid(&sp);
            assert!(
                step.model <= g * (1.0 + 1e-7),
                "{form:?}: {} vs grid {g}",
                step.model
            );
            assert!(
                step.model >= g * (1.0 - 1e-4),
                "{form:?}: {} vs grid {g}",
                step.model
            );
            assert!((0..2).all(|j| lower[j] <= step.delta[j] && step.delta[j] <= upper[j]));
        }
    }

    /// The lean Clarabel run of the Ω2 program (no equilibration, no iterative refinement,
    /// structural zeros of J left out) finds the same step as Clarabel's full defaults on a
    /// staircase Jacobian like the seat's (column j acts from sample 20·j on).
    #[test]
    fn omega2_lean_run_matches_full_defaults() {
        let (m, n) = (200, 5);
        let signal: Vec<f64> = (0..m)
            .map(|k| 3.0 * (k as f64 * 0.1).sin() * (-(k as f64) / 150.0).exp())
            .collect();
        let jac = DMatrix::from_fn(m, n, |r, c| {
            if r < 20 * c {
                0.0
            } else {
                ((r - 20 * c) as f64 * 0.1 + c as f64).cos() * 0.8
            }
        });
        let weights = vec![0.01; m];
        let (lower, upper) = (vec![-0.5; n], vec![0.5; n]);
        let mut sp = Subproblem {
            form: CriterionForm::Omega2 {
                c: 1.0,
                duration: 2.0,
            },
            signal: &signal,
            jacobian: &jac,
            weights: &weights,
            peaks: Peaks {
                lobes: &[],
                count: 0,
            },
            lower: &lower,
            upper: &upper,
            value: 1.0,
        };
        sp.value = model_value(&sp, &[0.0; 5]);
        let limits = ClarabelLimits {
            max_iter: 200,
            tolerance: 1e-10,
        };
        let (lean, note) = omega2_conic(&sp).solve(n, limits, true).unwrap();
        assert!(note.is_none(), "{note:?}");
        let (full, _) = omega2_conic(&sp).solve(n, limits, false).unwrap();
        assert!(lean.iter().zip(&full).all(|(a, b)| (a - b).abs() < 1e-6));
        let (fl, ff) = (model_value(&sp, &lean), model_value(&sp, &full));
        assert!(
            (fl - ff).abs() < 1e-9 * ff && fl < 0.9 * sp.value,
            "{fl} {ff} {}",
            sp.value
        );
    }
}
