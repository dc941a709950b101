//! Receding-horizon preview MPC of the semi-active seat (docs/control.md#the-mpc): every
//! control period the floor motion is forecast over the horizon, the seat's (c, d) blocks
//! are re-planned by one real-time iteration (the shifted previous plan simulated, its
//! condensed QP solved by the dense interior point of [`super::qp`]), and the first block's
//! command is applied. The travel bound is a constraint; the cost is a weighted sum of the
//! squared seat acceleration whose weights fit the study's criterion.

pub mod condense;

use nalgebra::{Vector2, Vector4};

use self::condense::{Condensed, Cost, CostTerms, Layout, NO_LOBE};
use super::floor::FloorForecast;
use super::qp::{DenseQp, QpStatus};
use super::seat_prediction::SeatPredictor;
use crate::objective::CriterionKind;
use crate::simulation::controller::{Controller, Measurement, SeatCommand};

/// The MPC's cost over the horizon.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpcCost {
    /// Weights fitted to the setup's criterion (the control study's): Σ Δ a⁴ for Ω2, the
    /// squared lobe peaks plus β Σ Δ a² for Ω1 and Ω_ref.
    FitCriterion,
    /// The mean square Σ Δ a_k² (Gauss–Newton in a; exact for the predicted trajectory): an
    /// r.m.s. measure as SEAT is (`study seat-test`).
    MeanSquare,
}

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
    /// The criterion the weights fit (with [`MpcCost::FitCriterion`]).
    pub criterion: CriterionKind,
    /// The cost: fitted to the criterion, or the mean square.
    pub cost: MpcCost,
    /// Horizon, s.
    pub horizon: f64,
    /// Blocks of one prediction step at the start of the horizon.
    pub fine_blocks: usize,
    /// Prediction steps per block after them.
    pub coarse_block_steps: usize,
    /// Weight β of the mean square beside Ω1's peak terms.
    pub mean_square_weight: f64,
    /// Peak rows only where |ā_k| is at least this fraction of its lobe's peak.
    pub peak_row_fraction: f64,
    /// Peak variables (lobes in the horizon; later lobes share the last).
    pub lobes: usize,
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
    /// Trust region of one iteration (scaled controls, box widths = 1).
    pub trust_radius: f64,
}

/// Weight of the merit's penalty on travel beyond the bound, per m² and prediction step
/// (the weights of the squared acceleration are at most Δ: 1 mm beyond for one step costs
/// as much as 1 (m/s²)² for a tenth of a second at the heaviest weight).
const TRAVEL_PENALTY: f64 = 1e6;

/// The MPC controller.
pub struct Mpc {
    setup: MpcSetup,
    predictor: SeatPredictor,
    forecast: Box<dyn FloorForecast>,
    layout: Layout,
    condensed: Condensed,
    qp: DenseQp,
    floor: Vec<f64>,
    cost: Cost,
    trial: Vec<f64>,
    /// Sign and peak so far of the measured seat acceleration's current lobe.
    lobe: (f64, f64),
    /// The plan per prediction step and the time of its first step.
    plan: Vec<Vector2<f64>>,
    shifted: Vec<Vector2<f64>>,
    base: Vec<Vector2<f64>>,
    plan_time: Option<f64>,
    realised: Vector2<f64>,
    /// The realised seat before the last command (to redo its update when told that
    /// another command was applied).
    realised_before: Vector2<f64>,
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
        let lobes = match (setup.cost, setup.criterion) {
            (MpcCost::MeanSquare, _) | (_, CriterionKind::Omega2) => 0,
            _ => setup.lobes.max(1),
        };
        let layout = Layout::new(steps, setup.fine_blocks, setup.coarse_block_steps, lobes);
        let predictor = SeatPredictor {
            mass: setup.mass,
            lag: setup.lag,
            step,
        };
        let nominal = Vector2::new(setup.nominal[0], setup.nominal[1]);
        Mpc {
            condensed: Condensed::new(&layout),
            qp: DenseQp::new(layout.variables(), layout.rows()),
            floor: vec![0.0; steps + 1],
            cost: Cost::new(&layout),
            trial: vec![0.0; steps + 1],
            lobe: (0.0, 0.0),
            plan: vec![nominal; steps],
            shifted: vec![nominal; steps],
            base: vec![nominal; layout.blocks],
            plan_time: None,
            realised: nominal,
            realised_before: nominal,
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

    /// The subproblem's cost for the criterion about the linearisation trajectory ā.
    /// Mean square: w = Δ, r = ā (Gauss–Newton of Σ Δ a_k², exact in a).
    /// Ω2 (∫a⁴): Newton's model of Σ Δ a_k⁴ in a (w = 12(ā² + ε²)Δ, r = ā³/(3(ā² + ε²))).
    /// Ω1 and Ω_ref (peaks): Σ_l t_l² over the lobes of ā with |a_k| ≤ t_l, the lobe in
    /// progress at least its measured peak so far, plus β Σ Δ a_k².
    fn fill_cost(&mut self) {
        let step = self.predictor.step;
        let eps2 = self.setup.weight_floor.powi(2);
        let accel = &self.condensed.accel;
        let c = &mut self.cost;
        if self.setup.cost == MpcCost::MeanSquare {
            // ½ Σ w (ā + ∂a δ)² with w = Δ: half the mean square's sum, exact in a.
            for (k, &a) in accel.iter().enumerate() {
                c.weights[k] = step;
                c.residuals[k] = a;
            }
            c.lobes = 0;
            return;
        }
        if self.layout.lobes == 0 {
            let mut max: f64 = 0.0;
            for (k, &a) in accel.iter().enumerate() {
                c.weights[k] = 12.0 * (a * a + eps2) * step;
                c.residuals[k] = a * a * a / (3.0 * (a * a + eps2));
                max = max.max(c.weights[k]);
            }
            c.weights.iter_mut().for_each(|w| *w *= step / max);
            c.lobes = 0;
            return;
        }
        let beta = 2.0 * self.setup.mean_square_weight * step;
        let last = self.layout.lobes - 1;
        let (mut lobe, mut sign) = (0, 0.0);
        let mut peaks = [0.0_f64; 64];
        for (k, &a) in accel.iter().enumerate().skip(1) {
            c.weights[k] = beta;
            c.residuals[k] = a;
            let s = if a >= 0.0 { 1.0 } else { -1.0 };
            if sign != 0.0 && s != sign {
                lobe = (lobe + 1).min(last);
            }
            sign = s;
            c.lobe_of[k] = lobe;
            c.sign[k] = s;
            peaks[lobe.min(63)] = peaks[lobe.min(63)].max(a.abs());
        }
        c.lobes = lobe + 1;
        let continuing = accel.len() > 1 && self.lobe.0 * c.sign[1] > 0.0;
        c.first_floor = if continuing { self.lobe.1 } else { 0.0 };
        let fraction = self.setup.peak_row_fraction;
        for (k, a) in accel.iter().enumerate().skip(1) {
            let l = c.lobe_of[k];
            if a.abs() < fraction * peaks[l.min(63)] {
                c.lobe_of[k] = NO_LOBE;
            }
        }
    }

    /// The merit of the trial accelerations `self.trial` (k = 1 … N): Σ Δ a² for the mean
    /// square, Σ Δ a⁴ for Ω2, the squared lobe peaks plus β Σ Δ a² otherwise (the lobe in progress at
    /// least its measured peak).
    fn merit_of_trial(&self) -> f64 {
        let step = self.predictor.step;
        let a = &self.trial[1..];
        if self.setup.cost == MpcCost::MeanSquare {
            return a.iter().map(|v| step * v * v).sum();
        }
        if self.layout.lobes == 0 {
            return a.iter().map(|v| step * v.powi(4)).sum();
        }
        let beta = self.setup.mean_square_weight * step;
        let mut sum: f64 = a.iter().map(|v| beta * v * v).sum();
        let (mut sign, mut peak) = (self.lobe.0, self.lobe.1);
        for &v in a {
            let s = if v >= 0.0 { 1.0 } else { -1.0 };
            if s != sign {
                sum += peak * peak;
                sign = s;
                peak = 0.0;
            }
            peak = peak.max(v.abs());
        }
        sum + peak * peak
    }

    /// Backtracking on the merit of the simulated plan: the QP's step, or half, or a
    /// quarter of it, whichever first improves on the shifted plan; else the shifted plan.
    /// Leaves the accepted block values in `condensed.controls`.
    fn line_search(&mut self, x0: Vector4<f64>, terms: &CostTerms) {
        self.base.copy_from_slice(&self.condensed.controls);
        let f0 = self.merit(x0, terms);
        for alpha in [1.0, 0.5, 0.25] {
            for b in 0..self.layout.blocks {
                for c in 0..2 {
                    let u = self.base[b][c] + alpha * self.qp.x[2 * b + c] * terms.scale[c];
                    self.condensed.controls[b][c] = u.clamp(terms.lower[c], terms.upper[c]);
                }
            }
            if self.merit(x0, terms) < f0 {
                return;
            }
        }
        self.condensed.controls.copy_from_slice(&self.base);
    }

    /// The merit of the plan in `condensed.controls`: the criterion's, the terminal terms
    /// and the travel penalty.
    fn merit(&mut self, x0: Vector4<f64>, terms: &CostTerms) -> f64 {
        let (excess, terminal) = self.condensed.rollout(
            &self.predictor,
            &self.layout,
            x0,
            &self.floor,
            terms,
            &mut self.trial,
        );
        self.merit_of_trial() + terminal + TRAVEL_PENALTY * excess
    }

    fn cost_terms(&self) -> CostTerms {
        let [(c0, c1), (d0, d1)] = self.setup.bounds;
        let m = self.setup.mass;
        let w_end = self.setup.terminal_time;
        let (c, d) = (self.setup.nominal[0], self.setup.nominal[1]);
        CostTerms {
            scale: [c1 - c0, d1 - d0],
            lower: [c0, d0],
            upper: [c1, d1],
            travel: self.setup.travel,
            terminal: [w_end * (c / m).powi(2), w_end * (d / m).powi(2)],
            regularisation: self.setup.regularisation,
            trust_radius: self.setup.trust_radius,
        }
    }
}

/// The current lobe of a signal (sign, peak |a| so far) after the sample `a`: the same lobe
/// while the sign holds, a new one from |a| when it changes. The MPC's Ω1 cost and the learned
/// policy's inputs both track the seat acceleration's lobe this way.
pub fn next_lobe((sign, peak): (f64, f64), a: f64) -> (f64, f64) {
    let s = if a >= 0.0 { 1.0 } else { -1.0 };
    if s == sign {
        (s, peak.max(a.abs()))
    } else {
        (s, a.abs())
    }
}

/// What remains of a step in the command after one control `period` through a first-order
/// actuator `lag` (s): exp(−period/lag), 0 without a lag.
pub fn actuator_decay(period: f64, lag: f64) -> f64 {
    if lag > 0.0 {
        (-period / lag).exp()
    } else {
        0.0
    }
}

impl Mpc {
    /// The actuator's response over one period (the lag the simulation applies).
    fn decay(&self) -> f64 {
        actuator_decay(self.setup.period, self.setup.lag)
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
        self.realised_before = nominal;
        self.lobe = (0.0, 0.0);
        self.forecast.reset();
        self.qp_iterations = 0;
        self.qp_unsolved = 0;
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        self.lobe = next_lobe(self.lobe, m.seat_acceleration);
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
        self.fill_cost();
        let terms = self.cost_terms();
        self.condensed.build(
            &self.predictor,
            &self.layout,
            &self.cost,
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
            self.line_search(x0, &terms);
        }
        for k in 0..self.plan.len() {
            self.plan[k] = self.condensed.controls[self.layout.block_of[k]];
        }
        self.plan_time = Some(m.time);
        let u = self.plan[0];
        let decay = self.decay();
        self.realised_before = self.realised;
        self.realised = u + (self.realised - u) * decay;
        SeatCommand {
            stiffness: u[0],
            damping: u[1],
        }
    }

    fn applied(&mut self, applied: SeatCommand) {
        let u = Vector2::new(applied.stiffness, applied.damping);
        self.realised = u + (self.realised_before - u) * self.decay();
        if let Some(first) = self.plan.first_mut() {
            *first = u;
        }
    }
}
