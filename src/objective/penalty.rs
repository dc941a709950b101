//! Exterior exponential penalty for the box constraints (paper eq. 14–15,
//! docs/design.md#7-decision-variables-and-penalties): for each violated bound, g =
//! violation/(upper − lower) and ζ = C₁ e^{C₂ g}.
//!
//! As eq. 15 writes it, ζ = 0 for g ≤ 0 and ζ = C₁ e^{C₂ g} for g > 0, so the penalty jumps
//! from 0 to C₁ as x crosses a bound: it is discontinuous there by design. With C₁ = 10·Ω of
//! the reference seat, any infeasible point scores worse than the reference (Ω ≥ 0), which
//! keeps a derivative-free search (Hooke–Jeeves, Nelder–Mead) inside the box.

use serde::{Deserialize, Serialize};

use crate::error::SettingsError;

/// Weights of the exterior penalty ζ = C₁ e^{C₂ g}.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PenaltySettings {
    /// C₁: penalty at the bound (the jump), ≥ 0, in the criterion's units.
    pub c1: f64,
    /// C₂: growth rate per unit of relative violation g, > 0.
    pub c2: f64,
}

impl PenaltySettings {
    /// The default weights of docs/design.md#7-decision-variables-and-penalties for a criterion
    /// whose value at the reference seat is `omega_reference`: C₁ = 10·Ω(reference), C₂ = 10.
    pub fn from_reference(omega_reference: f64) -> Self {
        Self {
            c1: 10.0 * omega_reference,
            c2: 10.0,
        }
    }

    /// Checks C₁ finite and ≥ 0 and C₂ finite and > 0; the error names the field and value.
    pub fn validate(&self) -> Result<(), SettingsError> {
        if !(self.c1.is_finite() && self.c1 >= 0.0) {
            return Err(SettingsError::new(
                "penalty.c1",
                self.c1,
                "must be finite and >= 0",
            ));
        }
        if !(self.c2.is_finite() && self.c2 > 0.0) {
            return Err(SettingsError::new(
                "penalty.c2",
                self.c2,
                "must be finite and > 0",
            ));
        }
        Ok(())
    }
}

/// Relative violation g of `value` for the box [lower, upper]: > 0 outside, ≤ 0 inside
/// (the distance to the nearer bound, negated), +∞ for a NaN value.
fn relative_violation(value: f64, lower: f64, upper: f64) -> f64 {
    let range = upper - lower;
    if value.is_nan() {
        f64::INFINITY
    } else if value > upper {
        (value - upper) / range
    } else if value < lower {
        (lower - value) / range
    } else {
        -(value - lower).min(upper - value) / range
    }
}

/// Sum over the variables of ζ_i = C₁ e^{C₂ g_i} for g_i > 0, 0 otherwise (eq. 15), where
/// g_i is the violation of x_i beyond its bound divided by upper_i − lower_i.
///
/// A value exactly on a bound is feasible (ζ = 0); a NaN value gives +∞. The result may
/// overflow to +∞ for very large violations, which still orders correctly.
///
/// # Panics
/// If the slices differ in length or a box has upper ≤ lower.
pub fn penalty(x: &[f64], lower: &[f64], upper: &[f64], settings: &PenaltySettings) -> f64 {
    assert!(
        x.len() == lower.len() && x.len() == upper.len(),
        "penalty: {} values, {} lower and {} upper bounds",
        x.len(),
        lower.len(),
        upper.len()
    );
    x.iter()
        .zip(lower.iter().zip(upper))
        .map(|(&v, (&lo, &hi))| {
            assert!(hi > lo, "penalty: empty box [{lo}, {hi}]");
            let g = relative_violation(v, lo, hi);
            if g > 0.0 {
                settings.c1 * (settings.c2 * g).exp()
            } else {
                0.0
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    const LO: [f64; 2] = [10.0, 1e4];
    const HI: [f64; 2] = [4000.0, 1.5e5];

    fn settings() -> PenaltySettings {
        PenaltySettings::from_reference(13.94)
    }

    #[test]
    fn default_weights() {
        let s = settings();
        assert!((s.c1 - 139.4).abs() < 1e-12);
        assert_eq!(s.c2, 10.0);
        assert!(s.validate().is_ok());
    }

    #[test]
    fn zero_inside_and_on_the_bounds() {
        let s = settings();
        assert_eq!(penalty(&[1500.0, 9e4], &LO, &HI, &s), 0.0);
        assert_eq!(penalty(&LO, &LO, &HI, &s), 0.0);
        assert_eq!(penalty(&HI, &LO, &HI, &s), 0.0);
        assert_eq!(penalty(&[], &[], &[], &s), 0.0);
    }

    #[test]
    fn exact_value_for_hand_chosen_violations() {
        let s = PenaltySettings { c1: 2.0, c2: 3.0 };
        // Damping 399 above 4000 over a range of 3990: g = 0.1 → ζ = 2 e^{0.3}.
        let z = penalty(&[4399.0, 9e4], &LO, &HI, &s);
        assert!((z - 2.0 * 0.3_f64.exp()).abs() < 1e-12, "{z}");
        // Plus stiffness 2.8e4 below 1e4 over 1.4e5: g = 0.2 → + 2 e^{0.6}.
        let z = penalty(&[4399.0, -1.8e4], &LO, &HI, &s);
        let want = 2.0 * 0.3_f64.exp() + 2.0 * 0.6_f64.exp();
        assert!((z - want).abs() < 1e-12, "{z}");
    }

    #[test]
    fn jumps_to_c1_at_the_bound_and_grows() {
        let s = settings();
        let just_out = penalty(&[4000.0 + 1e-9, 9e4], &LO, &HI, &s);
        assert!((just_out - s.c1).abs() < 1e-9 * s.c1, "{just_out}");
        let just_below = penalty(&[10.0 - 1e-9, 9e4], &LO, &HI, &s);
        assert!((just_below - s.c1).abs() < 1e-9 * s.c1);
        let mut last = just_out;
        for k in 1..=10 {
            let z = penalty(&[4000.0 + 100.0 * k as f64, 9e4], &LO, &HI, &s);
            assert!(z > last, "not growing at step {k}");
            last = z;
        }
    }

    #[test]
    fn nan_is_infinitely_penalised() {
        let z = penalty(&[f64::NAN, 9e4], &LO, &HI, &settings());
        assert_eq!(z, f64::INFINITY);
    }

    #[test]
    fn validation_names_the_field() {
        let bad_c1 = PenaltySettings { c1: -1.0, c2: 10.0 };
        let e = bad_c1.validate().unwrap_err();
        assert_eq!((e.field.as_str(), e.value.as_str()), ("penalty.c1", "-1"));
        assert!(e.to_string().contains("c1 = -1"), "{e}");
        let nan_c1 = PenaltySettings {
            c1: f64::NAN,
            c2: 10.0,
        };
        assert_eq!(nan_c1.validate().unwrap_err().field, "penalty.c1");
        for c2 in [0.0, -2.0, f64::INFINITY, f64::NAN] {
            let e = PenaltySettings { c1: 1.0, c2 }.validate().unwrap_err();
            assert_eq!(e.field, "penalty.c2", "{e}");
        }
        assert!(PenaltySettings { c1: 0.0, c2: 1.0 }.validate().is_ok());
    }
}
