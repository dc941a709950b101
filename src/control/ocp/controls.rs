//! The decision variables of the optimal-control problem and how they become the seat's
//! realised c(t), d(t): either the node values of a d3 linear-spline schedule themselves, or
//! commands held piecewise constant over a control period T_c and realised through a
//! first-order actuator lag ċ = (c_cmd − c)/τ (as a magnetorheological damper), whose exact
//! solution over each half step is linear in the commands.

use crate::optimise::scp_model::Conic;

/// How the decision variables become the schedule's node values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Controls {
    /// The decision variables are the d3 node values.
    Nodes,
    /// Commands (d3 layout: damping then stiffness), each held for `period_steps`
    /// integration steps from t = 0, realised through a first-order lag of time constant
    /// `tau` (s) that starts at rest at the first command. The d3 variables then need one
    /// node per half step (n_d = 2 × steps); the realised values there are exact.
    Lagged {
        /// Integration steps per control period.
        period_steps: usize,
        /// The actuator's time constant τ, s.
        tau: f64,
    },
}

impl Controls {
    /// Decision variables per parameter on a grid of `steps` steps with `n_d` nodes.
    pub fn per_parameter(&self, steps: usize, n_d: usize) -> usize {
        match *self {
            Controls::Nodes => n_d,
            Controls::Lagged { period_steps, .. } => steps.div_ceil(period_steps.max(1)),
        }
    }

    /// The realised node values (d3 layout) of decision variables `x` on a grid of `steps`
    /// steps of `step` s with `n_d` nodes per parameter.
    pub fn realise(
        &self,
        x: &[f64],
        (steps, step): (usize, f64),
        n_d: usize,
    ) -> Result<Vec<f64>, String> {
        let expected = 2 * self.per_parameter(steps, n_d);
        if x.len() != expected {
            return Err(format!(
                "{} decision variables, the controls have {expected}",
                x.len()
            ));
        }
        Ok(match *self {
            Controls::Nodes => x.to_vec(),
            Controls::Lagged { period_steps, tau } => {
                Lag::new((period_steps, tau), steps, step, n_d)?.realise(x)
            }
        })
    }
}

/// The lag's bookkeeping on one grid: commands per parameter, nodes per parameter, the
/// per-half-step decay α = exp(−h/(2τ)).
#[derive(Clone, Copy, Debug)]
pub(super) struct Lag {
    pub(super) commands: usize,
    pub(super) nodes: usize,
    pub(super) period_steps: usize,
    pub(super) alpha: f64,
}

impl Lag {
    /// The lag for `steps` integration steps of `step` s and `n_d` nodes per parameter.
    pub(super) fn new(
        (period_steps, tau): (usize, f64),
        steps: usize,
        step: f64,
        n_d: usize,
    ) -> Result<Lag, String> {
        if period_steps == 0 {
            return Err("the control period must span at least one step".into());
        }
        if !(tau > 0.0 && tau.is_finite()) {
            return Err(format!("the actuator time constant must be > 0, not {tau}"));
        }
        if n_d != 2 * steps {
            return Err(format!(
                "a lagged control needs one node per half step ({}), not {n_d}",
                2 * steps
            ));
        }
        Ok(Lag {
            commands: steps.div_ceil(period_steps),
            nodes: n_d,
            period_steps,
            alpha: (-0.5 * step / tau).exp(),
        })
    }

    /// The command that acts over the half step after node i − 1 (node i's update).
    fn command_of(&self, i: usize) -> usize {
        (i / (2 * self.period_steps)).min(self.commands - 1)
    }

    /// The realised node values (d3 layout) of commands `u` (d3 layout).
    pub(super) fn realise(&self, u: &[f64]) -> Vec<f64> {
        let mut x = Vec::with_capacity(2 * self.nodes);
        for p in 0..2 {
            let cmd = &u[p * self.commands..(p + 1) * self.commands];
            let mut r = cmd[0];
            x.push(r);
            for i in 1..self.nodes {
                r = self.alpha * r + (1.0 - self.alpha) * cmd[self.command_of(i)];
                x.push(r);
            }
        }
        x
    }

    /// The lag as equality rows on the scaled changes (node variables at `0..2·nodes`,
    /// commands from `first_command`; a node and its command share the parameter's scale):
    /// node₀ = cmd₀ and node_i = α node_{i−1} + (1 − α) cmd_{j(i)}. Returns the row count.
    pub(super) fn rows(&self, conic: &mut Conic, first_command: usize) -> usize {
        let a = self.alpha;
        for p in 0..2 {
            let (node, cmd) = (p * self.nodes, first_command + p * self.commands);
            conic.row([(node, 1.0), (cmd, -1.0)], 0.0);
            for i in 1..self.nodes {
                let j = cmd + self.command_of(i);
                conic.row([(node + i, 1.0), (node + i - 1, -a), (j, a - 1.0)], 0.0);
            }
        }
        2 * self.nodes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realised_values_follow_the_exact_lag() {
        // 8 steps of 1 ms, a command every 2 steps, τ = 3 ms: 16 nodes per parameter.
        let lag = Lag::new((2, 3e-3), 8, 1e-3, 16).unwrap();
        assert_eq!(lag.commands, 4);
        let u = [100.0, 400.0, 400.0, 10.0, 5e4, 5e4, 1e4, 1e4];
        let x = lag.realise(&u);
        // The exact response at node i (time (i + 1)·0.5 ms) of a piecewise-constant input
        // switching every 2 ms, from rest at the first command.
        let exact = |cmd: &[f64], t: f64| {
            let mut r = cmd[0];
            for (j, &c) in cmd.iter().enumerate() {
                let (t0, t1) = (j as f64 * 2e-3, (j as f64 + 1.0) * 2e-3);
                if t > t0 {
                    r = c + (r - c) * (-(t.min(t1) - t0) / 3e-3).exp();
                }
            }
            r
        };
        for i in 0..16 {
            let t = (i + 1) as f64 * 0.5e-3;
            assert!((x[i] - exact(&u[..4], t)).abs() < 1e-9, "damping node {i}");
            assert!(
                (x[16 + i] - exact(&u[4..], t)).abs() < 1e-6,
                "stiffness node {i}"
            );
        }
    }

    #[test]
    fn a_lag_needs_half_step_nodes() {
        assert!(Lag::new((4, 0.01), 100, 1.25e-3, 100).is_err());
        assert!(Lag::new((0, 0.01), 100, 1.25e-3, 200).is_err());
        assert!(Lag::new((4, 0.0), 100, 1.25e-3, 200).is_err());
    }
}
