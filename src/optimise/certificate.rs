//! The certificate of a best-known optimum
//! (docs/design.md#11-certified-optima-and-the-benchmark-protocol): at x* no scaled coordinate move
//! of ±h improves the criterion, the convex model of SCP (the linearised signal's exact convex
//! criterion, `scp_model`) predicts a decrease below a fraction of f, for the smooth Ω2 the
//! box-projected gradient in scaled variables is small, and enough starts reached f*.

use serde::{Deserialize, Serialize};

use super::gradient::criterion_gradient;
use super::peak_model::Peaks;
use super::scp_model::{self, ClarabelLimits, Subproblem};
use super::{OptimiseError, Scaling};
use crate::objective::criteria::lobes;
use crate::objective::{CriterionForm, Objective};

/// The thresholds of the certificate (docs/design.md#11-certified-optima-and-the-benchmark-protocol
/// gives the defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CertificateSettings {
    /// Scaled coordinate move h (variables scaled to [0, 1]). Default 1e-3.
    pub coordinate_step: f64,
    /// A move counts as an improvement when it lowers f by more than this times |f| (the
    /// rounding level of a deterministic simulation). Default 1e-12.
    pub improvement_tolerance: f64,
    /// Trust radius of the convex-model step, scaled units. Default 1 (SCP's first radius:
    /// the whole box; at a stationary point the convex model's minimum is Δ = 0 for any radius).
    pub model_radius: f64,
    /// The model's predicted decrease must be below this times f. Default 1e-4.
    pub model_tolerance: f64,
    /// Ω2: ‖g_P‖∞ in scaled variables must be ≤ this times f. Default 1e-3.
    pub gradient_tolerance: f64,
    /// A start reached f* when its best is ≤ f*·(1 + this). Default 0.005.
    pub start_tolerance: f64,
    /// Starts that must reach f*. Default 3.
    pub min_starts: usize,
}

impl Default for CertificateSettings {
    fn default() -> Self {
        CertificateSettings {
            coordinate_step: 1e-3,
            improvement_tolerance: 1e-12,
            model_radius: 1.0,
            model_tolerance: 1e-4,
            gradient_tolerance: 1e-3,
            start_tolerance: 0.005,
            min_starts: 3,
        }
    }
}

/// One figure of the certificate: the measured value, its limit and whether it passed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// The measured figure.
    pub value: f64,
    /// Its limit.
    pub limit: f64,
    /// Whether the check passed.
    pub passed: bool,
}

/// The certificate of x*.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// f(x*) as re-evaluated by the certificate.
    pub f: f64,
    /// Largest relative improvement (f − f(move))/f over the ±h coordinate moves (≤ 0 when
    /// none improves); limit: the improvement tolerance.
    pub coordinate_moves: Check,
    /// The convex model's predicted decrease over f.
    pub model_decrease: Check,
    /// Ω2 only: ‖g_P‖∞ / f in scaled variables.
    pub projected_gradient: Option<Check>,
    /// Number of starts whose best is within the start tolerance of f*; limit: min_starts.
    pub starts: Check,
    /// Whether every check passed.
    pub passed: bool,
}

/// Certifies `x_star` of `problem`; `start_bests` are the best criteria the starts reached.
pub fn certify(
    problem: &dyn Objective,
    x_star: &[f64],
    start_bests: &[f64],
    settings: &CertificateSettings,
) -> Result<Certificate, OptimiseError> {
    let scaling = Scaling::new(problem.lower_bounds(), problem.upper_bounds())?;
    let f = problem.value(x_star)?;
    let coordinate_moves = coordinate_check(problem, &scaling, x_star, f, settings)?;
    let (model_decrease, projected_gradient) = model_checks(problem, &scaling, x_star, settings)?;
    let reached = start_bests
        .iter()
        .filter(|&&b| b <= f * (1.0 + settings.start_tolerance))
        .count();
    let starts = Check {
        value: reached as f64,
        limit: settings.min_starts as f64,
        passed: reached >= settings.min_starts,
    };
    let passed = coordinate_moves.passed
        && model_decrease.passed
        && projected_gradient.as_ref().is_none_or(|c| c.passed)
        && starts.passed;
    Ok(Certificate {
        f,
        coordinate_moves,
        model_decrease,
        projected_gradient,
        starts,
        passed,
    })
}

/// f at every ±h scaled coordinate move that stays in the box.
fn coordinate_check(
    problem: &dyn Objective,
    scaling: &Scaling,
    x_star: &[f64],
    f: f64,
    settings: &CertificateSettings,
) -> Result<Check, OptimiseError> {
    let u = scaling.to_u(x_star);
    let h = settings.coordinate_step;
    let mut best_gain = f64::NEG_INFINITY;
    for j in 0..u.len() {
        for s in [-h, h] {
            let uj = u[j] + s;
            if !(0.0..=1.0).contains(&uj) {
                continue;
            }
            let mut v = u.clone();
            v[j] = uj;
            let fv = problem.value(&scaling.to_x(&v))?;
            best_gain = best_gain.max((f - fv) / f.abs().max(f64::MIN_POSITIVE));
        }
    }
    Ok(Check {
        value: best_gain,
        limit: settings.improvement_tolerance,
        passed: best_gain <= settings.improvement_tolerance,
    })
}

/// The convex model's predicted decrease and, for Ω2, the projected gradient, both from one
/// linearisation at x*.
fn model_checks(
    problem: &dyn Objective,
    scaling: &Scaling,
    x_star: &[f64],
    settings: &CertificateSettings,
) -> Result<(Check, Option<Check>), OptimiseError> {
    let lin = problem.linearise(x_star)?;
    let form = problem.form();
    let f = form.evaluate(&lin.signal, &lin.weights, &lin.extrema);
    let u = scaling.to_u(x_star);
    let widths = scaling.widths();
    let mut ju = lin.jacobian.clone();
    for (j, mut col) in ju.column_iter_mut().enumerate() {
        col *= widths[j];
    }
    let r = settings.model_radius;
    let lower: Vec<f64> = u.iter().map(|u| (-r).max(-u)).collect();
    let upper: Vec<f64> = u.iter().map(|u| r.min(1.0 - u)).collect();
    let lobes = lobes(&lin.signal);
    let sp = Subproblem {
        form,
        signal: &lin.signal,
        jacobian: &ju,
        weights: &lin.weights,
        peaks: Peaks {
            lobes: &lobes,
            count: lin.extrema.len(),
        },
        lower: &lower,
        upper: &upper,
        value: f.abs().max(f64::MIN_POSITIVE),
    };
    let limits = ClarabelLimits {
        max_iter: 200,
        tolerance: 1e-10,
    };
    let step = scp_model::solve(&sp, limits)
        .map_err(|s| OptimiseError::InvalidProblem(format!("certificate subproblem: {s}")))?;
    let decrease = ((f - step.model) / f.abs().max(f64::MIN_POSITIVE)).max(0.0);
    let model = Check {
        value: decrease,
        limit: settings.model_tolerance,
        passed: decrease < settings.model_tolerance,
    };
    let gradient = matches!(form, CriterionForm::Omega2 { .. }).then(|| {
        let g = criterion_gradient(&form, &lin);
        let gp = (0..u.len())
            .map(|j| ((u[j] - g[j] * widths[j]).clamp(0.0, 1.0) - u[j]).abs())
            .fold(0.0_f64, f64::max);
        let rel = gp / f.abs().max(f64::MIN_POSITIVE);
        Check {
            value: rel,
            limit: settings.gradient_tolerance,
            passed: rel <= settings.gradient_tolerance,
        }
    });
    Ok((model, gradient))
}
