//! The controllers of the control study (docs/control.md#the-control-study) by name, in table
//! order: the designs of the robustness study as sampled controllers, the clipped LQR laws,
//! preview MPC and its oracle upper bound, and the learned policy.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// A controller compared by the study (the admissible limit is a row of its own, `limit`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The vehicle's reference seat (constant c, d): J_reference of every fraction.
    Reference,
    /// Constant c and d optimised on the design case.
    Passive,
    /// The design case's optimised 15-node time schedule, applied open loop.
    TimeSchedule,
    /// The same schedule in distance from the bump's leading edge.
    DistanceSchedule,
    /// Clipped skyhook damping on the passive optimum.
    Skyhook,
    /// Clipped groundhook damping on the passive optimum.
    Groundhook,
    /// Skyhook and groundhook together.
    Hybrid,
    /// Clipped linear-quadratic control on the decoupled seat, no preview.
    LqrClipped,
    /// Clipped linear-quadratic control with the road preview.
    LqrPreviewClipped,
    /// Receding-horizon preview MPC (floor motion predicted from the measurement and preview).
    Mpc,
    /// MPC handed the true floor motion: an upper bound, not a realisable controller.
    MpcOracle,
    /// The learned policy (a network trained to imitate the MPC; docs/policy.md).
    Policy,
}

impl ControllerKind {
    /// Every controller, in table order.
    pub const ALL: [ControllerKind; 12] = [
        Self::Reference,
        Self::Passive,
        Self::TimeSchedule,
        Self::DistanceSchedule,
        Self::Skyhook,
        Self::Groundhook,
        Self::Hybrid,
        Self::LqrClipped,
        Self::LqrPreviewClipped,
        Self::Mpc,
        Self::MpcOracle,
        Self::Policy,
    ];

    /// The name in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Reference => "reference",
            Self::Passive => "passive",
            Self::TimeSchedule => "time-schedule",
            Self::DistanceSchedule => "distance-schedule",
            Self::Skyhook => "skyhook",
            Self::Groundhook => "groundhook",
            Self::Hybrid => "hybrid",
            Self::LqrClipped => "lqr-clipped",
            Self::LqrPreviewClipped => "lqr-preview-clipped",
            Self::Mpc => "mpc",
            Self::MpcOracle => "mpc-oracle",
            Self::Policy => "policy",
        }
    }

    /// Whether it needs a bump (the schedules are tied to the design case's bump).
    pub fn needs_bump(self) -> bool {
        matches!(self, Self::TimeSchedule | Self::DistanceSchedule)
    }

    /// Whether it is an upper bound rather than a realisable controller.
    pub fn is_upper_bound(self) -> bool {
        self == Self::MpcOracle
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ControllerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                let all: Vec<&str> = Self::ALL.iter().map(|c| c.name()).collect();
                format!(
                    "unknown controller '{s}' (expected one of {})",
                    all.join(", ")
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for c in ControllerKind::ALL {
            assert_eq!(c.name().parse::<ControllerKind>().unwrap(), c);
        }
        let e = "lqr".parse::<ControllerKind>().unwrap_err();
        assert!(e.contains("'lqr'") && e.contains("policy"), "{e}");
    }
}
