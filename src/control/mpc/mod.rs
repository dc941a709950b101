//! Receding-horizon preview MPC of the semi-active seat (docs/control.md#the-mpc): every
//! control period the floor motion is forecast over the horizon, the seat's (c, d) blocks
//! are re-planned by one real-time iteration (the shifted previous plan simulated, its
//! condensed QP solved by the dense interior point of [`super::qp`]), and the first block's
//! command is applied. The travel bound is a constraint; the cost is a weighted sum of the
//! squared seat acceleration whose weights fit the study's criterion.

pub mod condense;

use nalgebra::{Vector2, Vector4};

use self::condense::{Condensed, CostTerms, Layout};
use super::floor::FloorForecast;
use super::qp::{DenseQp, QpStatus};
use super::seat_prediction::SeatPredictor;
use crate::objective::CriterionKind;
use crate::simulation::controller::{Controller, Measurement, SeatCommand};

/// What the MPC is built from (besides its forecast).
#[derive(Clone, Debug)]
pub struct MpcSetup {
    /// Name in the tables (`mpc`, `mpc-oracle`).
    pub name: String,
    /// Seat + driver mass, kg.
    pub mass: f64,
    /// Bounds of c (N/m) and d (N·s/m).
    pub bounds: [(f64, f64); 2],
    /// The seat before the first command (realised at t = 0), (c, d).
    pub nominal: [f64; 2],
    /// Travel bound, m (the end stops' free travel less a margin).
    pub travel: f64,
    /// Control period T_c, s.
    pub period: f64,
    /// Actuator time constant τ, s.
    pub lag: f64,
    /// The criterion the weights fit.
    pub criterion: CriterionKind,
    /// Horizon, s.
    pub horizon: f64,
    /// Blocks of one prediction step at the start of the horizon.
    pub fine_blocks: usize,
    /// Prediction steps per block after them.
    pub coarse_block_steps: usize,
    /// Power p of the peak weighting for Ω1 (weights ∝ |ā|^{p−2}).
    pub peak_power: f64,
    /// Acceleration floor ε of the weights, m/s².
    pub weight_floor: f64,
    /// Terminal weight, as seconds of squared acceleration.
    pub terminal_time: f64,
    /// Levenberg weight of the subproblem.
    pub regularisation: f64,
    /// QP tolerance.
    pub tolerance: f64,
    /// QP iteration cap.
    pub max_iterations: usize,
}

/// The MPC controller.
pub struct Mpc {
    setup: MpcSetup,
    predictor: SeatPredictor,
    forecast: Box<dyn FloorForecast>,
    layout: Layout,
    condensed: Condensed,
    qp: DenseQp,
    floor: Vec<f64>,
    weights: Vec<f64>,
    /// The plan per prediction step and the time of its first step.
    plan: Vec<Vector2<f64>>,
    shifted: Vec<Vector2<f64>>,
    plan_time: Option<f64>,
    realised: Vector2<f64>,
    /// QP iterations and failures of the run (diagnostics).
    pub qp_iterations: usize,
    /// Subproblems that did not solve to the tolerance.
    pub qp_unsolved: usize,
}

impl Mpc {
    /// The controller with `forecast` (its step is the prediction step Δ).
    pub fn new(setup: MpcSetup, forecast: Box<dyn FloorForecast>) -> Mpc {
        let step = forecast.step();
        let steps = ((setup.horizon / step).round() as usize).max(2);
        let layout = Layout::new(steps, setup.fine_blocks, setup.coarse_block_steps);
        let predictor = SeatPredictor {
            mass: setup.mass,
            lag: setup.lag,
            step,
        };
        let nominal = Vector2::new(setup.nominal[0], setup.nominal[1]);
        Mpc {
            condensed: Condensed::new(&layout),
            qp: DenseQp::new(layout.variables(), steps),
            floor: vec![0.0; steps + 1],
            weights: vec![0.0; steps + 1],
            plan: vec![nominal; steps],
            shifted: vec![nominal; steps],
            plan_time: None,
            realised: nominal,
            qp_iterations: 0,
            qp_unsolved: 0,
            layout,
            predictor,
            forecast,
            setup,
        }
    }

    /// The prediction layout (steps, blocks).
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The plan shifted to start at `t`, as block values (each block's first step).
    fn shift_plan(&mut self, t: f64) {
        let step = self.predictor.step;
        let n = self.plan.len();
        if let Some(t0) = self.plan_time {
            for k in 0..n {
                let p = ((t - t0) / step + k as f64 + 1e-9).floor().max(0.0) as usize;
                self.shifted[k] = self.plan[p.min(n - 1)];
            }
            self.plan.copy_from_slice(&self.shifted);
        }
        for k in (0..n).rev() {
            self.condensed.controls[self.layout.block_of[k]] = self.plan[k];
        }
    }

    /// The weights w_k of the squared seat acceleration for the criterion, from the
    /// linearisation trajectory ā: Ω2 (∫a⁴) by iteratively reweighted least squares,
    /// w ∝ ā² + ε²; Ω1 (peaks) with a higher power, w ∝ (ā² + ε²)^{(p−2)/2}, normalised.
    fn fill_weights(&mut self) {
        let eps2 = self.setup.weight_floor.powi(2);
        let power = match self.setup.criterion {
            CriterionKind::Omega1 => self.setup.peak_power,
            CriterionKind::Omega2 => 4.0,
            CriterionKind::OmegaRef => 3.0,
        };
        let step = self.predictor.step;
        let mut max: f64 = 0.0;
        for (w, a) in self.weights.iter_mut().zip(&self.condensed.accel) {
            *w = (a * a + eps2).powf(0.5 * (power - 2.0));
            max = max.max(*w);
        }
        for w in self.weights.iter_mut() {
            *w *= step / max;
        }
    }

    fn cost_terms(&self) -> CostTerms {
        let [(c0, c1), (d0, d1)] = self.setup.bounds;
        let m = self.setup.mass;
        let w_end =
            self.setup.terminal_time * self.weights[self.layout.steps] / self.predictor.step;
        let (c, d) = (self.setup.nominal[0], self.setup.nominal[1]);
        CostTerms {
            scale: [c1 - c0, d1 - d0],
            lower: [c0, d0],
            upper: [c1, d1],
            travel: self.setup.travel,
            terminal: [w_end * (c / m).powi(2), w_end * (d / m).powi(2)],
            regularisation: self.setup.regularisation,
        }
    }
}

impl Controller for Mpc {
    fn name(&self) -> &str {
        &self.setup.name
    }

    fn reset(&mut self) {
        let nominal = Vector2::new(self.setup.nominal[0], self.setup.nominal[1]);
        self.plan.fill(nominal);
        self.plan_time = None;
        self.realised = nominal;
        self.forecast.reset();
        self.qp_iterations = 0;
        self.qp_unsolved = 0;
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        self.forecast.forecast(m, &mut self.floor);
        self.shift_plan(m.time);
        let x0 = Vector4::new(
            m.travel,
            m.relative_velocity,
            self.realised[0],
            self.realised[1],
        );
        self.condensed
            .simulate(&self.predictor, &self.layout, x0, &self.floor);
        self.fill_weights();
        let terms = self.cost_terms();
        self.condensed.build(
            &self.predictor,
            &self.layout,
            &self.weights,
            &terms,
            &mut self.qp,
        );
        let status = self
            .qp
            .solve(self.setup.tolerance, self.setup.max_iterations);
        self.qp_iterations += self.qp.iterations;
        if status != QpStatus::Solved {
            self.qp_unsolved += 1;
        }
        if status != QpStatus::Failed {
            for k in 0..self.plan.len() {
                let b = self.layout.block_of[k];
                for c in 0..2 {
                    let u = self.condensed.controls[b][c] + self.qp.x[2 * b + c] * terms.scale[c];
                    self.plan[k][c] = u.clamp(terms.lower[c], terms.upper[c]);
                }
            }
        }
        self.plan_time = Some(m.time);
        let u = self.plan[0];
        // The actuator's response over the period (the lag the simulation applies).
        let decay = if self.setup.lag > 0.0 {
            (-self.setup.period / self.setup.lag).exp()
        } else {
            0.0
        };
        self.realised = u + (self.realised - u) * decay;
        SeatCommand {
            stiffness: u[0],
            damping: u[1],
        }
    }
}
