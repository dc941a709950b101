//! The SEAT value of ISO 10326-1 (docs/design.md#16-what-seat-laboratories-measure): the seat
//! effective amplitude transmissibility, the W_k-weighted r.m.s. acceleration on the seat over
//! that on the floor under it, both from the same run (1 = no isolation, < 1 the seat isolates).

use super::iso2631::weighted_rms;
use crate::simulation::decoupled_seat::FLOOR_COLUMNS;
use crate::simulation::signals::{col, Signals};

/// Name of the column every full run records with the floor's vertical acceleration under the
/// seat origin (the SEAT value's denominator), m/s².
pub const FLOOR_ACCELERATION_COLUMN: &str = FLOOR_COLUMNS[2];

/// SEAT = a_w(seat) / a_w(floor) of the seat's and the floor's vertical accelerations (m/s²,
/// the same uniform step `dt`, s), both W_k-weighted from rest over the whole record; NaN when
/// the floor does not move (a_w(floor) = 0) or the two records differ in length.
pub fn seat_value(seat: &[f64], floor: &[f64], dt: f64) -> f64 {
    if seat.len() != floor.len() {
        return f64::NAN;
    }
    let floor_aw = weighted_rms(floor, dt);
    if floor_aw == 0.0 {
        return f64::NAN;
    }
    weighted_rms(seat, dt) / floor_aw
}

/// The SEAT value of a full run's own signals from row `first` on (the scored window): the seat
/// acceleration column over [`FLOOR_ACCELERATION_COLUMN`], on the run's uniform step. `None`
/// when the floor column is missing (a run without a decoupleable seat records zeros there: the
/// ratio is then NaN) or fewer than two rows remain.
pub fn seat_value_of_signals(signals: &Signals, first: usize) -> Option<f64> {
    let floor = signals.index(FLOOR_ACCELERATION_COLUMN)?;
    let rows = signals.rows();
    if rows < first + 2 {
        return None;
    }
    let dt = signals.get(1, col::TIME) - signals.get(0, col::TIME);
    let seat = signals.column(col::SEAT_ACC);
    let floor = signals.column(floor);
    Some(seat_value(&seat[first..], &floor[first..], dt))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::iso2631::wk_gain;
    use std::f64::consts::PI;

    /// A seat that moves as the floor scaled by k has SEAT = k (W_k is linear); a sinusoid's
    /// ratio is that of the amplitudes whatever the frequency.
    #[test]
    fn scaled_floor_motion_gives_the_scale() {
        let dt = 1e-3;
        let floor: Vec<f64> = (0..20_000)
            .map(|k| {
                (2.0 * PI * 3.0 * k as f64 * dt).sin()
                    + 0.3 * (2.0 * PI * 11.0 * k as f64 * dt).cos()
            })
            .collect();
        let seat: Vec<f64> = floor.iter().map(|a| 0.6 * a).collect();
        assert!((seat_value(&seat, &floor, dt) - 0.6).abs() < 1e-12);
        assert!(seat_value(&seat, &vec![0.0; floor.len()], dt).is_nan());
        assert!(seat_value(&seat[1..], &floor, dt).is_nan());
    }

    /// Floor at 8 Hz, seat at 2 Hz with the same amplitude: SEAT ≈ W_k(2)/W_k(8) (steady-state
    /// sinusoids, 40 s so the filter's start-up is negligible).
    #[test]
    fn different_frequencies_weigh_by_wk() {
        let dt = 1e-3;
        let n = 40_000;
        let sine = |f: f64| -> Vec<f64> {
            (0..n)
                .map(|k| (2.0 * PI * f * k as f64 * dt).sin())
                .collect()
        };
        let ratio = seat_value(&sine(2.0), &sine(8.0), dt);
        let expected = wk_gain(2.0) / wk_gain(8.0);
        assert!(
            (ratio / expected - 1.0).abs() < 5e-3,
            "{ratio} vs {expected}"
        );
    }
}
