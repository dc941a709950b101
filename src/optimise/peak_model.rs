//! The sum of the n_e largest lobe peaks of a linearised signal y = a + JΔ in exact conic form
//! (docs/design.md#9-optimisers, #11-certified-optima-and-the-benchmark-protocol; the extrema terms
//! of the paper's eq. 16 and 22), so that SCP models Ω1 and Ω_ref without freezing which samples
//! are the dominant extrema.
//!
//! The lobes (half-waves) of a at x_k fix which samples belong together; the peak of lobe l
//! in the model is p_l = max_{j ∈ l} |y_j|, a maximum over every sample of the lobe, so the
//! model follows a peak that moves inside its lobe and a lobe that overtakes another. Then
//! Ω1's extrema term is Σ of the k largest p_l² and Ω_ref's Σ of the k largest p_l (k = the
//! number of dominant extrema at x_k, min(n_e, lobes)). Sum-of-k-largest is exact as an LP
//! (Ogryczak & Tamir 2003): top_k(q) = min_{u, s ≥ 0} k·u + Σ s_l subject to s_l ≥ q_l − u.
//! - Ω_ref: s_l + u ≥ ±ỹ_j for every j in lobe l (linear rows);
//! - Ω1: p_l ≥ ±ỹ_j (linear rows) and p_l² ≤ s_l + u (one rotated cone per lobe).
//!
//! Signals are scaled by σ = max|a| (ỹ = y/σ). Rows that can never matter within the
//! bounds on Δ are left out, which keeps the model exact: a sample whose |y| is below its
//! lobe's guaranteed peak for every admissible Δ, and a lobe whose largest possible peak is
//! below the k-th largest guaranteed peak of the others.

use std::ops::Range;

use clarabel::solver::SupportedConeT;
use nalgebra::{DMatrix, DVector};

use super::conic_criteria;
use super::scp_model::Conic;

/// The lobe structure of one subproblem and the number of peaks that count.
pub(crate) struct Peaks<'d> {
    /// Sample ranges of the lobes of a at x_k.
    pub lobes: &'d [Range<usize>],
    /// Number of largest peaks summed (k).
    pub count: usize,
}

impl Peaks<'_> {
    /// Lobe peaks max_{j ∈ l} |y_j| of signal `y`.
    pub fn values(&self, y: &[f64]) -> Vec<f64> {
        self.lobes
            .iter()
            .map(|r| y[r.clone()].iter().fold(0.0_f64, |m, v| m.max(v.abs())))
            .collect()
    }

    /// Σ of the `count` largest of `values` after mapping each through `f`.
    pub fn top_sum(&self, y: &[f64], f: impl Fn(f64) -> f64) -> f64 {
        let mut q: Vec<f64> = self.values(y).into_iter().map(f).collect();
        q.sort_by(|a, b| b.total_cmp(a));
        q.iter().take(self.count).sum()
    }
}

/// The samples of each lobe kept in the conic program (see the module notes).
struct Kept {
    /// Per kept lobe, its kept sample indices.
    lobes: Vec<Vec<usize>>,
}

/// Keeps the samples and lobes that can matter for Δ within [`lower`, `upper`].
fn prune(peaks: &Peaks<'_>, a: &[f64], jac: &DMatrix<f64>, lower: &[f64], upper: &[f64]) -> Kept {
    let bounds = |j: usize| -> (f64, f64) {
        let (mut lo, mut hi) = (a[j], a[j]);
        for c in 0..jac.ncols() {
            let (p, q) = (jac[(j, c)] * lower[c], jac[(j, c)] * upper[c]);
            lo += p.min(q);
            hi += p.max(q);
        }
        let abs_hi = lo.abs().max(hi.abs());
        let abs_lo = if lo > 0.0 {
            lo
        } else if hi < 0.0 {
            -hi
        } else {
            0.0
        };
        (abs_lo, abs_hi)
    };
    let per_lobe: Vec<Vec<(usize, f64, f64)>> = peaks
        .lobes
        .iter()
        .map(|r| {
            r.clone()
                .map(|j| {
                    let (l, h) = bounds(j);
                    (j, l, h)
                })
                .collect()
        })
        .collect();
    let guaranteed: Vec<f64> = per_lobe
        .iter()
        .map(|s| s.iter().fold(0.0_f64, |m, x| m.max(x.1)))
        .collect();
    let mut sorted = guaranteed.clone();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let kth = if peaks.count > 0 && peaks.count <= sorted.len() {
        sorted[peaks.count - 1]
    } else {
        0.0
    };
    let lobes = per_lobe
        .iter()
        .zip(&guaranteed)
        .filter(|(s, _)| s.iter().fold(0.0_f64, |m, x| m.max(x.2)) >= kth)
        .map(|(s, &g)| s.iter().filter(|x| x.2 >= g).map(|x| x.0).collect())
        .collect();
    Kept { lobes }
}

/// The Jacobian row j scaled by `f`, without structural zeros.
fn jac_row(jac: &DMatrix<f64>, j: usize, f: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
    (0..jac.ncols())
        .map(move |c| (c, f * jac[(j, c)]))
        .filter(|(_, v)| *v != 0.0)
}

/// Appends Σ of the k largest lobe peaks (`squared`: of their squares) of ỹ = (a + JΔ)/σ
/// to `conic`, whose first n variables are Δ, with weight `weight` on the objective.
///
/// New variables: u, then s_l per kept lobe, then (squared) p_l per kept lobe. Adds the
/// nonnegative rows to the count `nonneg` and returns the second-order cones to append
/// after the nonnegative cone.
pub(crate) fn add_top_sum(
    conic: &mut Conic,
    nonneg: &mut usize,
    peaks: &Peaks<'_>,
    (a, jac, sigma): (&[f64], &DMatrix<f64>, f64),
    (lower, upper): (&[f64], &[f64]),
    squared: bool,
    weight: f64,
) -> Vec<SupportedConeT<f64>> {
    let kept = prune(peaks, a, jac, lower, upper);
    let inv = 1.0 / sigma;
    // ỹ_j = (a_j + J_j Δ)/σ: f·ỹ_j has coefficients J_j·(f/σ) and constant a_j·(f/σ).
    let signal = |j: usize, f: f64| {
        let g = if f == 1.0 {
            inv
        } else if f == -1.0 {
            -inv
        } else {
            f * inv
        };
        (jac_row(jac, j, g).collect(), a[j] * g)
    };
    // The cones' constant: the typical p̃², from the base signal.
    let c = (peaks.top_sum(a, |p| p * p) * inv * inv / peaks.count.max(1) as f64)
        .max(f64::MIN_POSITIVE);
    conic_criteria::top_sum(
        conic,
        nonneg,
        (&kept.lobes, peaks.count),
        &signal,
        (squared, weight, c),
    )
}

/// y = a + JΔ.
pub(crate) fn linearised(a: &[f64], jac: &DMatrix<f64>, delta: &[f64]) -> Vec<f64> {
    let step = jac * DVector::from_column_slice(delta);
    a.iter().zip(step.iter()).map(|(a, d)| a + d).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::criteria::lobes;
    use crate::objective::CriterionForm;
    use crate::optimise::scp_model::{model_value, solve, ClarabelLimits, Subproblem};

    const LIMITS: ClarabelLimits = ClarabelLimits {
        max_iter: 200,
        tolerance: 1e-10,
    };

    /// A small signal with 5 lobes and a 2-column Jacobian that moves peaks between
    /// samples and lobes.
    fn small() -> (Vec<f64>, DMatrix<f64>) {
        let a = vec![
            0.5, 1.2, 0.9, -0.3, -1.1, -0.8, 0.4, 1.0, 1.05, -0.6, -0.2, 0.7, 0.3,
        ];
        let jac = DMatrix::from_fn(a.len(), 2, |r, c| {
            let t = r as f64;
            if c == 0 {
                0.8 * (0.9 * t).sin()
            } else {
                0.5 * (0.4 * t + 1.0).cos()
            }
        });
        (a, jac)
    }

    /// Brute force over every choice of k lobes and one sample in each: the largest
    /// Σ f(|y_j|) is the sum of the k largest f(peaks).
    fn enumerate(y: &[f64], lobes: &[Range<usize>], k: usize, f: &dyn Fn(f64) -> f64) -> f64 {
        fn rec(
            y: &[f64],
            lobes: &[Range<usize>],
            k: usize,
            f: &dyn Fn(f64) -> f64,
            from: usize,
        ) -> f64 {
            if k == 0 {
                return 0.0;
            }
            let mut best = f64::NEG_INFINITY;
            for l in from..lobes.len() {
                for j in lobes[l].clone() {
                    best = best.max(f(y[j].abs()) + rec(y, lobes, k - 1, f, l + 1));
                }
            }
            best
        }
        rec(y, lobes, k, f, 0)
    }

    fn subproblem<'d>(
        form: CriterionForm,
        (a, jac, w): (&'d [f64], &'d DMatrix<f64>, &'d [f64]),
        (lobes, count): (&'d [Range<usize>], usize),
        (lower, upper): (&'d [f64], &'d [f64]),
    ) -> Subproblem<'d> {
        Subproblem {
            form,
            signal: a,
            jacobian: jac,
            weights: w,
            peaks: Peaks { lobes, count },
            lower,
            upper,
            value: 1.0,
        }
    }

    /// With Δ pinned (lower = upper), the conic program's value is the model at Δ, and the
    /// model equals the brute-force enumeration of k lobes × one sample each.
    #[test]
    fn pinned_step_matches_enumeration() {
        let (a, jac) = small();
        let w = vec![0.1; a.len()];
        let lb = lobes(&a);
        assert_eq!(lb.len(), 5);
        for (k, d) in [
            (1, [0.0, 0.0]),
            (2, [0.3, -0.4]),
            (3, [-0.7, 0.6]),
            (5, [1.0, 1.0]),
        ] {
            let y = linearised(&a, &jac, &d);
            let peaks = Peaks {
                lobes: &lb,
                count: k,
            };
            let sq = enumerate(&y, &lb, k, &|p| p * p);
            let ab = enumerate(&y, &lb, k, &|p| p);
            assert!((peaks.top_sum(&y, |p| p * p) - sq).abs() < 1e-14);
            assert!((peaks.top_sum(&y, |p| p) - ab).abs() < 1e-14);
            for (form, want) in [
                (CriterionForm::Omega1 { c: 2.0 }, 2.0 * sq),
                (
                    CriterionForm::OmegaRef { duration: 1.3 },
                    ab + y.iter().map(|v| 0.1 * v * v).sum::<f64>() / 1.3,
                ),
            ] {
                let sp = subproblem(form, (&a, &jac, &w), (&lb, k), (&d, &d));
                assert!((model_value(&sp, &d) - want).abs() < 1e-12 * want);
                let step = solve(&sp, LIMITS).unwrap();
                assert!((step.model - want).abs() < 1e-9 * want, "{form:?} k={k}");
            }
        }
    }

    /// Minimum of the model over the box by a grid refined four times.
    fn grid(sp: &Subproblem<'_>) -> f64 {
        crate::optimise::scp_model::grid_minimum(sp, 150)
    }

    /// Over a box, Clarabel's step minimises the peak model: it matches a refined grid, and
    /// at its optimum the top-k peaks come from lobes or samples other than the frozen
    /// extrema of a (the model follows them).
    #[test]
    fn free_step_matches_a_grid_and_moves_the_extrema() {
        let (a, jac) = small();
        let w = vec![0.1; a.len()];
        let lb = lobes(&a);
        let (lower, upper) = (vec![-1.0, -0.8], vec![1.0, 0.9]);
        let mut moved = false;
        for k in [1, 2, 3] {
            for form in [
                CriterionForm::Omega1 { c: 1.0 },
                CriterionForm::OmegaRef { duration: 1.3 },
            ] {
                let sp = subproblem(form, (&a, &jac, &w), (&lb, k), (&lower, &upper));
                let step = solve(&sp, LIMITS).unwrap();
                let g = grid(&sp);
                assert!(
                    step.model <= g * (1.0 + 1e-7),
                    "{form:?} {k}: {} {g}",
                    step.model
                );
                assert!(
                    step.model >= g * (1.0 - 1e-4),
                    "{form:?} {k}: {} {g}",
                    step.model
                );
                let frozen = crate::objective::criteria::dominant_extrema(&a, k);
                let y = linearised(&a, &jac, &step.delta);
                moved |= crate::objective::criteria::dominant_extrema(&y, k) != frozen;
            }
        }
        assert!(moved, "the test signal should make the extrema switch");
    }

    /// Pruning on a tight box (|JΔ| ≤ 0.013): of peaks 1.2 (lobe 0), 1.1 (lobe 1) and
    /// 1.05 (lobe 2) only the peak samples can win their lobe, lobe 2 enters the top 3 but
    /// not the top 2, and lobes 3 and 4 (≤ 0.7) enter neither.
    #[test]
    fn pruning_keeps_the_peaks_that_can_win() {
        let (a, jac) = small();
        let lb = lobes(&a);
        let (lower, upper) = (vec![-0.01, -0.01], vec![0.01, 0.01]);
        for (count, want) in [
            (2, vec![vec![1], vec![4]]),
            (3, vec![vec![1], vec![4], vec![8]]),
        ] {
            let peaks = Peaks { lobes: &lb, count };
            assert_eq!(prune(&peaks, &a, &jac, &lower, &upper).lobes, want);
        }
        // On the whole box nothing is left out.
        let (lower, upper) = (vec![-1.0, -1.0], vec![1.0, 1.0]);
        let peaks = Peaks {
            lobes: &lb,
            count: 2,
        };
        let kept = prune(&peaks, &a, &jac, &lower, &upper);
        assert_eq!(kept.lobes.iter().map(Vec::len).sum::<usize>(), a.len());
    }
}
