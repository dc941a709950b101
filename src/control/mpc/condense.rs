//! One real-time iteration's subproblem, condensed: the seat trajectory of the shifted plan
//! is simulated over the horizon (the linearisation point, dynamically feasible), its
//! forward tangents give the sensitivities of the travel z_k and the seat acceleration a_k to
//! the plan's (c, d) blocks, and the weighted least-squares cost with the travel bound as
//! rows becomes a dense QP in the scaled control changes.

use nalgebra::{Matrix4, Matrix4x2, Vector2, Vector4};

use super::super::qp::DenseQp;
use super::super::seat_prediction::{SeatPredictor, SeatState};

/// The horizon's grid and the blocks of the controls.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Prediction steps N.
    pub steps: usize,
    /// The block of each step (controls are constant over a block).
    pub block_of: Vec<usize>,
    /// Number of blocks.
    pub blocks: usize,
}

impl Layout {
    /// `fine` blocks of one step, then blocks of `coarse` steps up to `steps`.
    pub fn new(steps: usize, fine: usize, coarse: usize) -> Layout {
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
        }
    }

    /// Decision variables: (c, d) per block and nothing else.
    pub fn variables(&self) -> usize {
        2 * self.blocks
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
    /// Rows ∂a_k/∂x (scaled), k = 1 … N (row k − 1).
    grad_a: Vec<f64>,
    /// ∂z_k/∂x (scaled) and ∂ż_N/∂x.
    grad_z: Vec<f64>,
    grad_v_end: Vec<f64>,
}

/// What the cost and the constraints need besides the trajectory.
#[derive(Clone, Copy, Debug)]
pub struct CostTerms {
    /// Scales of c and d (the box widths), so every variable is O(1).
    pub scale: [f64; 2],
    /// Lower and upper bounds of (c, d).
    pub lower: [f64; 2],
    /// Upper bounds of (c, d).
    pub upper: [f64; 2],
    /// Travel bound, m (relaxed to the plan's own |z̄_k| + 1 mm where that is beyond it).
    pub travel: f64,
    /// Terminal weights on z_N and ż_N, per unit squared (already in acceleration² terms).
    pub terminal: [f64; 2],
    /// Levenberg weight ρ on ‖x‖², relative to the Hessian's mean diagonal.
    pub regularisation: f64,
}

impl Condensed {
    /// Buffers for `layout`.
    pub fn new(layout: &Layout) -> Condensed {
        let (n, nv) = (layout.steps, layout.variables());
        Condensed {
            states: vec![Vector4::zeros(); n + 1],
            accel: vec![0.0; n + 1],
            controls: vec![Vector2::zeros(); layout.blocks],
            tangents: vec![(Matrix4::zeros(), Matrix4x2::zeros()); n],
            sens: vec![Vector4::zeros(); nv],
            grad_a: vec![0.0; n * nv],
            grad_z: vec![0.0; n * nv],
            grad_v_end: vec![0.0; nv],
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

    /// Fills `qp` (variables: scaled changes of (c, d) per block) with the weighted cost
    /// Σ_k w_k (ā_k + ∂a_k δ)² + terminal terms + ρ‖δ‖², the box of the bounds and one
    /// travel row per step.
    pub fn build(
        &mut self,
        model: &SeatPredictor,
        layout: &Layout,
        weights: &[f64],
        terms: &CostTerms,
        qp: &mut DenseQp,
    ) {
        let (n, nv) = (layout.steps, layout.variables());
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
            for v in 0..nv {
                let s = if v < active {
                    self.sens[v]
                } else {
                    Vector4::zeros()
                };
                self.grad_a[k * nv + v] = grad.dot(&s);
                self.grad_z[k * nv + v] = s[0];
                if k + 1 == n {
                    self.grad_v_end[v] = s[1];
                }
            }
        }
        self.fill_cost(layout, weights, terms, qp);
        self.fill_constraints(layout, terms, qp);
    }

    fn fill_cost(&self, layout: &Layout, weights: &[f64], terms: &CostTerms, qp: &mut DenseQp) {
        let (n, nv) = (layout.steps, layout.variables());
        qp.h.fill(0.0);
        qp.g.fill(0.0);
        let add = |row: &[f64], w: f64, residual: f64, qp: &mut DenseQp| {
            for i in 0..nv {
                let wi = w * row[i];
                if wi == 0.0 {
                    continue;
                }
                qp.g[i] += wi * residual;
                for j in i..nv {
                    qp.h[(i, j)] += wi * row[j];
                }
            }
        };
        for k in 0..n {
            add(
                &self.grad_a[k * nv..(k + 1) * nv],
                weights[k + 1],
                self.accel[k + 1],
                qp,
            );
        }
        let z_end = &self.grad_z[(n - 1) * nv..n * nv];
        add(z_end, terms.terminal[0], self.states[n][0], qp);
        add(&self.grad_v_end, terms.terminal[1], self.states[n][1], qp);
        let mean = (0..nv).map(|i| qp.h[(i, i)]).sum::<f64>() / nv as f64;
        let rho = terms.regularisation * mean.max(1e-12);
        for i in 0..nv {
            qp.h[(i, i)] += rho;
            for j in 0..i {
                qp.h[(i, j)] = qp.h[(j, i)];
            }
        }
    }

    fn fill_constraints(&self, layout: &Layout, terms: &CostTerms, qp: &mut DenseQp) {
        let (n, nv) = (layout.steps, layout.variables());
        for b in 0..layout.blocks {
            for c in 0..2 {
                let u = self.controls[b][c];
                qp.lb[2 * b + c] = (terms.lower[c] - u) / terms.scale[c];
                qp.ub[2 * b + c] = (terms.upper[c] - u) / terms.scale[c];
            }
        }
        for k in 0..n {
            let z = self.states[k + 1][0];
            let limit = terms.travel.max(z.abs() + 1e-3);
            // Rows in units of the travel bound.
            for v in 0..nv {
                qp.rows[(k, v)] = self.grad_z[k * nv + v] / terms.travel;
            }
            qp.rl[k] = (-limit - z) / terms.travel;
            qp.ru[k] = (limit - z) / terms.travel;
        }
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
        let layout = Layout::new(30, 3, 4);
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
        };
        let mut qp = DenseQp::new(layout.variables(), layout.steps);
        let weights = vec![1.0; 31];
        c.build(&model, &layout, &weights, &terms, &mut qp);
        let nv = layout.variables();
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
