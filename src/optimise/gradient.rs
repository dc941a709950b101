//! Exact gradients of the criteria (eq. 16, 17, 22; docs/design.md#8-criteria) with respect to the
//! sampled signal, and by the chain rule ∇_x Ω = Jᵀ ∇_a Ω with respect to the variables.
//!
//! The extrema are held fixed (their indices are piecewise constant in x), so Ω1 and Ω_ref
//! are differentiated where their extrema do not switch.

use crate::objective::{CriterionForm, Linearisation};

/// ∇_a Ω of `form` at signal `a` with quadrature `weights` and frozen `extrema`:
/// - Ω1 = c Σ_E a_i² → 2c a_i at the extrema;
/// - Ω2 = (c/t_e) S^{1/4}, S = Σ w a⁴ → (c/t_e) S^{-3/4} w_k a_k³ (0 where S = 0);
/// - Ω_ref → 2 w_k a_k / t_e + sgn(a_i) at the extrema;
/// - mean square → 2 w_k a_k / t_e.
pub fn signal_gradient(
    form: &CriterionForm,
    a: &[f64],
    weights: &[f64],
    extrema: &[usize],
) -> Vec<f64> {
    let mean_square = |t_e: f64| -> Vec<f64> {
        a.iter()
            .zip(weights)
            .map(|(v, w)| 2.0 * w * v / t_e)
            .collect()
    };
    match *form {
        CriterionForm::MeanSquare { duration } => mean_square(duration),
        CriterionForm::OmegaRef { duration } => {
            let mut g = mean_square(duration);
            for &i in extrema {
                g[i] += sign(a[i]);
            }
            g
        }
        CriterionForm::Omega1 { c } => {
            let mut g = vec![0.0; a.len()];
            for &i in extrema {
                g[i] += 2.0 * c * a[i];
            }
            g
        }
        CriterionForm::Omega2 { c, duration } => {
            let s: f64 = a.iter().zip(weights).map(|(v, w)| w * v.powi(4)).sum();
            if s <= 0.0 {
                return vec![0.0; a.len()];
            }
            let factor = c / duration * s.powf(-0.75);
            a.iter()
                .zip(weights)
                .map(|(v, w)| factor * w * v.powi(3))
                .collect()
        }
    }
}

/// ∇_x Ω = Jᵀ ∇_a Ω at the point of `lin`.
pub fn criterion_gradient(form: &CriterionForm, lin: &Linearisation) -> Vec<f64> {
    let g = signal_gradient(form, &lin.signal, &lin.weights, &lin.extrema);
    let j = &lin.jacobian;
    (0..j.ncols())
        .map(|c| j.column(c).iter().zip(&g).map(|(a, b)| a * b).sum())
        .collect()
}

/// sgn with sgn(0) = 0.
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::criteria::{dominant_extrema, trapezoid_weights};

    fn signal() -> (Vec<f64>, Vec<f64>, Vec<usize>) {
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.01).collect();
        let a: Vec<f64> = t
            .iter()
            .map(|t| (7.0 * t).sin() * 3.0 + 0.4 * (19.0 * t).cos())
            .collect();
        let w = trapezoid_weights(&t);
        let e = dominant_extrema(&a, 4);
        (a, w, e)
    }

    /// Central differences of each form against its analytic signal gradient.
    #[test]
    fn signal_gradient_matches_finite_differences() {
        let (a, w, e) = signal();
        let forms = [
            CriterionForm::Omega1 { c: 1.5 },
            CriterionForm::Omega2 {
                c: 2.0,
                duration: 2.0,
            },
            CriterionForm::OmegaRef { duration: 2.0 },
            CriterionForm::MeanSquare { duration: 2.0 },
        ];
        for form in forms {
            let g = signal_gradient(&form, &a, &w, &e);
            for k in [0, 13, e[0], e[1], 77, 199] {
                let h = 1e-6;
                let (mut p, mut m) = (a.clone(), a.clone());
                p[k] += h;
                m[k] -= h;
                let fd = (form.evaluate(&p, &w, &e) - form.evaluate(&m, &w, &e)) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{form:?} k={k}: {fd} vs {}",
                    g[k]
                );
            }
        }
    }

    #[test]
    fn chain_rule_uses_jacobian_columns() {
        let (a, w, e) = signal();
        let n = a.len();
        let jac =
            nalgebra::DMatrix::from_fn(n, 2, |r, c| if c == 0 { 1.0 } else { r as f64 / n as f64 });
        let lin = Linearisation {
            signal: a.clone(),
            jacobian: jac,
            weights: w.clone(),
            extrema: e.clone(),
        };
        let form = CriterionForm::MeanSquare { duration: 2.0 };
        let g = criterion_gradient(&form, &lin);
        let ga = signal_gradient(&form, &a, &w, &e);
        assert!((g[0] - ga.iter().sum::<f64>()).abs() < 1e-12);
    }
}
