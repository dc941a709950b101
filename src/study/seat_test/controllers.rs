//! The seat laws on the rig, on the sampled [`Controller`] interface: the passive seat (c₀, d₀)
//! and the semi-active skyhook, groundhook and hybrid dampers of the robustness study
//! ([`SemiActiveDamping`], docs/design.md#13-robustness-and-real-time-alternatives) built on it.

use crate::simulation::controller::{Controller, Measurement, SeatCommand};
use crate::simulation::seat::SemiActiveDamping;

/// A constant stiffness c₀ and the damping d₀, modulated by a semi-active law when one is given.
#[derive(Clone, Debug, PartialEq)]
pub struct DampingLaw {
    name: String,
    stiffness: f64,
    damping: f64,
    law: Option<SemiActiveDamping>,
}

impl DampingLaw {
    /// The passive seat (c₀, d₀).
    pub fn passive(stiffness: f64, damping: f64) -> Self {
        Self {
            name: "passive".into(),
            stiffness,
            damping,
            law: None,
        }
    }

    /// The law `law` on the passive seat (c₀, d₀), named `name` in the tables.
    pub fn semi_active(name: &str, stiffness: f64, damping: f64, law: SemiActiveDamping) -> Self {
        Self {
            name: name.into(),
            stiffness,
            damping,
            law: Some(law),
        }
    }
}

impl Controller for DampingLaw {
    fn name(&self) -> &str {
        &self.name
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        let damping = self.law.map_or(self.damping, |law| {
            law.damping(self.damping, m.seat_velocity, m.relative_velocity)
        });
        SeatCommand {
            stiffness: self.stiffness,
            damping,
        }
    }
}
