//! The trust-region bookkeeping shared by every model-based method (SCP, the multi-fidelity
//! loop, the optimal-control SCP of `control::ocp`): the settings, the ratio test
//! ρ = actual / predicted decrease (NaN counts as a failed trial), acceptance and the radius
//! update. Radii are in each method's scaled units (1 = the whole box for the seat).

use serde::{Deserialize, Serialize};

use super::error::{positive, unit_open};
use super::OptimiseError;

/// Trust-region settings (defaults in brackets: those of SCP and the multi-fidelity loop).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrustRegion {
    /// Initial radius (1: the whole box).
    pub initial_radius: f64,
    /// Largest radius (1).
    pub max_radius: f64,
    /// A run stops when the radius falls below this (1e-3).
    pub min_radius: f64,
    /// A trial is accepted when ρ exceeds this, η1 (0.1).
    pub accept_ratio: f64,
    /// The radius shrinks when ρ is below this (0.25).
    pub shrink_ratio: f64,
    /// The radius grows when ρ exceeds this and the step reached the radius (0.75).
    pub grow_ratio: f64,
    /// Factor on the radius when it shrinks, in (0, 1) (0.5).
    pub shrink_factor: f64,
    /// Factor on the radius when it grows, > 1 (2).
    pub grow_factor: f64,
}

impl Default for TrustRegion {
    fn default() -> Self {
        TrustRegion {
            initial_radius: 1.0,
            max_radius: 1.0,
            min_radius: 1e-3,
            accept_ratio: 0.1,
            shrink_ratio: 0.25,
            grow_ratio: 0.75,
            shrink_factor: 0.5,
            grow_factor: 2.0,
        }
    }
}

/// What one trial did to the trust region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Update {
    /// ρ (−∞ for a NaN ratio).
    pub ratio: f64,
    /// Whether the trial is accepted.
    pub accepted: bool,
    /// The new radius.
    pub radius: f64,
    /// Whether the new radius is below the minimum (the run stops).
    pub collapsed: bool,
}

impl TrustRegion {
    /// Checks every setting and their order (min ≤ initial ≤ max radius, η1 ≤ shrink <
    /// grow), naming `solver` and the field in the error.
    pub fn validate(&self, solver: &'static str) -> Result<(), OptimiseError> {
        positive(solver, "min_radius", self.min_radius)?;
        positive(solver, "max_radius", self.max_radius)?;
        if !(self.min_radius <= self.initial_radius && self.initial_radius <= self.max_radius) {
            let why = "must lie in [min_radius, max_radius]";
            let r = self.initial_radius;
            return Err(OptimiseError::setting(solver, "initial_radius", r, why));
        }
        unit_open(solver, "accept_ratio", self.accept_ratio)?;
        unit_open(solver, "shrink_ratio", self.shrink_ratio)?;
        unit_open(solver, "grow_ratio", self.grow_ratio)?;
        if !(self.accept_ratio <= self.shrink_ratio && self.shrink_ratio < self.grow_ratio) {
            let why = "need accept_ratio <= shrink_ratio < grow_ratio";
            let v = self.shrink_ratio;
            return Err(OptimiseError::setting(solver, "shrink_ratio", v, why));
        }
        unit_open(solver, "shrink_factor", self.shrink_factor)?;
        if !(self.grow_factor > 1.0 && self.grow_factor.is_finite()) {
            let v = self.grow_factor;
            return Err(OptimiseError::setting(
                solver,
                "grow_factor",
                v,
                "must be > 1",
            ));
        }
        Ok(())
    }

    /// ρ = (f − f_trial) / predicted, −∞ where that is NaN (a failed trial or a zero
    /// prediction of a zero change).
    pub fn ratio(f: f64, trial: f64, predicted: f64) -> f64 {
        let rho = (f - trial) / predicted;
        if rho.is_nan() {
            f64::NEG_INFINITY
        } else {
            rho
        }
    }

    /// The radius after shrinking `radius` once.
    pub fn shrunk(&self, radius: f64) -> f64 {
        radius * self.shrink_factor
    }

    /// Whether `radius` is below the minimum.
    pub fn collapsed(&self, radius: f64) -> bool {
        radius < self.min_radius
    }

    /// The ratio test and radius update of a trial with ratio `rho` from `radius`; `hit`:
    /// whether the step reached the radius (only then may it grow).
    pub fn update(&self, radius: f64, rho: f64, hit: bool) -> Update {
        let rho = if rho.is_nan() { f64::NEG_INFINITY } else { rho };
        let radius = if rho < self.shrink_ratio {
            self.shrunk(radius)
        } else if rho > self.grow_ratio && hit {
            (radius * self.grow_factor).min(self.max_radius)
        } else {
            radius
        };
        Update {
            ratio: rho,
            accepted: rho > self.accept_ratio,
            radius,
            collapsed: self.collapsed(radius),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratio_test_and_radius_update_by_hand() {
        let tr = TrustRegion {
            shrink_factor: 0.25,
            grow_factor: 3.0,
            max_radius: 0.5,
            initial_radius: 0.2,
            ..TrustRegion::default()
        };
        // Poor agreement: rejected, shrunk by the factor.
        let u = tr.update(0.2, 0.05, true);
        assert!(!u.accepted && (u.radius - 0.05).abs() < 1e-15 && !u.collapsed);
        // Accepted but below the shrink ratio: shrunk too.
        let u = tr.update(0.2, 0.2, true);
        assert!(u.accepted && (u.radius - 0.05).abs() < 1e-15);
        // Good agreement at the radius: grows, capped by the largest radius.
        let u = tr.update(0.2, 0.9, true);
        assert!(u.accepted && (u.radius - 0.5).abs() < 1e-15);
        // Good agreement inside the radius: unchanged.
        assert_eq!(tr.update(0.2, 0.9, false).radius, 0.2);
        // A NaN ratio (0/0) is a failed trial; a collapse below the minimum is reported.
        assert_eq!(TrustRegion::ratio(1.0, 1.0, 0.0), f64::NEG_INFINITY);
        let u = tr.update(2e-3, f64::NAN, false);
        assert!(!u.accepted && u.ratio == f64::NEG_INFINITY && u.collapsed);
    }

    #[test]
    fn validation_names_the_field() {
        let bad = TrustRegion {
            shrink_ratio: 0.8,
            ..TrustRegion::default()
        };
        let e = bad.validate("SCP").unwrap_err().to_string();
        assert!(e.contains("SCP") && e.contains("shrink_ratio"), "{e}");
        assert!(TrustRegion::default().validate("SCP").is_ok());
    }
}
