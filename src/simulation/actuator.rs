//! The seat's actuator on the sampled interface (docs/control.md#the-sampled-interface): the
//! commanded (c, d), held over a control period, realised through a first-order lag whose
//! solution over the period is exact, so every stage of an integration step sees the value at
//! its own time.

use super::controller::SeatCommand;

/// A first-order actuator within one control period: from the value `start` it had at the
/// period's start `start_time`, the realised value follows
///
///   s(t) = start + (target − start)·(1 − e^(−(t − start_time)/τ)),
///
/// the exact solution of τ ṡ = target − s with the command held. τ = 0: the command at once.
/// Written so that s(start_time) is `start` and a held command (target = start) stays at it,
/// both bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator {
    /// Time constant τ, s (0: no lag).
    pub time_constant: f64,
    /// Start of the current period, s.
    pub start_time: f64,
    /// The realised value at `start_time`.
    pub start: SeatCommand,
    /// The command held over the period.
    pub target: SeatCommand,
}

impl Actuator {
    /// An actuator with time constant `time_constant` at rest at `value`.
    pub fn at_rest(time_constant: f64, value: SeatCommand) -> Self {
        Self {
            time_constant,
            start_time: 0.0,
            start: value,
            target: value,
        }
    }

    /// The fraction of the step from `start` to `target` reached at time t ≥ start_time.
    fn reached(&self, t: f64) -> f64 {
        if self.time_constant == 0.0 {
            return 1.0;
        }
        -(-(t - self.start_time) / self.time_constant).exp_m1()
    }

    /// The realised (c, d) at time `t` (within the current period).
    pub fn realised(&self, t: f64) -> SeatCommand {
        let s = self.reached(t);
        SeatCommand {
            stiffness: self.start.stiffness + (self.target.stiffness - self.start.stiffness) * s,
            damping: self.start.damping + (self.target.damping - self.start.damping) * s,
        }
    }

    /// Starts a period at `t` with the command `target`, from the value realised at `t`.
    pub fn command(&mut self, t: f64, target: SeatCommand) {
        self.start = self.realised(t);
        self.start_time = t;
        self.target = target;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: SeatCommand = SeatCommand {
        stiffness: 9e4,
        damping: 1500.0,
    };
    const B: SeatCommand = SeatCommand {
        stiffness: 3e4,
        damping: 500.0,
    };

    #[test]
    fn the_lag_is_the_exact_first_order_response() {
        let tau = 0.01;
        let mut act = Actuator::at_rest(tau, A);
        assert_eq!(act.realised(0.3), A);
        act.command(0.1, B);
        assert_eq!(act.realised(0.1), A);
        // One time constant: 1 − 1/e of the step.
        let r = act.realised(0.1 + tau);
        let expected = A.damping + (B.damping - A.damping) * (1.0 - (-1.0f64).exp());
        assert!((r.damping - expected).abs() < 1e-9, "{r:?}");
        // The response solves τ ṡ = target − s: a central difference at t = 0.107.
        let (t, dt) = (0.107, 1e-6);
        let rate = (act.realised(t + dt).stiffness - act.realised(t - dt).stiffness) / (2.0 * dt);
        let residual = tau * rate - (B.stiffness - act.realised(t).stiffness);
        assert!(residual.abs() < 1e-3, "{residual}");
        // A new period starts where the old one ended, bit for bit.
        let end = act.realised(0.105);
        act.command(0.105, A);
        assert_eq!(act.realised(0.105), end);
    }

    #[test]
    fn without_lag_the_command_acts_at_once_and_a_held_command_stays() {
        let mut act = Actuator::at_rest(0.0, A);
        act.command(0.2, B);
        assert_eq!(act.realised(0.2), B);
        let mut held = Actuator::at_rest(0.01, B);
        held.command(0.005, B);
        assert_eq!(held.realised(0.0071), B);
    }
}
