//! A prepared manoeuvre's vehicle, initial state and time grid driven over any road surface (e.g.
//! the ISO 8608 two-track road of docs/design.md#13-robustness-and-real-time-alternatives) instead
//! of its own profile.

use std::time::Instant;

use super::manoeuvre::{Manoeuvre, Run};
use super::road::RoadSurface;
use super::seat::SeatSchedule;
use super::signals::Signals;
use super::vehicle::VehicleDynamics;
use crate::error::SimulationError;

/// Simulates `manoeuvre`'s vehicle from its initial state over `road` with the seat `seat`,
/// with the manoeuvre's integrator (an error if its step is beyond its stability limit).
///
/// The initial state was solved on a flat road, so `road` should be flat under the tyres at
/// t = 0 (as an ISO 8608 road before its start is).
pub fn simulate_on_road<R: RoadSurface + ?Sized>(
    manoeuvre: &Manoeuvre<'_>,
    road: &R,
    seat: &SeatSchedule,
) -> Result<Run, SimulationError> {
    let cpu = cpu_time::ThreadTime::now();
    let wall = Instant::now();
    let model = manoeuvre.model;
    let mut d = VehicleDynamics::new(model, road, seat.clone(), manoeuvre.initial.seat_preload);
    let mut y = manoeuvre.initial.y.clone();
    let mut signals = Signals {
        names: manoeuvre.signal_names().to_vec(),
        data: Vec::new(),
    };
    manoeuvre.integrate(&mut d, 0, &mut y, &mut signals, |_, _| {})?;
    Ok(Run {
        signals,
        cpu_seconds: cpu.elapsed().as_secs_f64(),
        wall_seconds: wall.elapsed().as_secs_f64(),
    })
}
