//! The sampled seat-controller interface (docs/control.md#the-sampled-interface): a stateful
//! controller is called once per control period T_c with what the seat's sensors give it and
//! returns the seat's (c, d), which the simulation clips to the bounds, holds until the next
//! sample and realises through a first-order actuator lag. It never sees the simulation's
//! state, only its [`Measurement`]. The end stops, a force element of the seat, are
//! [`EndStops`] (the vehicle's data, re-exported here).

use serde::{Deserialize, Serialize};

pub use crate::model::elements::EndStops;

/// What a controller is given at one sample (time t_k = k·T_c). Every field is the value at
/// t_k, never later.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a> {
    /// Time t_k, s.
    pub time: f64,
    /// Vehicle forward speed, m/s.
    pub speed: f64,
    /// Seat travel z relative to the cabin, m (0 at the level-controlled static position).
    pub travel: f64,
    /// Seat relative velocity ż, m/s.
    pub relative_velocity: f64,
    /// Absolute vertical velocity of the seat origin, m/s.
    pub seat_velocity: f64,
    /// Absolute vertical acceleration of the seat origin (the criteria's signal), m/s².
    pub seat_acceleration: f64,
    /// Vertical acceleration of the cabin floor under the seat, m/s².
    pub floor_acceleration: f64,
    /// Road preview: heights of the road, m, at distances `i · preview_spacing` ahead of the
    /// front axle's contact points (i = 0, 1, …; the mean of the two front wheels' tracks),
    /// with the look-ahead sensor's noise added. Empty without a preview sensor.
    pub preview: &'a [f64],
    /// Spacing of the preview samples, m.
    pub preview_spacing: f64,
}

/// The seat's commanded stiffness c (N/m) and damping d (N·s/m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeatCommand {
    /// Stiffness c, N/m.
    pub stiffness: f64,
    /// Damping d, N·s/m.
    pub damping: f64,
}

/// A seat controller on the sampled interface: an immutable description plus its own scratch
/// state, stepped once per control period. `command` must not allocate once the controller
/// is built (the simulation's step loop allocates nothing).
pub trait Controller: Send {
    /// The controller's name as the tables write it (`passive`, `skyhook`, `mpc`, …).
    fn name(&self) -> &str;
    /// Clears the controller's state before a run.
    fn reset(&mut self) {}
    /// The command for the period that starts at `m.time`.
    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand;
    /// Told, after `command`, that `applied` went to the actuator in place of its own
    /// command (a teacher labelling another controller's run: imitation learning with
    /// dataset aggregation). Controllers whose state follows their own commands update it;
    /// the default ignores it.
    fn applied(&mut self, _applied: SeatCommand) {}
}
