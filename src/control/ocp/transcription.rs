//! The fine-resolution optimal-control problem of the semi-active seat
//! (docs/design.md#7-decision-variables-and-penalties, #8-criteria,
//! #12-multi-fidelity-optimisation; the paper's eq. 12–17, 22), transcribed directly on the
//! seat-decoupled model: the node values of c(t), d(t) (a d3 schedule with any n_d), the seat
//! states (z_k, ż_k) at every step and the seat acceleration a_k as variables; the RK4 step map of
//! [`DecoupledSeat::simulate`] as the collocation constraints; the criterion in its exact convex
//! form of a (sum of the k largest lobe peaks, squared for Ω1, as `peak_model`; Ω2's ℓ4 norm by
//! second-order cones as `scp_model`).
//!
//! The step map s_{k+1} = Φ_k(s_k, cd(t_k), cd(t_k + h/2), cd(t_{k+1})) is the decoupled
//! model's classical RK4 with the floor terms at the half steps; it is bilinear in controls
//! and states through z̈ = (F₀ − c z − d ż + F_stop(z))/m + u − κ z (F_stop: the seat's end
//! stops, when the model has them, zero inside their travel), and so is the output
//! a_k = a_Q,z + z̈ e_z + 2 ż ė_z + z ë_z. Each convex subproblem linearises Φ_k and a_k
//! exactly (forward tangents through the four stages) about a trajectory that
//! [`DecoupledSeat::simulate`] integrated, so the constraints are the integrator's own and
//! the iterates stay dynamically feasible (a trial is re-simulated, never taken from the
//! subproblem's states).

use nalgebra::{Matrix2, SMatrix};

use super::controls::{Controls, Lag};
use crate::objective::variables::{DecisionVariables, VariableSet};
use crate::objective::{CriterionForm, Scoring};
use crate::simulation::decoupled_seat::{DecoupledSeat, SeatOutput};

/// Derivatives of a state with respect to (z_k, ż_k, c₀, d₀, c_½, d_½, c₁, d₁).
type Tangent = SMatrix<f64, 2, 8>;

/// A half-step control sample as a combination of node values: (node, weight) pairs.
type Stencil = [(usize, f64); 2];

/// The problem on one recorded floor motion: model, correction, variables and criterion.
pub struct Transcription<'a> {
    pub(super) seat: &'a DecoupledSeat,
    pub(super) output: SeatOutput,
    correction: &'a [f64],
    pub(super) variables: &'a DecisionVariables,
    pub(super) scoring: &'a Scoring,
    pub(super) form: CriterionForm,
    stencils: Vec<Stencil>,
    pub(super) lag: Option<Lag>,
    pub(super) travel: Option<TravelBound<'a>>,
    bounds: (Vec<f64>, Vec<f64>),
}

/// The travel bound |z_k − z_0 + δz_k| ≤ `max_travel` at every step, as the exact ℓ∞ penalty
/// `penalty` · max(0, max_k |z_k − z_0 + δz_k| − `max_travel`) added to the criterion (exact
/// once `penalty` exceeds the bound's multiplier: e.g. 100 f / `max_travel`).
#[derive(Clone, Copy, Debug)]
pub struct TravelBound<'a> {
    /// The largest admissible travel z_max, m (e.g. the end stops' free travel).
    pub max_travel: f64,
    /// The zeroth-order correction δz_k (full − decoupled travel at the anchor), per step;
    /// empty for none.
    pub correction: &'a [f64],
    /// Penalty weight, criterion units per metre beyond `max_travel`.
    pub penalty: f64,
}

/// A dynamically feasible point: controls, the states and signal they give, the criterion.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Decision variables: node values, or commands for lagged controls (d3 layout:
    /// damping then stiffness).
    pub x: Vec<f64>,
    /// The realised node values of the schedule (d3 layout; `x` itself for node controls).
    pub nodes: Vec<f64>,
    /// (z, ż) at every step.
    pub states: Vec<[f64; 2]>,
    /// Corrected seat acceleration at every step, m/s².
    pub signal: Vec<f64>,
    /// The criterion of `signal`.
    pub criterion: f64,
    /// The largest corrected travel max_k |z_k − z_0 + δz_k|, m.
    pub travel: f64,
    /// The criterion plus the travel bound's penalty (the criterion without a bound).
    pub value: f64,
}

/// The exact linearisation of the transcription about a trajectory.
pub struct Linearised {
    /// Per step: ∂s_{k+1}/∂s_k and ∂s_{k+1}/∂(c₀, d₀, c_½, d_½, c₁, d₁).
    pub(super) steps: Vec<(Matrix2<f64>, SMatrix<f64, 2, 6>)>,
    /// Per sample: ∂a_k/∂(z, ż) and ∂a_k/∂(c, d) at t_k.
    pub(super) outputs: Vec<([f64; 2], [f64; 2])>,
}

impl<'a> Transcription<'a> {
    /// The problem on `seat` (signal `output` plus the per-sample `correction`), d3
    /// `variables`, scored by `scoring` with `form`.
    pub fn new(
        seat: &'a DecoupledSeat,
        output: SeatOutput,
        correction: &'a [f64],
        variables: &'a DecisionVariables,
        (scoring, form): (&'a Scoring, CriterionForm),
    ) -> Result<Self, String> {
        if variables.set() != VariableSet::D3 {
            return Err(format!(
                "the transcription needs d3 variables, not {}",
                variables.set()
            ));
        }
        if correction.len() != seat.grid.steps + 1 {
            return Err(format!(
                "correction has {} samples, the grid {}",
                correction.len(),
                seat.grid.steps + 1
            ));
        }
        let stencils = (0..=2 * seat.grid.steps)
            .map(|i| stencil(variables.node_times(), i as f64 * 0.5 * seat.grid.step))
            .collect();
        Ok(Transcription {
            seat,
            output,
            correction,
            variables,
            scoring,
            form,
            stencils,
            lag: None,
            travel: None,
            bounds: (
                variables.lower_bounds().to_vec(),
                variables.upper_bounds().to_vec(),
            ),
        })
    }

    /// With the decision variables `controls` (node values by default).
    pub fn with_controls(mut self, controls: Controls) -> Result<Self, String> {
        self.lag = match controls {
            Controls::Nodes => None,
            Controls::Lagged { period_steps, tau } => Some(Lag::new(
                (period_steps, tau),
                self.seat.grid.steps,
                self.seat.grid.step,
                self.variables.node_times().len(),
            )?),
        };
        let (lo, hi) = (self.variables.lower_bounds(), self.variables.upper_bounds());
        self.bounds = match &self.lag {
            None => (lo.to_vec(), hi.to_vec()),
            Some(lag) => {
                let n = self.variables.node_times().len();
                let per = |v: &[f64]| {
                    let mut b = vec![v[0]; lag.commands];
                    b.extend(std::iter::repeat_n(v[n], lag.commands));
                    b
                };
                (per(lo), per(hi))
            }
        };
        Ok(self)
    }

    /// With the travel bound `bound` (none by default).
    pub fn with_travel_bound(mut self, bound: TravelBound<'a>) -> Result<Self, String> {
        let n = self.seat.grid.steps + 1;
        if !bound.correction.is_empty() && bound.correction.len() != n {
            return Err(format!(
                "the travel correction has {} samples, the grid {n}",
                bound.correction.len()
            ));
        }
        if !(bound.max_travel > 0.0 && bound.penalty >= 0.0) {
            return Err(format!(
                "travel bound {} m with penalty {}: need a positive bound, a penalty >= 0",
                bound.max_travel, bound.penalty
            ));
        }
        self.travel = Some(bound);
        Ok(self)
    }

    /// Number of decision variables.
    pub fn dimension(&self) -> usize {
        self.bounds.0.len()
    }

    /// Lower bounds of the decision variables.
    pub fn lower_bounds(&self) -> &[f64] {
        &self.bounds.0
    }

    /// Upper bounds of the decision variables.
    pub fn upper_bounds(&self) -> &[f64] {
        &self.bounds.1
    }

    /// The realised node values (d3 layout) of decision variables `x`.
    pub fn nodes(&self, x: &[f64]) -> Vec<f64> {
        match &self.lag {
            None => x.to_vec(),
            Some(lag) => lag.realise(x),
        }
    }

    /// The criterion of a signal.
    pub fn criterion(&self, a: &[f64]) -> f64 {
        self.form
            .evaluate(a, self.scoring.weights(), &self.scoring.extrema(a))
    }

    /// The schedule's d3 variables (the realised node values).
    pub fn variables(&self) -> &DecisionVariables {
        self.variables
    }

    /// Integrates the decoupled model (its own RK4) at decision variables `x`.
    pub fn trajectory(&self, x: &[f64]) -> Result<Trajectory, String> {
        if x.len() != self.dimension() {
            return Err(format!(
                "{} decision variables, the problem has {}",
                x.len(),
                self.dimension()
            ));
        }
        let nodes = self.nodes(x);
        let schedule = self.variables.schedule(&nodes)?;
        let run = self
            .seat
            .simulate(&schedule, self.output, 0, self.seat.initial);
        let signal: Vec<f64> = run
            .signal
            .iter()
            .zip(self.correction)
            .map(|(a, c)| a + c)
            .collect();
        let criterion = self.criterion(&signal);
        let travel = self.travel_of(&run.states, |k| run.states[k][0]);
        Ok(Trajectory {
            x: x.to_vec(),
            nodes,
            value: criterion + self.penalty(travel),
            criterion,
            travel,
            states: run.states,
            signal,
        })
    }

    /// max_k |z_k − z_0 + δz_k| with z_k = `z(k)`.
    pub(super) fn travel_of(&self, states: &[[f64; 2]], z: impl Fn(usize) -> f64) -> f64 {
        let dz = self.travel.map_or(&[][..], |b| b.correction);
        (0..states.len()).fold(0.0_f64, |m, k| {
            m.max((z(k) - states[0][0] + dz.get(k).copied().unwrap_or(0.0)).abs())
        })
    }

    /// The travel bound's penalty at travel `travel` (0 without a bound).
    pub(super) fn penalty(&self, travel: f64) -> f64 {
        self.travel
            .map_or(0.0, |b| b.penalty * (travel - b.max_travel).max(0.0))
    }

    /// [c, d] of half-step sample i at node values x.
    fn sample(&self, x: &[f64], i: usize) -> [f64; 2] {
        let n = self.variables.node_times().len();
        let mut cd = [0.0; 2];
        for &(j, w) in &self.stencils[i] {
            cd[0] += w * x[n + j];
            cd[1] += w * x[j];
        }
        cd
    }

    /// ṡ = (ż, z̈) for [c, d], floor terms u, κ and state s.
    fn rhs(&self, cd: [f64; 2], u: f64, kappa: f64, s: [f64; 2]) -> [f64; 2] {
        let inv_mass = 1.0 / self.seat.mass;
        let force =
            self.seat.preload - cd[0] * s[0] - cd[1] * s[1] + self.seat.end_stop_force(s[0]);
        [s[1], force * inv_mass + u - kappa * s[0]]
    }

    /// Tangent of ṡ: ∂ṡ = ∂f/∂s·ds + ∂f/∂(c, d) at columns `col`, `col + 1`.
    fn rhs_tangent(
        &self,
        cd: [f64; 2],
        kappa: f64,
        s: [f64; 2],
        ds: &Tangent,
        col: usize,
    ) -> Tangent {
        let inv_mass = 1.0 / self.seat.mass;
        let mut t = Tangent::zeros();
        t.set_row(0, &ds.row(1));
        let stiffness = cd[0] - self.seat.end_stop_slope(s[0]);
        let row = ds.row(0) * (-stiffness * inv_mass - kappa) + ds.row(1) * (-cd[1] * inv_mass);
        t.set_row(1, &row);
        t[(1, col)] -= s[0] * inv_mass;
        t[(1, col + 1)] -= s[1] * inv_mass;
        t
    }

    /// One RK4 step of the decoupled model from state s at step k with the control samples
    /// cd (t_k, t_k + h/2, t_{k+1}): the next state and its tangent.
    fn step_map(&self, k: usize, s: [f64; 2], cd: [[f64; 2]; 3]) -> ([f64; 2], Tangent) {
        let h = self.seat.grid.step;
        let [um, km] = self.seat.half_step_floor();
        let (u, kappa) = (&self.seat.floor[0], &self.seat.floor[1]);
        let mut ds = Tangent::zeros();
        ds[(0, 0)] = 1.0;
        ds[(1, 1)] = 1.0;
        let stage = |a: f64, kv: [f64; 2], dk: &Tangent| {
            ([s[0] + a * kv[0], s[1] + a * kv[1]], ds + dk * a)
        };
        let k1 = self.rhs(cd[0], u[k], kappa[k], s);
        let d1 = self.rhs_tangent(cd[0], kappa[k], s, &ds, 2);
        let (s2, ds2) = stage(0.5 * h, k1, &d1);
        let k2 = self.rhs(cd[1], um[k], km[k], s2);
        let d2 = self.rhs_tangent(cd[1], km[k], s2, &ds2, 4);
        let (s3, ds3) = stage(0.5 * h, k2, &d2);
        let k3 = self.rhs(cd[1], um[k], km[k], s3);
        let d3 = self.rhs_tangent(cd[1], km[k], s3, &ds3, 4);
        let (s4, ds4) = stage(h, k3, &d3);
        let k4 = self.rhs(cd[2], u[k + 1], kappa[k + 1], s4);
        let d4 = self.rhs_tangent(cd[2], kappa[k + 1], s4, &ds4, 6);
        let next = [0, 1].map(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        let tangent = ds + (d1 + d2 * 2.0 + d3 * 2.0 + d4) * (h / 6.0);
        (next, tangent)
    }

    /// The next state of the transcription's RK4 step k at the trajectory's controls (for
    /// the consistency check against [`DecoupledSeat::simulate`]).
    pub fn next_state(&self, traj: &Trajectory, k: usize) -> [f64; 2] {
        let cd = [0, 1, 2].map(|o| self.sample(&traj.nodes, 2 * k + o));
        self.step_map(k, traj.states[k], cd).0
    }

    /// ∂a_k/∂(z, ż) and ∂a_k/∂(c, d) at sample k.
    fn output_gradient(&self, k: usize, s: [f64; 2], cd: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let inv_mass = 1.0 / self.seat.mass;
        let kappa = self.seat.floor[1][k];
        let (ez, ez_dot, ez_ddot) = match self.output {
            SeatOutput::Relative => (1.0, 0.0, 0.0),
            SeatOutput::Absolute => {
                let f = &self.seat.floor;
                (f[3][k], f[4][k], f[5][k])
            }
        };
        let stiffness = cd[0] - self.seat.end_stop_slope(s[0]);
        (
            [
                ez * (-stiffness * inv_mass - kappa) + ez_ddot,
                -ez * cd[1] * inv_mass + 2.0 * ez_dot,
            ],
            [-ez * s[0] * inv_mass, -ez * s[1] * inv_mass],
        )
    }

    /// The exact linearisation of steps and outputs about `traj`.
    pub fn linearise(&self, traj: &Trajectory) -> Linearised {
        let steps = self.seat.grid.steps;
        let lin_steps = (0..steps)
            .map(|k| {
                let cd = [0, 1, 2].map(|o| self.sample(&traj.nodes, 2 * k + o));
                let (_, t) = self.step_map(k, traj.states[k], cd);
                (
                    t.fixed_view::<2, 2>(0, 0).into_owned(),
                    t.fixed_view::<2, 6>(0, 2).into_owned(),
                )
            })
            .collect();
        let outputs = (0..=steps)
            .map(|k| self.output_gradient(k, traj.states[k], self.sample(&traj.nodes, 2 * k)))
            .collect();
        Linearised {
            steps: lin_steps,
            outputs,
        }
    }

    /// Node-variable coefficients of Σ_o g_o·[c, d](sample i_o): merged (variable, value).
    pub(super) fn control_row(&self, terms: &[(usize, [f64; 2])]) -> Vec<(usize, f64)> {
        let n = self.variables.node_times().len();
        let mut row: Vec<(usize, f64)> = Vec::with_capacity(8);
        let mut add = |var: usize, v: f64| match row.iter_mut().find(|(j, _)| *j == var) {
            Some(e) => e.1 += v,
            None => row.push((var, v)),
        };
        for &(i, g) in terms {
            for &(j, w) in &self.stencils[i] {
                if w != 0.0 {
                    add(n + j, w * g[0]);
                    add(j, w * g[1]);
                }
            }
        }
        row
    }
}

/// The interpolation of the linear spline through `times` at t (held outside the nodes),
/// as [`crate::simulation::seat::SeatSchedule`] evaluates it.
fn stencil(times: &[f64], t: f64) -> Stencil {
    let last = times.len() - 1;
    if t <= times[0] {
        return [(0, 1.0), (0, 0.0)];
    }
    if t >= times[last] {
        return [(last, 1.0), (last, 0.0)];
    }
    let j = times.partition_point(|&ti| ti <= t) - 1;
    let r = (t - times[j]) / (times[j + 1] - times[j]);
    [(j, 1.0 - r), (j + 1, r)]
}
