//! What the control benches share: the measurement on the smooth bump's preview.

use seatopt::simulation::controller::Measurement;
use seatopt::simulation::road::BumpShape;

/// The measurement at time `t` (s) at `speed` (m/s) on the smooth bump 1 m ahead at t = 0,
/// its preview written into `preview` (0.05 m spacing), a seat 1 cm down.
pub fn measurement<'a>(t: f64, speed: f64, preview: &'a mut Vec<f64>) -> Measurement<'a> {
    let bump = BumpShape::smooth();
    for (i, p) in preview.iter_mut().enumerate() {
        *p = bump.height_at(speed * t + i as f64 * 0.05 - 1.0);
    }
    Measurement {
        time: t,
        speed,
        travel: -0.01,
        relative_velocity: 0.05,
        seat_velocity: 0.02,
        seat_acceleration: 0.5,
        floor_acceleration: 1.0,
        preview,
        preview_spacing: 0.05,
    }
}
