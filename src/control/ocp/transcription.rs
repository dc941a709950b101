//! The fine-resolution optimal-control problem of the semi-active seat (DESIGN §7, §8, §12;
//! the paper's eq. 12–17, 22), transcribed directly on the seat-decoupled model: the node
//! values of c(t), d(t) (a d3 schedule with any n_d), the seat states (z_k, ż_k) at every
//! step and the seat acceleration a_k as variables; the RK4 step map of
//! [`DecoupledSeat::simulate`] as the collocation constraints; the criterion in its exact
//! convex form of a (sum of the k largest lobe peaks, squared for Ω1, as `peak_model`; Ω2's
//! ℓ4 norm by second-order cones as `scp_model`).
//!
//! The step map s_{k+1} = Φ_k(s_k, cd(t_k), cd(t_k + h/2), cd(t_{k+1})) is the decoupled
//! model's classical RK4 with the floor terms at the half steps; it is bilinear in controls
//! and states through z̈ = (F₀ − c z − d ż)/m + u − κ z, and so is the output
//! a_k = a_Q,z + z̈ e_z + 2 ż ė_z + z ë_z. Each convex subproblem linearises Φ_k and a_k
//! exactly (forward tangents through the four stages) about a trajectory that
//! [`DecoupledSeat::simulate`] integrated, so the constraints are the integrator's own and
//! the iterates stay dynamically feasible (a trial is re-simulated, never taken from the
//! subproblem's states).

use clarabel::solver::SupportedConeT;
use nalgebra::{Matrix2, SMatrix};

use super::subproblem::{omega2_cones, top_sum_rows, Layout};
use crate::objective::criteria::{lobes, mean_square, omega2};
use crate::objective::variables::{DecisionVariables, VariableSet};
use crate::objective::{CriterionForm, Scoring};
use crate::optimise::peak_model::Peaks;
use crate::optimise::scp_model::{ClarabelLimits, Conic};
use crate::simulation::decoupled_seat::{DecoupledSeat, SeatOutput};

/// Derivatives of a state with respect to (z_k, ż_k, c₀, d₀, c_½, d_½, c₁, d₁).
type Tangent = SMatrix<f64, 2, 8>;

/// A half-step control sample as a combination of node values: (node, weight) pairs.
type Stencil = [(usize, f64); 2];

/// The problem on one recorded floor motion: model, correction, variables and criterion.
pub struct Transcription<'a> {
    seat: &'a DecoupledSeat,
    output: SeatOutput,
    correction: &'a [f64],
    variables: &'a DecisionVariables,
    scoring: &'a Scoring,
    form: CriterionForm,
    stencils: Vec<Stencil>,
}

/// A dynamically feasible point: controls, the states and signal they give, the criterion.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Node values (d3 layout: damping then stiffness).
    pub x: Vec<f64>,
    /// (z, ż) at every step.
    pub states: Vec<[f64; 2]>,
    /// Corrected seat acceleration at every step, m/s².
    pub signal: Vec<f64>,
    /// The criterion of `signal`.
    pub value: f64,
}

/// The exact linearisation of the transcription about a trajectory.
pub struct Linearised {
    /// Per step: ∂s_{k+1}/∂s_k and ∂s_{k+1}/∂(c₀, d₀, c_½, d_½, c₁, d₁).
    steps: Vec<(Matrix2<f64>, SMatrix<f64, 2, 6>)>,
    /// Per sample: ∂a_k/∂(z, ż) and ∂a_k/∂(c, d) at t_k.
    outputs: Vec<([f64; 2], [f64; 2])>,
}

/// A solved subproblem.
#[derive(Clone, Debug)]
pub struct Step {
    /// The new controls x + Δx (inside the box).
    pub x: Vec<f64>,
    /// The convex model's value at the step.
    pub model: f64,
    /// Whether some |Δ| reached the trust radius.
    pub at_radius: bool,
    /// Clarabel's note when not fully solved.
    pub note: Option<String>,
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
        })
    }

    /// The criterion of a signal.
    pub fn criterion(&self, a: &[f64]) -> f64 {
        self.form
            .evaluate(a, self.scoring.weights(), &self.scoring.extrema(a))
    }

    /// The decision variables.
    pub fn variables(&self) -> &DecisionVariables {
        self.variables
    }

    /// Integrates the decoupled model (its own RK4) at controls `x`.
    pub fn trajectory(&self, x: &[f64]) -> Result<Trajectory, String> {
        let schedule = self.variables.schedule(x)?;
        let run = self
            .seat
            .simulate(&schedule, self.output, 0, self.seat.initial);
        let signal: Vec<f64> = run
            .signal
            .iter()
            .zip(self.correction)
            .map(|(a, c)| a + c)
            .collect();
        Ok(Trajectory {
            x: x.to_vec(),
            value: self.criterion(&signal),
            states: run.states,
            signal,
        })
    }

    /// [c, d] of half-step sample i at controls x.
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
        let zdd = (self.seat.preload - cd[0] * s[0] - cd[1] * s[1]) * inv_mass + u - kappa * s[0];
        [s[1], zdd]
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
        let row = ds.row(0) * (-cd[0] * inv_mass - kappa) + ds.row(1) * (-cd[1] * inv_mass);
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
        let cd = [0, 1, 2].map(|o| self.sample(&traj.x, 2 * k + o));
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
        (
            [
                ez * (-cd[0] * inv_mass - kappa) + ez_ddot,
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
                let cd = [0, 1, 2].map(|o| self.sample(&traj.x, 2 * k + o));
                let (_, t) = self.step_map(k, traj.states[k], cd);
                (
                    t.fixed_view::<2, 2>(0, 0).into_owned(),
                    t.fixed_view::<2, 6>(0, 2).into_owned(),
                )
            })
            .collect();
        let outputs = (0..=steps)
            .map(|k| self.output_gradient(k, traj.states[k], self.sample(&traj.x, 2 * k)))
            .collect();
        Linearised {
            steps: lin_steps,
            outputs,
        }
    }

    /// Node-variable coefficients of Σ_o g_o·[c, d](sample i_o): merged (variable, value).
    fn control_row(&self, terms: &[(usize, [f64; 2])]) -> Vec<(usize, f64)> {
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

    /// Solves the convex subproblem about `traj` with control radius `radius` and state
    /// radius `state_radius` (scaled units: the box width, the trajectory's largest |z − z₀|
    /// and |ż|).
    pub(crate) fn step(
        &self,
        traj: &Trajectory,
        lin: &Linearised,
        (radius, state_radius): (f64, f64),
        limits: ClarabelLimits,
    ) -> Result<Step, String> {
        let layout = Layout::new(self, traj);
        let mut conic = Conic::default();
        conic.q = vec![0.0; layout.criterion_start];
        self.dynamics_rows(&mut conic, &layout, lin);
        conic
            .cones
            .push(SupportedConeT::ZeroConeT(layout.zero_rows));
        let mut nonneg = self.bound_rows(&mut conic, &layout, traj, (radius, state_radius));
        let peaks = self.criterion_rows(&mut conic, &mut nonneg, &layout, traj);
        let total = conic.q.len();
        let lean = matches!(self.form, CriterionForm::Omega2 { .. });
        let (sol, note) = conic.solve(total, limits, lean)?;
        if sol.iter().any(|v| !v.is_finite()) {
            return Err("Clarabel returned a non-finite step".into());
        }
        let (lo, hi) = (self.variables.lower_bounds(), self.variables.upper_bounds());
        let mut at_radius = false;
        let x = (0..layout.controls)
            .map(|j| {
                at_radius |= sol[j].abs() >= 0.999 * radius;
                (traj.x[j] + sol[j] * (hi[j] - lo[j])).clamp(lo[j], hi[j])
            })
            .collect();
        let y: Vec<f64> = (0..layout.samples)
            .map(|k| layout.sigma_a * sol[layout.output(k)])
            .collect();
        let model = self.model_value(&y, &peaks);
        Ok(Step {
            x,
            model,
            at_radius,
            note,
        })
    }

    /// The convex model of the criterion at the linearised signal y (lobes of the base).
    fn model_value(&self, y: &[f64], peaks: &(Vec<std::ops::Range<usize>>, usize)) -> f64 {
        let p = Peaks {
            lobes: &peaks.0,
            count: peaks.1,
        };
        let w = self.scoring.weights();
        match self.form {
            CriterionForm::Omega1 { c } => c * p.top_sum(y, |v| v * v),
            CriterionForm::OmegaRef { duration } => {
                mean_square(y, w, duration) + p.top_sum(y, |v| v)
            }
            CriterionForm::Omega2 { c, duration } => omega2(y, w, c, duration),
            CriterionForm::MeanSquare { duration } => mean_square(y, w, duration),
        }
    }

    /// The linearised step maps and outputs as equality rows.
    fn dynamics_rows(&self, conic: &mut Conic, l: &Layout, lin: &Linearised) {
        let sigma = [l.sigma_z, l.sigma_v];
        let widths = &l.widths;
        for (k, (a, b)) in lin.steps.iter().enumerate() {
            for i in 0..2 {
                let mut row: Vec<(usize, f64)> = vec![(l.state(k + 1, i), 1.0)];
                if k > 0 {
                    for m in 0..2 {
                        row.push((l.state(k, m), -a[(i, m)] * sigma[m] / sigma[i]));
                    }
                }
                let terms: Vec<(usize, [f64; 2])> = (0..3)
                    .map(|o| (2 * k + o, [b[(i, 2 * o)], b[(i, 2 * o + 1)]]))
                    .collect();
                for (j, v) in self.control_row(&terms) {
                    row.push((j, -v * widths[j] / sigma[i]));
                }
                conic.row(row, 0.0);
            }
        }
        for (k, (gs, gcd)) in lin.outputs.iter().enumerate() {
            let mut row: Vec<(usize, f64)> = vec![(l.output(k), 1.0)];
            if k > 0 {
                for m in 0..2 {
                    row.push((l.state(k, m), -gs[m] * sigma[m] / l.sigma_a));
                }
            }
            for (j, v) in self.control_row(&[(2 * k, *gcd)]) {
                row.push((j, -v * widths[j] / l.sigma_a));
            }
            conic.row(row, l.base[k] / l.sigma_a);
        }
    }

    /// Box ∩ trust region on the controls, trust region on the states; the row count.
    fn bound_rows(&self, conic: &mut Conic, l: &Layout, traj: &Trajectory, r: (f64, f64)) -> usize {
        let (lo, hi) = (self.variables.lower_bounds(), self.variables.upper_bounds());
        for j in 0..l.controls {
            let w = hi[j] - lo[j];
            conic.row([(j, 1.0)], ((hi[j] - traj.x[j]) / w).min(r.0));
            conic.row([(j, -1.0)], ((traj.x[j] - lo[j]) / w).min(r.0));
        }
        for k in 1..l.samples {
            for i in 0..2 {
                conic.row([(l.state(k, i), 1.0)], r.1);
                conic.row([(l.state(k, i), -1.0)], r.1);
            }
        }
        2 * l.controls + 4 * (l.samples - 1)
    }

    /// The criterion's convex form on the output variables; returns the lobes and count
    /// of the peak terms (empty for Ω2). Pushes the nonnegative cone and then the SOCs.
    fn criterion_rows(
        &self,
        conic: &mut Conic,
        nonneg: &mut usize,
        l: &Layout,
        traj: &Trajectory,
    ) -> (Vec<std::ops::Range<usize>>, usize) {
        let scale = 1.0 / traj.value.abs().max(f64::MIN_POSITIVE);
        let w = self.scoring.weights();
        let y0: Vec<f64> = l.base.iter().map(|a| a / l.sigma_a).collect();
        match self.form {
            CriterionForm::Omega2 { .. } => {
                conic.cones.push(SupportedConeT::NonnegativeConeT(*nonneg));
                omega2_cones(conic, l, &y0, w);
                (Vec::new(), 0)
            }
            form => {
                let (squared, weight, ms) = match form {
                    CriterionForm::Omega1 { c } => (true, c * l.sigma_a * l.sigma_a * scale, None),
                    CriterionForm::OmegaRef { duration } => {
                        (false, l.sigma_a * scale, Some(duration))
                    }
                    CriterionForm::MeanSquare { duration } => (false, 0.0, Some(duration)),
                    CriterionForm::Omega2 { .. } => unreachable!("handled above"),
                };
                if let Some(duration) = ms {
                    for (k, wk) in w.iter().enumerate().take(l.samples) {
                        let v = 2.0 * wk * l.sigma_a * l.sigma_a / duration * scale;
                        conic.p_entry(l.output(k), l.output(k), v);
                    }
                }
                let lb = lobes(&traj.signal);
                let count = if weight > 0.0 {
                    self.scoring.extrema(&traj.signal).len()
                } else {
                    0
                };
                top_sum_rows(conic, nonneg, l, (&lb, count), (&y0, squared, weight));
                (lb, count)
            }
        }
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
