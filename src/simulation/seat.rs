//! Time-varying seat stiffness c(t) and damping d(t): linear splines through nodes (paper eq. 13, DESIGN §7).

/// Seat stiffness and damping as piecewise-linear functions of time.
///
/// Through the nodes (t_i, c_i) and (t_i, d_i); held at the first node's value before t_1
/// and at the last node's value after t_n. Evaluation allocates nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct SeatSchedule {
    node_times: Vec<f64>,
    stiffness: Vec<f64>,
    damping: Vec<f64>,
}

impl SeatSchedule {
    /// Constant stiffness `c` (N/m) and damping `d` (N·s/m).
    pub fn constant(stiffness: f64, damping: f64) -> Self {
        Self {
            node_times: vec![0.0],
            stiffness: vec![stiffness],
            damping: vec![damping],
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

    /// Damping d(t), N·s/m.
    pub fn damping(&self, t: f64) -> f64 {
        interpolate(&self.node_times, &self.damping, t)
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
    fn rejects_bad_nodes() {
        assert!(SeatSchedule::from_nodes(vec![0.2, 0.2], vec![1.0; 2], vec![1.0; 2]).is_err());
        assert!(SeatSchedule::from_nodes(vec![0.2], vec![f64::NAN], vec![1.0]).is_err());
        assert!(SeatSchedule::from_nodes(vec![0.2, 0.4], vec![1.0], vec![1.0; 2]).is_err());
    }
}
