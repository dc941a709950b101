//! Time-varying seat stiffness c(t) and damping d(t): linear splines through nodes (paper eq. 13,
//! docs/design.md#7-decision-variables-and-penalties), optionally modulated by a causal semi-active
//! damping law (docs/design.md#13-robustness-and-real-time-alternatives).

use serde::{Deserialize, Serialize};

/// Seat stiffness and damping as piecewise-linear functions of time.
///
/// Through the nodes (t_i, c_i) and (t_i, d_i); held at the first node's value before t_1
/// and at the last node's value after t_n. Evaluation allocates nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct SeatSchedule {
    node_times: Vec<f64>,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
    semi_active: Option<SemiActiveDamping>,
}

impl SeatSchedule {
    /// Constant stiffness `c` (N/m) and damping `d` (N·s/m).
    pub fn constant(stiffness: f64, damping: f64) -> Self {
        Self {
            node_times: vec![0.0],
            stiffness: vec![stiffness],
            damping: vec![damping],
            semi_active: None,
        }
    }

    /// Splines through the given nodes; times must be strictly increasing and all values finite.
    pub fn from_nodes(
        node_times: Vec<f64>,
        stiffness: Vec<f64>,
        damping: Vec<f64>,
    ) -> Result<Self, String> {
        if node_times.is_empty() {
            return Err("a seat schedule needs at least one node".into());
        }
        if stiffness.len() != node_times.len() || damping.len() != node_times.len() {
            return Err(format!(
                "{} node times but {} stiffness and {} damping values",
                node_times.len(),
                stiffness.len(),
                damping.len()
            ));
        }
        if node_times.windows(2).any(|w| w[1] <= w[0] || w[1].is_nan()) {
            return Err("node times must be strictly increasing".into());
        }
        if node_times
            .iter()
            .chain(&stiffness)
            .chain(&damping)
            .any(|v| !v.is_finite())
        {
            return Err("seat schedule values must be finite".into());
        }
        Ok(Self {
            node_times,
            stiffness,
            damping,
            semi_active: None,
        })
    }

    /// Node times t_i, s.
    pub fn node_times(&self) -> &[f64] {
        &self.node_times
    }

    /// Stiffness c(t), N/m.
    pub fn stiffness(&self, t: f64) -> f64 {
        interpolate(&self.node_times, &self.stiffness, t)
    }

    /// Damping d(t), N·s/m (of the schedule, before any semi-active law).
    pub fn damping(&self, t: f64) -> f64 {
        interpolate(&self.node_times, &self.damping, t)
    }

    /// This schedule with the semi-active law `law` modulating its damping.
    pub fn with_semi_active(mut self, law: SemiActiveDamping) -> Self {
        self.semi_active = Some(law);
        self
    }

    /// The semi-active law, if any.
    pub fn semi_active(&self) -> Option<&SemiActiveDamping> {
        self.semi_active.as_ref()
    }
}

/// A causal semi-active damping law built on a passive seat
/// (docs/design.md#13-robustness-and-real-time-alternatives): the damper realises, as far as its
/// bounds allow, the force of the passive damper d₀ plus a skyhook term on the seat's absolute
/// vertical velocity v_s and a groundhook term on the velocity of the cabin floor under it, v_b =
/// v_s − v_r (v_r = ż, the seat's velocity relative to the cabin):
///
///   F* = −d₀·v_r − g_sky·v_s + g_ground·v_b,   d = clip(F* / (−v_r), d_min, d_max)
///      = clip(d₀ + (g_sky·v_s − g_ground·v_b) / v_r, d_min, d_max)   (d = d₀ at v_r = 0).
///
/// Skyhook: g_ground = 0; groundhook: g_sky = 0; hybrid: both. With both gains zero the law
/// gives d₀ exactly, i.e. the passive seat. The damper force −d·v_r stays continuous where
/// v_r changes sign (d switches between its bounds there, multiplied by v_r → 0).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SemiActiveDamping {
    /// Skyhook gain g_sky, N·s/m.
    pub sky_gain: f64,
    /// Groundhook gain g_ground, N·s/m.
    pub ground_gain: f64,
    /// Damping bounds (d_min, d_max), N·s/m.
    pub bounds: (f64, f64),
}

impl SemiActiveDamping {
    /// The damping d for the passive value `d0`, the seat's absolute vertical velocity
    /// `seat_velocity` and its velocity relative to the cabin `relative_velocity`, m/s.
    pub fn damping(&self, d0: f64, seat_velocity: f64, relative_velocity: f64) -> f64 {
        if relative_velocity == 0.0 {
            return d0;
        }
        let base_velocity = seat_velocity - relative_velocity;
        let extra =
            (self.sky_gain * seat_velocity - self.ground_gain * base_velocity) / relative_velocity;
        (d0 + extra).clamp(self.bounds.0, self.bounds.1)
    }
}

/// Linear interpolation through (t_i, v_i), constant outside [t_1, t_n].
fn interpolate(times: &[f64], values: &[f64], t: f64) -> f64 {
    let n = times.len();
    if t <= times[0] {
        return values[0];
    }
    if t >= times[n - 1] {
        return values[n - 1];
    }
    // First index with times[k] > t; k >= 1 here.
    let k = times.partition_point(|&tk| tk <= t);
    let (t0, t1) = (times[k - 1], times[k]);
    let s = (t - t0) / (t1 - t0);
    values[k - 1] + s * (values[k] - values[k - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spline_holds_then_interpolates() {
        let s = SeatSchedule::from_nodes(
            vec![0.2, 0.4, 0.6],
            vec![1e4, 3e4, 2e4],
            vec![100.0, 300.0, 200.0],
        )
        .unwrap();
        assert_eq!(s.stiffness(0.0), 1e4);
        assert_eq!(s.stiffness(0.2), 1e4);
        assert!((s.stiffness(0.3) - 2e4).abs() < 1e-9);
        assert!((s.damping(0.5) - 250.0).abs() < 1e-9);
        assert_eq!(s.damping(0.6), 200.0);
        assert_eq!(s.damping(5.0), 200.0);
    }

    #[test]
    fn semi_active_law_by_hand() {
        let law = SemiActiveDamping {
            sky_gain: 2000.0,
            ground_gain: 0.0,
            bounds: (10.0, 4000.0),
        };
        // v_s = 0.1, v_r = 0.2: d = 1000 + 2000·0.1/0.2 = 2000.
        assert_eq!(law.damping(1000.0, 0.1, 0.2), 2000.0);
        // Opposite signs: 1000 − 2000 clipped to d_min.
        assert_eq!(law.damping(1000.0, -0.1, 0.2), 10.0);
        assert_eq!(law.damping(1000.0, 0.3, 0.0), 1000.0);
        // Groundhook: v_b = 0.1 − 0.2 = −0.1; d = 1000 − 500·(−0.1)/0.2 = 1250.
        let ground = SemiActiveDamping {
            sky_gain: 0.0,
            ground_gain: 500.0,
            ..law
        };
        assert_eq!(ground.damping(1000.0, 0.1, 0.2), 1250.0);
        // Zero gains: the passive value, whatever the velocities.
        let zero = SemiActiveDamping {
            sky_gain: 0.0,
            ground_gain: 0.0,
            ..law
        };
        assert_eq!(zero.damping(1234.5, -0.7, 1e-9), 1234.5);
    }

    #[test]
    fn rejects_bad_nodes() {
        assert!(SeatSchedule::from_nodes(vec![0.2, 0.2], vec![1.0; 2], vec![1.0; 2]).is_err());
        assert!(SeatSchedule::from_nodes(vec![0.2], vec![f64::NAN], vec![1.0]).is_err());
        assert!(SeatSchedule::from_nodes(vec![0.2, 0.4], vec![1.0], vec![1.0; 2]).is_err());
    }
}
