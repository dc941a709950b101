//! Variables scaled to [0, 1] by the bounds (docs/design.md#9-optimisers): x = lo + (hi − lo)·u.

use super::OptimiseError;

/// The affine map between physical variables x and scaled variables u ∈ [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub struct Scaling {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Scaling {
    /// The scaling of the box [`lower`, `upper`]; every bound finite and lower < upper.
    pub fn new(lower: &[f64], upper: &[f64]) -> Result<Self, OptimiseError> {
        if lower.len() != upper.len() || lower.is_empty() {
            return Err(OptimiseError::InvalidProblem(format!(
                "{} lower and {} upper bounds (need the same number, at least one)",
                lower.len(),
                upper.len()
            )));
        }
        for (j, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(OptimiseError::InvalidProblem(format!(
                    "variable {}: bounds [{lo}, {hi}] (need finite lower < upper)",
                    j + 1
                )));
            }
        }
        Ok(Scaling {
            lower: lower.to_vec(),
            upper: upper.to_vec(),
        })
    }

    /// Number of variables.
    pub fn dimension(&self) -> usize {
        self.lower.len()
    }

    /// Lower bounds.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper bounds.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Widths hi − lo.
    pub fn widths(&self) -> Vec<f64> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(l, h)| h - l)
            .collect()
    }

    /// x for scaled `u`. Components with u in [0, 1] are clamped into the box, so rounding
    /// never turns a feasible scaled point into an (exponentially penalised) infeasible one.
    pub fn to_x(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(&u, (&lo, &hi))| {
                let x = lo + (hi - lo) * u;
                if (0.0..=1.0).contains(&u) {
                    x.clamp(lo, hi)
                } else {
                    x
                }
            })
            .collect()
    }

    /// Scaled u for `x`.
    pub fn to_u(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(&x, (&lo, &hi))| (x - lo) / (hi - lo))
            .collect()
    }

    /// Whether component `j` with value `x` lies within its bounds (false for a bad `j`).
    pub fn feasible_component(&self, j: usize, x: f64) -> bool {
        j < self.lower.len() && self.lower[j] <= x && x <= self.upper[j]
    }

    /// Whether `x` lies in the box (bounds included).
    pub fn feasible(&self, x: &[f64]) -> bool {
        x.len() == self.lower.len()
            && x.iter()
                .zip(self.lower.iter().zip(&self.upper))
                .all(|(&x, (&lo, &hi))| lo <= x && x <= hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_clamp() {
        let s = Scaling::new(&[10.0, 1e4], &[4000.0, 1.5e5]).unwrap();
        let x = s.to_x(&[1.0, 0.0]);
        assert_eq!(x, vec![4000.0, 1e4]);
        assert!(s.feasible(&x));
        let u = s.to_u(&[1500.0, 9e4]);
        let back = s.to_x(&u);
        assert!((back[0] - 1500.0).abs() < 1e-9 && (back[1] - 9e4).abs() < 1e-7);
        assert!(!s.feasible(&s.to_x(&[1.01, 0.5])));
    }

    #[test]
    fn bad_bounds_are_refused() {
        assert!(Scaling::new(&[1.0], &[1.0]).is_err());
        assert!(Scaling::new(&[0.0, 0.0], &[1.0]).is_err());
        assert!(Scaling::new(&[f64::NAN], &[1.0]).is_err());
    }
}
