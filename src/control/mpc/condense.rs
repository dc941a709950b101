//! One real-time iteration's subproblem, condensed: the seat trajectory of the shifted plan
//! is simulated over the horizon (the linearisation point, dynamically feasible), its
//! forward tangents give the sensitivities of the travel z_k and the seat acceleration a_k to
//! the plan's (c, d) blocks, and the weighted least-squares cost with the travel bound as
//! rows becomes a dense QP in the scaled control changes.

use nalgebra::{Matrix4, Matrix4x2, Vector2, Vector4};

use super::super::qp::DenseQp;
use super::super::seat_prediction::{SeatPredictor, SeatState};

/// The horizon's grid, the blocks of the controls and the peak variables.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Prediction steps N.
    pub steps: usize,
    /// The block of each step (controls are constant over a block).
    pub block_of: Vec<usize>,
    /// Number of blocks.
    pub blocks: usize,
    /// Peak variables t_l (one per lobe of the seat acceleration in the horizon; 0 for a
    /// criterion without peaks).
    pub lobes: usize,
}

impl Layout {
    /// `fine` blocks of one step, then blocks of `coarse` steps up to `steps`, and `lobes`
    /// peak variables.
    pub fn new(steps: usize, fine: usize, coarse: usize, lobes: usize) -> Layout {
        let coarse = coarse.max(1);
        let block_of: Vec<usize> = (0..steps)
            .map(|k| {
                if k < fine {
                    k
                } else {
                    fine + (k - fine) / coarse
                }
            })
            .collect();
        let blocks = block_of.last().map_or(0, |b| b + 1);
        Layout {
            steps,
            block_of,
            blocks,
            lobes,
        }
    }

    /// Control variables: (c, d) per block.
    pub fn controls(&self) -> usize {
        2 * self.blocks
    }

    /// All decision variables: the controls, then the peaks.
    pub fn variables(&self) -> usize {
        self.controls() + self.lobes
    }

    /// Rows the QP needs at most: a peak row and a travel row per step.
    pub fn rows(&self) -> usize {
        2 * self.steps
    }
}

/// Marks a step that belongs to no lobe.
pub const NO_LOBE: usize = usize::MAX;

/// The cost of one subproblem in the seat accelerations a_k = ā_k + ∂a_k δ, k = 1 … N:
/// ½ Σ_k w_k (∂a_k δ)² + Σ_k w_k r_k ∂a_k δ (a Gauss–Newton or Newton model; r_k = ā_k for
/// the squares) plus Σ_l t_l² with |a_k| ≤ t_l over lobe l (the peak terms).
#[derive(Clone, Debug)]
pub struct Cost {
    /// w_k, k = 0 … N (index 0 unused).
    pub weights: Vec<f64>,
    /// r_k, k = 0 … N.
    pub residuals: Vec<f64>,
    /// The lobe of each step ([`NO_LOBE`] outside the peak rows).
    pub lobe_of: Vec<usize>,
    /// Sign of ā_k in its lobe.
    pub sign: Vec<f64>,
    /// Lobes in use (≤ `Layout::lobes`).
    pub lobes: usize,
    /// Lower bound of t_0: the peak so far of the lobe the seat is in.
    pub first_floor: f64,
}

impl Cost {
    /// A cost for `layout`, all terms zero.
    pub fn new(layout: &Layout) -> Cost {
        let n = layout.steps + 1;
        Cost {
            weights: vec![0.0; n],
            residuals: vec![0.0; n],
            lobe_of: vec![NO_LOBE; n],
            sign: vec![0.0; n],
            lobes: 0,
            first_floor: 0.0,
        }
    }
}

/// Buffers of one subproblem, sized once.
#[derive(Clone, Debug)]
pub struct Condensed {
    /// Trajectory x̄_k, k = 0 … N.
    pub states: Vec<SeatState>,
    /// Seat acceleration ā_k, k = 0 … N.
    pub accel: Vec<f64>,
    /// The block values ū_b of the linearisation.
    pub controls: Vec<Vector2<f64>>,
    tangents: Vec<(Matrix4<f64>, Matrix4x2<f64>)>,
    sens: Vec<Vector4<f64>>,
    /// Rows ∂a_k/∂δ (scaled controls), k = 1 … N (row k − 1).
    grad_a: Vec<f64>,
    /// ∂z_k/∂δ and ∂ż_N/∂δ.
    grad_z: Vec<f64>,
    grad_v_end: Vec<f64>,
}

/// What the cost and the constraints need besides the trajectory.
#[derive(Clone, Copy, Debug)]
pub struct CostTerms {
    /// Scales of c and d (the box widths), so every variable is O(1).
    pub scale: [f64; 2],
    /// Lower bounds of (c, d).
    pub lower: [f64; 2],
    /// Upper bounds of (c, d).
    pub upper: [f64; 2],
    /// Travel bound, m (relaxed to the plan's own |z̄_k| + 1 mm where that is beyond it).
    pub travel: f64,
    /// Terminal weights on z_N and ż_N.
    pub terminal: [f64; 2],
    /// Levenberg weight ρ on ‖δ‖², relative to the Hessian's mean diagonal.
    pub regularisation: f64,
    /// Trust region: the largest change of a scaled control in one iteration.
    pub trust_radius: f64,
}

impl Condensed {
    /// Buffers for `layout`.
    pub fn new(layout: &Layout) -> Condensed {
        let (n, nc) = (layout.steps, layout.controls());
        Condensed {
            states: vec![Vector4::zeros(); n + 1],
            accel: vec![0.0; n + 1],
            controls: vec![Vector2::zeros(); layout.blocks],
            tangents: vec![(Matrix4::zeros(), Matrix4x2::zeros()); n],
            sens: vec![Vector4::zeros(); nc],
            grad_a: vec![0.0; n * nc],
            grad_z: vec![0.0; n * nc],
            grad_v_end: vec![0.0; nc],
        }
    }

    /// Simulates the plan `self.controls` from `x0` on the floor forecast `floor` (N + 1
    /// points) and records the tangents.
    pub fn simulate(
        &mut self,
        model: &SeatPredictor,
        layout: &Layout,
        x0: SeatState,
        floor: &[f64],
    ) {
        self.states[0] = x0;
        self.accel[0] = model.acceleration(&x0).0;
        for k in 0..layout.steps {
            let u = self.controls[layout.block_of[k]];
            let (next, jx, ju) =
                model.step_with_tangent(&self.states[k], &u, floor[k], floor[k + 1]);
            self.tangents[k] = (jx, ju);
            self.states[k + 1] = next;
            self.accel[k + 1] = model.acceleration(&next).0;
        }
    }

    /// Fills `qp` (variables: scaled changes of (c, d) per block, then the peaks) with
    /// `cost`, the terminal terms and ρ‖δ‖², the box of the bounds within the trust region,
    /// the peak rows and the travel rows that the trust region can make active.
    pub fn build(
        &mut self,
        model: &SeatPredictor,
        layout: &Layout,
        cost: &Cost,
        terms: &CostTerms,
        qp: &mut DenseQp,
    ) {
        let (n, nc) = (layout.steps, layout.controls());
        self.sens.fill(Vector4::zeros());
        for k in 0..n {
            let (jx, ju) = &self.tangents[k];
            let b = layout.block_of[k];
            // Only blocks up to b influence x_{k+1}.
            let active = 2 * (b + 1);
            for v in 0..active {
                let mut s = jx * self.sens[v];
                if v / 2 == b {
                    s += ju.column(v % 2) * terms.scale[v % 2];
                }
                self.sens[v] = s;
            }
            let (_, grad) = model.acceleration(&self.states[k + 1]);
            for v in 0..nc {
                let s = if v < active {
                    self.sens[v]
                } else {
                    Vector4::zeros()
                };
                self.grad_a[k * nc + v] = grad.dot(&s);
                self.grad_z[k * nc + v] = s[0];
                if k + 1 == n {
                    self.grad_v_end[v] = s[1];
                }
            }
        }
        self.fill_cost(layout, cost, terms, qp);
        self.fill_box(layout, cost, terms, qp);
        let rows = self.fill_peak_rows(layout, cost, qp);
        self.fill_travel_rows(layout, terms, qp, rows);
    }

    fn fill_cost(&self, layout: &Layout, cost: &Cost, terms: &CostTerms, qp: &mut DenseQp) {
        let (n, nc) = (layout.steps, layout.controls());
        qp.h.fill(0.0);
        qp.g.fill(0.0);
        let add = |row: &[f64], w: f64, residual: f64, qp: &mut DenseQp| {
            for i in 0..nc {
                let wi = w * row[i];
                if wi == 0.0 {
                    continue;
                }
                qp.g[i] += wi * residual;
                for (j, r) in row.iter().enumerate().skip(i) {
                    qp.h[(i, j)] += wi * r;
                }
            }
        };
        for k in 0..n {
            let row = &self.grad_a[k * nc..(k + 1) * nc];
            add(row, cost.weights[k + 1], cost.residuals[k + 1], qp);
        }
        let z_end = &self.grad_z[(n - 1) * nc..n * nc];
        add(z_end, terms.terminal[0], self.states[n][0], qp);
        add(&self.grad_v_end, terms.terminal[1], self.states[n][1], qp);
        let mean = (0..nc).map(|i| qp.h[(i, i)]).sum::<f64>() / nc as f64;
        let rho = terms.regularisation * mean.max(1e-12);
        for i in 0..nc {
            qp.h[(i, i)] += rho;
            for j in 0..i {
                qp.h[(i, j)] = qp.h[(j, i)];
            }
        }
        // Σ t_l² (½ tᵀ 2 t); unused peak variables pinned with a unit curvature.
        for l in 0..layout.lobes {
            qp.h[(nc + l, nc + l)] = if l < cost.lobes { 2.0 } else { 1.0 };
        }
    }

    fn fill_box(&self, layout: &Layout, cost: &Cost, terms: &CostTerms, qp: &mut DenseQp) {
        let nc = layout.controls();
        for b in 0..layout.blocks {
            for c in 0..2 {
                let u = self.controls[b][c];
                let r = terms.trust_radius;
                let v = 2 * b + c;
                qp.lb[v] = ((terms.lower[c] - u) / terms.scale[c]).max(-r);
                qp.ub[v] = ((terms.upper[c] - u) / terms.scale[c]).min(r);
                if qp.ub[v] - qp.lb[v] < 1e-9 {
                    // At a bound with the trust region on the other side: a sliver inside.
                    qp.ub[v] = qp.lb[v] + 1e-9;
                }
            }
        }
        // The interior point starts from the shifted plan (no change) and each peak at its
        // lobe's largest |ā_k|.
        qp.x_start.fill(0.0);
        for k in 0..layout.steps {
            let l = cost.lobe_of[k + 1];
            if l < layout.lobes {
                let peak = &mut qp.x_start[nc + l];
                *peak = peak.max(self.accel[k + 1].abs());
            }
        }
        for l in 0..layout.lobes {
            let lower = if l == 0 { cost.first_floor } else { 0.0 };
            qp.lb[nc + l] = lower;
            // Unused peaks (no rows, unit curvature) settle at their lower bound.
            qp.ub[nc + l] = if l < cost.lobes {
                lower + 1e3
            } else {
                lower + 1.0
            };
        }
    }

    /// Rows s_k a_k − t_l ≤ 0 for the steps of each lobe; returns the rows used.
    fn fill_peak_rows(&self, layout: &Layout, cost: &Cost, qp: &mut DenseQp) -> usize {
        let (n, nc) = (layout.steps, layout.controls());
        let mut rows = 0;
        for k in 0..n {
            let l = cost.lobe_of[k + 1];
            if l == NO_LOBE || l >= layout.lobes {
                continue;
            }
            let s = cost.sign[k + 1];
            for v in 0..nc {
                qp.rows[(rows, v)] = s * self.grad_a[k * nc + v];
            }
            for lv in 0..layout.lobes {
                qp.rows[(rows, nc + lv)] = if lv == l { -1.0 } else { 0.0 };
            }
            qp.ru[rows] = -s * self.accel[k + 1];
            qp.rl[rows] = qp.ru[rows] - 1e4;
            rows += 1;
        }
        rows
    }

    /// Travel rows only where the trust region can reach the bound (screening: the rest
    /// cannot become active), in units of the travel bound, after `first` rows.
    fn fill_travel_rows(&self, layout: &Layout, terms: &CostTerms, qp: &mut DenseQp, first: usize) {
        let (n, nc, nv) = (layout.steps, layout.controls(), layout.variables());
        let mut rows = first;
        for k in 0..n {
            let z = self.states[k + 1][0];
            let grad = &self.grad_z[k * nc..(k + 1) * nc];
            let reach: f64 = grad.iter().map(|g| g.abs()).sum::<f64>() * terms.trust_radius;
            if z.abs() + reach < terms.travel {
                continue;
            }
            let limit = terms.travel.max(z.abs() + 1e-3);
            for (v, g) in grad.iter().enumerate() {
                qp.rows[(rows, v)] = g / terms.travel;
            }
            for v in nc..nv {
                qp.rows[(rows, v)] = 0.0;
            }
            qp.rl[rows] = (-limit - z) / terms.travel;
            qp.ru[rows] = (limit - z) / terms.travel;
            rows += 1;
        }
        qp.active_rows = rows;
    }

    /// The seat accelerations and the largest travel excess of the plan `self.controls`
    /// simulated from `x0` without tangents, into `accel` (k = 0 … N); returns
    /// Σ_k (|z_k| − travel)₊² and the terminal terms.
    pub fn rollout(
        &self,
        model: &SeatPredictor,
        layout: &Layout,
        x0: SeatState,
        floor: &[f64],
        terms: &CostTerms,
        accel: &mut [f64],
    ) -> (f64, f64) {
        let mut x = x0;
        let mut excess = 0.0;
        accel[0] = model.acceleration(&x).0;
        for k in 0..layout.steps {
            x = model.step(
                &x,
                &self.controls[layout.block_of[k]],
                floor[k],
                floor[k + 1],
            );
            accel[k + 1] = model.acceleration(&x).0;
            excess += (x[0].abs() - terms.travel).max(0.0).powi(2);
        }
        let terminal = terms.terminal[0] * x[0] * x[0] + terms.terminal[1] * x[1] * x[1];
        (excess, terminal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The condensed sensitivities predict the perturbed simulation to first order.
    #[test]
    fn sensitivities_match_a_perturbed_simulation() {
        let model = SeatPredictor {
            mass: 105.0,
            lag: 0.01,
            step: 0.01,
        };
        let layout = Layout::new(30, 3, 4, 0);
        let floor: Vec<f64> = (0..=30).map(|k| (k as f64 * 0.3).sin() * 3.0).collect();
        let mut c = Condensed::new(&layout);
        for (b, u) in c.controls.iter_mut().enumerate() {
            *u = Vector2::new(4e4 + 1e3 * b as f64, 1200.0 + 50.0 * b as f64);
        }
        let x0 = Vector4::new(0.01, 0.1, 5e4, 1000.0);
        c.simulate(&model, &layout, x0, &floor);
        let terms = CostTerms {
            scale: [1.4e5, 4000.0],
            lower: [1e4, 10.0],
            upper: [1.5e5, 4000.0],
            travel: 0.075,
            terminal: [0.0, 0.0],
            regularisation: 0.0,
            trust_radius: 1.0,
        };
        let mut qp = DenseQp::new(layout.variables(), layout.rows());
        let mut cost = Cost::new(&layout);
        cost.weights.fill(1.0);
        c.build(&model, &layout, &cost, &terms, &mut qp);
        let nv = layout.controls();
        let v = 2 * 4 + 1; // the damping of block 4
        let eps = 1e-4;
        let mut p = c.clone();
        p.controls[v / 2][v % 2] += eps * terms.scale[v % 2];
        p.simulate(&model, &layout, x0, &floor);
        for k in 0..layout.steps {
            let fd = (p.accel[k + 1] - c.accel[k + 1]) / eps;
            let g = c.grad_a[k * nv + v];
            assert!(
                (fd - g).abs() < 1e-3 * (1.0 + g.abs()),
                "a {k}: {fd} vs {g}"
            );
            let fz = (p.states[k + 1][0] - c.states[k + 1][0]) / eps;
            assert!(
                (fz - c.grad_z[k * nv + v]).abs() < 1e-6 * (1.0 + fz.abs()),
                "z {k}"
            );
        }
        // The Hessian is Σ gᵀg of the acceleration rows (weights 1, no regularisation).
        let hvv: f64 = (0..layout.steps)
            .map(|k| c.grad_a[k * nv + v].powi(2))
            .sum();
        assert!((qp.h[(v, v)] - hvv).abs() < 1e-9 * hvv.max(1.0));
    }
}
