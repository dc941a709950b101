//! The existing seat designs as controllers on the sampled interface
//! (docs/control.md#the-sampled-interface): passive, the time and distance schedules, and the
//! skyhook, groundhook and hybrid semi-active laws, built by name from one [`LawDesign`]. The
//! paper's cases keep their continuous schedules applied directly; these are for runs where
//! every design goes through the same sampling and actuator.

use crate::simulation::controller::{Controller, Measurement, SeatCommand};
use crate::simulation::seat::{SeatSchedule, SemiActiveDamping};

/// The names [`by_name`] builds, in table order.
pub const NAMES: [&str; 6] = [
    "passive",
    "time-schedule",
    "distance-schedule",
    "skyhook",
    "groundhook",
    "hybrid",
];

/// What the named controllers are built from: the designs of one design case.
#[derive(Clone, Debug, PartialEq)]
pub struct LawDesign {
    /// The passive seat (c₀, d₀), N/m and N·s/m; the semi-active laws modulate d₀.
    pub passive: SeatCommand,
    /// The time schedule c(t), d(t) of the design case (for the two schedules).
    pub schedule: Option<SeatSchedule>,
    /// When the front wheels reach the bump's leading edge in the schedule's design case, s
    /// (bump distance / design speed: 0.36 s for 1 m at 10 km/h).
    pub design_arrival: f64,
    /// The design case's speed, m/s.
    pub design_speed: f64,
    /// Skyhook gain g_sky, N·s/m.
    pub skyhook: f64,
    /// Groundhook gain g_ground, N·s/m.
    pub groundhook: f64,
    /// Hybrid gains (g_sky, g_ground), N·s/m.
    pub hybrid: (f64, f64),
    /// Damping bounds of the semi-active laws, N·s/m.
    pub damping_bounds: (f64, f64),
}

/// The controller named `name` ([`NAMES`]) from `design`; an error names the unknown name or
/// what the design lacks.
pub fn by_name(name: &str, design: &LawDesign) -> Result<Box<dyn Controller>, String> {
    let schedule = || {
        design
            .schedule
            .clone()
            .ok_or_else(|| format!("controller '{name}' needs a time schedule"))
    };
    let semi = |sky_gain: f64, ground_gain: f64, name: &'static str| -> Box<dyn Controller> {
        Box::new(SemiActive {
            name,
            passive: design.passive,
            law: SemiActiveDamping {
                sky_gain,
                ground_gain,
                bounds: design.damping_bounds,
            },
        })
    };
    Ok(match name {
        "passive" => Box::new(Passive(design.passive)),
        "time-schedule" => Box::new(TimeSchedule(schedule()?)),
        "distance-schedule" => Box::new(DistanceSchedule::new(
            schedule()?,
            design.design_arrival,
            design.design_speed,
        )?),
        "skyhook" => semi(design.skyhook, 0.0, "skyhook"),
        "groundhook" => semi(0.0, design.groundhook, "groundhook"),
        "hybrid" => semi(design.hybrid.0, design.hybrid.1, "hybrid"),
        _ => {
            return Err(format!(
                "controller '{name}': expected one of {}",
                NAMES.join(", ")
            ))
        }
    })
}

/// A constant (c, d): the passive seat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Passive(pub SeatCommand);

impl Controller for Passive {
    fn name(&self) -> &str {
        "passive"
    }

    fn command(&mut self, _m: &Measurement<'_>) -> SeatCommand {
        self.0
    }
}

/// A time schedule c(t), d(t) sampled at each t_k (open loop).
#[derive(Clone, Debug, PartialEq)]
pub struct TimeSchedule(pub SeatSchedule);

impl Controller for TimeSchedule {
    fn name(&self) -> &str {
        "time-schedule"
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        SeatCommand {
            stiffness: self.0.stiffness(m.time),
            damping: self.0.damping(m.time),
        }
    }
}

/// A semi-active law on the passive seat (c₀, d₀): c₀ and the law's damping from the measured
/// seat and relative velocities at t_k ([`SemiActiveDamping::damping`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SemiActive {
    /// The table name (`skyhook`, `groundhook`, `hybrid`).
    pub name: &'static str,
    /// The passive seat it modulates.
    pub passive: SeatCommand,
    /// The law.
    pub law: SemiActiveDamping,
}

impl Controller for SemiActive {
    fn name(&self) -> &str {
        self.name
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        SeatCommand {
            stiffness: self.passive.stiffness,
            damping: self
                .law
                .damping(self.passive.damping, m.seat_velocity, m.relative_velocity),
        }
    }
}

/// How far above the road under the front wheels the preview must see the road before the
/// distance schedule takes it for the bump, m.
pub const BUMP_TRIGGER_HEIGHT: f64 = 0.01;

/// The time schedule as a function of the distance travelled from the bump's leading edge:
/// the preview finds the edge (the first sample [`BUMP_TRIGGER_HEIGHT`] above the road under
/// the wheels, moved back to where the line through it and the next sample meets that road,
/// within one spacing), an odometer from the measured speed (trapezoidal between samples)
/// counts the distance s travelled past it, and the schedule is read at the design case's
/// time t_a + s / v₀. Before the edge is seen it holds the schedule's value at t = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct DistanceSchedule {
    schedule: SeatSchedule,
    design_arrival: f64,
    design_speed: f64,
    /// Distance past the leading edge, m (negative ahead of it); None until it is seen.
    past_edge: Option<f64>,
    last: Option<(f64, f64)>,
}

impl DistanceSchedule {
    /// The schedule of a design case whose wheels reached the edge at `design_arrival` (s) at
    /// `design_speed` (m/s, > 0).
    pub fn new(
        schedule: SeatSchedule,
        design_arrival: f64,
        design_speed: f64,
    ) -> Result<Self, String> {
        if !(design_speed.is_finite() && design_speed > 0.0 && design_arrival.is_finite()) {
            return Err(format!(
                "distance-schedule: design speed {design_speed} m/s and arrival \
                 {design_arrival} s must be finite, the speed > 0"
            ));
        }
        Ok(Self {
            schedule,
            design_arrival,
            design_speed,
            past_edge: None,
            last: None,
        })
    }

    /// The leading edge's distance ahead of the front wheels in the preview, m, if it shows.
    fn find_edge(m: &Measurement<'_>) -> Option<f64> {
        let p = m.preview;
        let ground = *p.first()?;
        let j = p.iter().position(|&h| h - ground > BUMP_TRIGGER_HEIGHT)?;
        let s = m.preview_spacing;
        let (h, next) = (p[j] - ground, p.get(j + 1).map(|&h| h - ground));
        let back = match next {
            Some(n) if n > h => h / (n - h) * s,
            _ => 0.0,
        };
        Some(j as f64 * s - back.clamp(0.0, s).min(j as f64 * s))
    }
}

impl Controller for DistanceSchedule {
    fn name(&self) -> &str {
        "distance-schedule"
    }

    fn reset(&mut self) {
        self.past_edge = None;
        self.last = None;
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        if let (Some(s), Some((t, v))) = (&mut self.past_edge, self.last) {
            *s += 0.5 * (v + m.speed) * (m.time - t);
        }
        if self.past_edge.is_none() {
            self.past_edge = Self::find_edge(m).map(|ahead| -ahead);
        }
        self.last = Some((m.time, m.speed));
        let t = match self.past_edge {
            Some(s) => self.design_arrival + s / self.design_speed,
            None => 0.0,
        };
        SeatCommand {
            stiffness: self.schedule.stiffness(t),
            damping: self.schedule.damping(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design() -> LawDesign {
        LawDesign {
            passive: SeatCommand {
                stiffness: 6e4,
                damping: 900.0,
            },
            schedule: Some(
                SeatSchedule::from_nodes(vec![0.2, 0.6], vec![2e4, 1e5], vec![200.0, 3000.0])
                    .unwrap(),
            ),
            design_arrival: 0.36,
            design_speed: 2.5,
            skyhook: 2000.0,
            groundhook: 500.0,
            hybrid: (1500.0, 300.0),
            damping_bounds: (10.0, 4000.0),
        }
    }

    fn measurement(time: f64, speed: f64, preview: &[f64]) -> Measurement<'_> {
        Measurement {
            time,
            speed,
            travel: 0.0,
            relative_velocity: 0.2,
            seat_velocity: 0.1,
            seat_acceleration: 0.0,
            floor_acceleration: 0.0,
            preview,
            preview_spacing: 0.05,
        }
    }

    #[test]
    fn every_name_builds_its_controller_and_others_are_refused() {
        let d = design();
        for name in NAMES {
            assert_eq!(by_name(name, &d).unwrap().name(), name);
        }
        let e = by_name("lqr", &d).err().unwrap();
        assert!(e.contains("'lqr'") && e.contains("skyhook"), "{e}");
        let without = LawDesign {
            schedule: None,
            ..d
        };
        assert!(by_name("time-schedule", &without).is_err());
        assert!(by_name("passive", &without).is_ok());
    }

    #[test]
    fn the_laws_give_their_hand_computed_commands() {
        let d = design();
        let m = measurement(0.4, 2.5, &[]);
        // Skyhook: d = 900 + 2000·0.1/0.2 = 1900; groundhook: v_b = −0.1, 900 + 500·0.1/0.2.
        let sky = by_name("skyhook", &d).unwrap().command(&m);
        assert_eq!((sky.stiffness, sky.damping), (6e4, 1900.0));
        let ground = by_name("groundhook", &d).unwrap().command(&m);
        assert_eq!(ground.damping, 1150.0);
        // Hybrid: 900 + (1500·0.1 + 300·0.1)/0.2 = 1800.
        assert!((by_name("hybrid", &d).unwrap().command(&m).damping - 1800.0).abs() < 1e-9);
        // Time schedule at 0.4 s: halfway between the nodes.
        let t = by_name("time-schedule", &d).unwrap().command(&m);
        assert!((t.stiffness - 6e4).abs() < 1e-6 && (t.damping - 1600.0).abs() < 1e-9);
        assert_eq!(by_name("passive", &d).unwrap().command(&m), d.passive);
    }

    #[test]
    fn the_distance_schedule_finds_the_edge_and_counts_the_distance_past_it() {
        let d = design();
        let mut c = by_name("distance-schedule", &d).unwrap();
        // A ramp rising 0.1 m per 0.05 m from 1.0 m ahead: the edge, 1.0 m, is found.
        let preview: Vec<f64> = (0..41)
            .map(|i| (0.1 * (i as f64 - 20.0)).max(0.0))
            .collect();
        // At t = 0, 1 m ahead: design time 0.36 − 1/2.5 = −0.04 s, the first node's values.
        let first = c.command(&measurement(0.0, 2.0, &preview));
        assert_eq!(first.damping, 200.0);
        // 0.5 s at 2 m/s later: 1 m travelled, at the edge: design time 0.36 s.
        let _ = c.command(&measurement(0.25, 2.0, &preview));
        let at = c.command(&measurement(0.5, 2.0, &preview));
        assert!((at.damping - (200.0 + 2800.0 * 0.4)).abs() < 1e-6, "{at:?}");
        // A reset forgets the edge: without a bump in view it holds the value at t = 0.
        c.reset();
        let flat = vec![0.0; 41];
        assert_eq!(c.command(&measurement(0.5, 2.0, &flat)).damping, 200.0);
    }
}
