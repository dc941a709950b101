//! A dense convex quadratic program solved by a primal–dual interior point (Mehrotra's
//! predictor–corrector): min ½ xᵀHx + gᵀx subject to lb ≤ x ≤ ub and rl ≤ G x ≤ ru. Sized
//! once; `solve` allocates nothing. Made for the condensed MPC subproblem (tens of variables,
//! a hundred rows), where a dense factorisation beats a sparse conic solver's set-up.

use nalgebra::{DMatrix, DVector};

/// Outcome of one solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// Residuals and complementarity below the tolerance.
    Solved,
    /// The iteration cap was reached; `x` is the last (interior) iterate.
    IterationLimit,
    /// The reduced system lost positive definiteness; `x` is the last iterate.
    Failed,
}

/// The problem data (fill `h`, `g`, bounds, `rows`, row bounds) and the solver's workspace.
#[derive(Clone, Debug)]
pub struct DenseQp {
    /// Hessian H (n × n, symmetric positive semidefinite; only read, never changed).
    pub h: DMatrix<f64>,
    /// Linear term g.
    pub g: DVector<f64>,
    /// Lower bounds lb (finite).
    pub lb: DVector<f64>,
    /// Upper bounds ub (finite, > lb).
    pub ub: DVector<f64>,
    /// Constraint rows G (r × n).
    pub rows: DMatrix<f64>,
    /// Row lower bounds rl (finite).
    pub rl: DVector<f64>,
    /// Row upper bounds ru (finite, > rl).
    pub ru: DVector<f64>,
    /// Where the interior point starts (moved inside the box by a margin of a tenth of each
    /// variable's range, at most 0.1; a box narrower than 1e-6 starts at its centre) \[0\].
    pub x_start: DVector<f64>,
    /// The solution (after `solve`).
    pub x: DVector<f64>,
    /// Iterations of the last solve.
    pub iterations: usize,
    /// Rows in use: the first `active_rows` of `rows` (default all).
    pub active_rows: usize,
    work: Work,
}

/// Slacks, duals, residuals and the reduced system.
#[derive(Clone, Debug)]
struct Work {
    /// Slacks and duals in the order [x ≤ ub, x ≥ lb, Gx ≤ ru, Gx ≥ rl].
    s: DVector<f64>,
    lam: DVector<f64>,
    ds: DVector<f64>,
    dlam: DVector<f64>,
    rp: DVector<f64>,
    rc: DVector<f64>,
    rd: DVector<f64>,
    gx: DVector<f64>,
    dx: DVector<f64>,
    rhs: DVector<f64>,
    m: DMatrix<f64>,
    scaled_rows: DMatrix<f64>,
    row_t: DVector<f64>,
    /// Per variable, the first and one past the last active row whose entry is nonzero
    /// (the condensed rows are causal: later controls reach only later rows).
    row_first: Vec<usize>,
    row_end: Vec<usize>,
}

impl DenseQp {
    /// A problem with `n` variables and `r` rows, all data zero.
    pub fn new(n: usize, r: usize) -> DenseQp {
        let m = 2 * (n + r);
        let v = |k| DVector::zeros(k);
        DenseQp {
            h: DMatrix::zeros(n, n),
            g: v(n),
            lb: v(n),
            ub: v(n),
            rows: DMatrix::zeros(r, n),
            rl: v(r),
            ru: v(r),
            x_start: v(n),
            x: v(n),
            iterations: 0,
            active_rows: r,
            work: Work {
                s: v(m),
                lam: v(m),
                ds: v(m),
                dlam: v(m),
                rp: v(m),
                rc: v(m),
                rd: v(n),
                gx: v(r),
                dx: v(n),
                rhs: v(n),
                m: DMatrix::zeros(n, n),
                scaled_rows: DMatrix::zeros(r, n),
                row_t: v(r),
                row_first: vec![0; n],
                row_end: vec![0; n],
            },
        }
    }

    /// Solves from the centre of the box; stops when every residual and the mean
    /// complementarity are below `tolerance` (on the problem's own scale) or after
    /// `max_iterations`.
    pub fn solve(&mut self, tolerance: f64, max_iterations: usize) -> QpStatus {
        self.start();
        let scale = 1.0 + self.g.amax();
        for it in 0..max_iterations {
            self.iterations = it + 1;
            self.residuals();
            let m = self.constraints();
            let mu = self.work.s.rows(0, m).dot(&self.work.lam.rows(0, m)) / m.max(1) as f64;
            if self.work.rd.amax() <= tolerance * scale
                && self.work.rp.rows(0, self.constraints()).amax() <= tolerance
                && mu <= tolerance
            {
                return QpStatus::Solved;
            }
            if !self.factor() {
                return QpStatus::Failed;
            }
            // Predictor: the affine-scaling direction.
            for i in 0..m {
                self.work.rc[i] = self.work.s[i] * self.work.lam[i];
            }
            self.direction();
            let alpha = self.step_length(1.0);
            let mut mu_aff = 0.0;
            for i in 0..m {
                let w = &self.work;
                mu_aff += (w.s[i] + alpha * w.ds[i]) * (w.lam[i] + alpha * w.dlam[i]);
            }
            mu_aff /= m.max(1) as f64;
            let sigma = (mu_aff / mu).powi(3).min(1.0);
            // Corrector: centring plus the second-order term.
            for i in 0..m {
                let w = &mut self.work;
                w.rc[i] = w.s[i] * w.lam[i] + w.ds[i] * w.dlam[i] - sigma * mu;
            }
            self.direction();
            let alpha = self.step_length(0.99);
            self.x.axpy(alpha, &self.work.dx, 1.0);
            let w = &mut self.work;
            w.s.rows_mut(0, m).axpy(alpha, &w.ds.rows(0, m), 1.0);
            w.lam.rows_mut(0, m).axpy(alpha, &w.dlam.rows(0, m), 1.0);
        }
        self.residuals();
        QpStatus::IterationLimit
    }

    /// Slack–dual pairs in use: 2 (n + active rows).
    fn constraints(&self) -> usize {
        2 * (self.x.len() + self.active_rows)
    }

    /// x at the box centre; slacks at their distance to the bounds (at least a tenth of
    /// the range), duals at 1.
    fn start(&mut self) {
        let (n, r) = (self.x.len(), self.active_rows);
        for i in 0..n {
            let width = self.ub[i] - self.lb[i];
            // A sliver of a box (a variable the caller has all but fixed) starts at its centre,
            // so that its two slacks and duals are equal and cancel in the Newton system.
            let margin = if width < 1e-6 {
                0.5 * width
            } else {
                (0.1 * width).min(0.1)
            };
            self.x[i] = self.x_start[i].clamp(self.lb[i] + margin, self.ub[i] - margin);
        }
        let rows = self.rows.rows(0, r);
        rows.mul_to(&self.x, &mut self.work.gx.rows_mut(0, r));
        let w = &mut self.work;
        for i in 0..n {
            w.s[i] = self.ub[i] - self.x[i];
            w.s[n + i] = self.x[i] - self.lb[i];
        }
        for j in 0..r {
            let floor = (0.1 * (self.ru[j] - self.rl[j])).min(1.0);
            w.s[2 * n + j] = (self.ru[j] - w.gx[j]).max(floor);
            w.s[2 * n + r + j] = (w.gx[j] - self.rl[j]).max(floor);
        }
        let pairs = 2 * (n + r);
        for i in 0..pairs {
            w.lam[i] = (1.0 / w.s[i]).clamp(1e-4, 1e4);
        }
        let stride = self.rows.nrows();
        for i in 0..n {
            let column = &self.rows.as_slice()[i * stride..i * stride + r];
            let first = column.iter().position(|&a| a != 0.0).unwrap_or(r);
            let end = column
                .iter()
                .rposition(|&a| a != 0.0)
                .map_or(first, |j| j + 1);
            w.row_first[i] = first;
            w.row_end[i] = end;
        }
    }

    /// Dual residual rd = Hx + g + Aᵀλ and primal residuals rp = A x + s − b.
    fn residuals(&mut self) {
        let (n, r) = (self.x.len(), self.active_rows);
        let w = &mut self.work;
        self.h.mul_to(&self.x, &mut w.rd);
        w.rd += &self.g;
        for i in 0..n {
            w.rd[i] += w.lam[i] - w.lam[n + i];
            w.rp[i] = self.x[i] + w.s[i] - self.ub[i];
            w.rp[n + i] = -self.x[i] + w.s[n + i] + self.lb[i];
        }
        for j in 0..r {
            w.row_t[j] = w.lam[2 * n + j] - w.lam[2 * n + r + j];
        }
        let rows = self.rows.rows(0, r);
        rows.tr_mul_to(&w.row_t.rows(0, r), &mut w.dx);
        w.rd += &w.dx;
        rows.mul_to(&self.x, &mut w.gx.rows_mut(0, r));
        for j in 0..r {
            w.rp[2 * n + j] = w.gx[j] + w.s[2 * n + j] - self.ru[j];
            w.rp[2 * n + r + j] = -w.gx[j] + w.s[2 * n + r + j] + self.rl[j];
        }
    }

    /// Forms and factors M = H + Σ aᵢ (λᵢ/sᵢ) aᵢᵀ (Cholesky in place, lower triangle). Only
    /// the lower triangle is formed, each entry as a dot product over the rows where both
    /// columns can be nonzero (`row_first`, `row_end`).
    fn factor(&mut self) -> bool {
        let (n, r) = (self.x.len(), self.active_rows);
        let w = &mut self.work;
        for j in 0..r {
            let d = w.lam[2 * n + j] / w.s[2 * n + j] + w.lam[2 * n + r + j] / w.s[2 * n + r + j];
            w.row_t[j] = d.sqrt();
        }
        let stride = w.scaled_rows.nrows();
        let scaled = w.scaled_rows.as_mut_slice();
        let rows = self.rows.as_slice();
        for i in 0..n {
            for j in w.row_first[i]..w.row_end[i] {
                scaled[i * stride + j] = w.row_t[j] * rows[i * stride + j];
            }
        }
        let m = w.m.as_mut_slice();
        let h = self.h.as_slice();
        for a in 0..n {
            let column_a = &scaled[a * stride..(a + 1) * stride];
            for b in a..n {
                let lo = w.row_first[a].max(w.row_first[b]);
                let hi = w.row_end[a].min(w.row_end[b]);
                let mut v = h[a * n + b];
                if lo < hi {
                    let column_b = &scaled[b * stride..(b + 1) * stride];
                    v += dot(&column_a[lo..hi], &column_b[lo..hi]);
                }
                m[a * n + b] = v;
            }
            m[a * n + a] += w.lam[a] / w.s[a] + w.lam[n + a] / w.s[n + a];
        }
        cholesky_in_place(&mut w.m)
    }

    /// The Newton direction for the current complementarity target rc (ds, dλ, dx).
    fn direction(&mut self) {
        let (n, r) = (self.x.len(), self.active_rows);
        let w = &mut self.work;
        // t_i = (−rc_i + λ_i rp_i)/s_i; rhs = −rd − Σ a_i t_i.
        let t = |w: &Work, i: usize| (-w.rc[i] + w.lam[i] * w.rp[i]) / w.s[i];
        for i in 0..n {
            w.rhs[i] = -w.rd[i] - t(w, i) + t(w, n + i);
        }
        for j in 0..r {
            w.row_t[j] = t(w, 2 * n + j) - t(w, 2 * n + r + j);
        }
        let rows = self.rows.rows(0, r);
        rows.tr_mul_to(&w.row_t.rows(0, r), &mut w.dx);
        w.rhs -= &w.dx;
        w.dx.copy_from(&w.rhs);
        cholesky_solve(&w.m, &mut w.dx);
        // a_i Δx per constraint, then Δs = −rp − aΔx, Δλ = (−rc − λΔs)/s.
        rows.mul_to(&w.dx, &mut w.gx.rows_mut(0, r));
        for i in 0..2 * (n + r) {
            let a_dx = if i < n {
                w.dx[i]
            } else if i < 2 * n {
                -w.dx[i - n]
            } else if i < 2 * n + r {
                w.gx[i - 2 * n]
            } else {
                -w.gx[i - 2 * n - r]
            };
            w.ds[i] = -w.rp[i] - a_dx;
            w.dlam[i] = (-w.rc[i] - w.lam[i] * w.ds[i]) / w.s[i];
        }
    }

    /// The largest step ≤ 1 keeping s and λ positive, times `fraction`.
    fn step_length(&self, fraction: f64) -> f64 {
        let w = &self.work;
        let mut alpha: f64 = 1.0;
        for i in 0..self.constraints() {
            if w.ds[i] < 0.0 {
                alpha = alpha.min(-fraction * w.s[i] / w.ds[i]);
            }
            if w.dlam[i] < 0.0 {
                alpha = alpha.min(-fraction * w.lam[i] / w.dlam[i]);
            }
        }
        alpha
    }
}

/// Cholesky factorisation M = L Lᵀ in place (L in the lower triangle, read from M's lower
/// triangle; the upper one is left as it was); false when M is not positive definite.
/// Left-looking by columns, so every inner loop runs down a contiguous column.
pub fn cholesky_in_place(m: &mut DMatrix<f64>) -> bool {
    let n = m.nrows();
    let data = m.as_mut_slice();
    for j in 0..n {
        let (done, rest) = data.split_at_mut(j * n);
        let column = &mut rest[j..n];
        for k in 0..j {
            let l_k = &done[k * n + j..(k + 1) * n];
            let ljk = l_k[0];
            if ljk != 0.0 {
                for (c, l) in column.iter_mut().zip(l_k) {
                    *c -= ljk * l;
                }
            }
        }
        let d = column[0];
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        column[0] = d;
        let inverse = 1.0 / d;
        for c in &mut column[1..] {
            *c *= inverse;
        }
    }
    true
}

/// Solves L Lᵀ x = b in place with the factor of [`cholesky_in_place`].
pub fn cholesky_solve(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    let l = l.as_slice();
    let b = b.as_mut_slice();
    // L y = b, by columns: y_k, then the rest of the column subtracted.
    for k in 0..n {
        let y = b[k] / l[k * n + k];
        b[k] = y;
        for (bi, lik) in b[k + 1..].iter_mut().zip(&l[k * n + k + 1..(k + 1) * n]) {
            *bi -= y * lik;
        }
    }
    // Lᵀ x = y, by rows of Lᵀ (columns of L).
    for i in (0..n).rev() {
        let tail = dot(&l[i * n + i + 1..(i + 1) * n], &b[i + 1..]);
        b[i] = (b[i] - tail) / l[i * n + i];
    }
}

/// Σ aᵢ bᵢ with four partial sums (so that the compiler can vectorise it).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut sums = [0.0; 4];
    let (a4, a_rest) = a.split_at(a.len() - a.len() % 4);
    let (b4, b_rest) = b.split_at(a4.len());
    for (x, y) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
        for q in 0..4 {
            sums[q] += x[q] * y[q];
        }
    }
    let mut total = (sums[0] + sums[1]) + (sums[2] + sums[3]);
    for (x, y) in a_rest.iter().zip(b_rest) {
        total += x * y;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½‖x − p‖² over a box and one row: the projection, known by hand.
    #[test]
    fn projection_onto_a_box_and_a_halfspace() {
        let mut qp = DenseQp::new(2, 1);
        qp.h.fill_with_identity();
        // p = (2, 2): g = −p. Box [−1, 1.5]², row x0 + x1 ∈ [−10, 2].
        qp.g.copy_from_slice(&[-2.0, -2.0]);
        qp.lb.fill(-1.0);
        qp.ub.fill(1.5);
        qp.rows.copy_from_slice(&[1.0, 1.0]);
        qp.rl[0] = -10.0;
        qp.ru[0] = 2.0;
        assert_eq!(qp.solve(1e-10, 50), QpStatus::Solved);
        // The box clips to (1.5, 1.5); the row then binds: (1, 1).
        assert!((qp.x[0] - 1.0).abs() < 1e-8 && (qp.x[1] - 1.0).abs() < 1e-8);
        // Without the row: the box's corner.
        qp.active_rows = 0;
        assert_eq!(qp.solve(1e-10, 50), QpStatus::Solved);
        assert!((qp.x[0] - 1.5).abs() < 1e-8 && (qp.x[1] - 1.5).abs() < 1e-8);
    }

    /// An unconstrained-interior problem gives the Newton solution H⁻¹(−g).
    #[test]
    fn interior_solution_is_the_linear_solve() {
        let mut qp = DenseQp::new(3, 2);
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0]);
        qp.h.copy_from(&a);
        qp.g.copy_from_slice(&[1.0, -2.0, 0.5]);
        qp.lb.fill(-10.0);
        qp.ub.fill(10.0);
        qp.rows.copy_from(&DMatrix::from_row_slice(
            2,
            3,
            &[1.0, 0.0, 1.0, 0.0, 1.0, -1.0],
        ));
        qp.rl.fill(-10.0);
        qp.ru.fill(10.0);
        assert_eq!(qp.solve(1e-11, 60), QpStatus::Solved);
        let want = a.clone().cholesky().unwrap().solve(&(-&qp.g));
        assert!((&qp.x - want).amax() < 1e-8, "{}", qp.x);
        let mut l = a.clone();
        assert!(cholesky_in_place(&mut l));
        let mut b = DVector::from_row_slice(&[1.0, 2.0, 3.0]);
        cholesky_solve(&l, &mut b);
        assert!((&a * &b - DVector::from_row_slice(&[1.0, 2.0, 3.0])).amax() < 1e-12);
    }

    /// A condensed-MPC-shaped problem (causal rows: row j reaches only the first variables,
    /// plus one peak-like column; zero columns; fewer rows in use than allocated) against
    /// Clarabel on the same data: an independent interior point.
    #[test]
    fn causal_problem_agrees_with_clarabel() {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{
            DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
        };
        let (n, r_max, r) = (12, 20, 15);
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut qp = DenseQp::new(n, r_max);
        let a = DMatrix::from_fn(n, n, |_, _| next());
        qp.h.copy_from(&(&a * a.transpose() * 0.1 + DMatrix::identity(n, n) * 0.01));
        for i in 0..n {
            qp.g[i] = 3.0 * next();
            qp.lb[i] = -1.0 + 0.2 * next();
            qp.ub[i] = 1.0 + 0.2 * next();
        }
        qp.rows.fill(0.0);
        for j in 0..r_max {
            let reach = (1 + j / 2).min(n - 2);
            for i in 0..reach {
                qp.rows[(j, i)] = next();
            }
            qp.rows[(j, n - 1)] = -1.0;
            qp.ru[j] = 0.3 * next();
            qp.rl[j] = qp.ru[j] - 2.0;
        }
        qp.active_rows = r;
        assert_eq!(qp.solve(1e-9, 60), QpStatus::Solved);

        // Clarabel: ½xᵀHx + gᵀx, [I; −I; G; −G] x + s = [ub; −lb; ru; −rl], s ≥ 0.
        let (mut pr, mut pc, mut pv) = (Vec::new(), Vec::new(), Vec::new());
        for col in 0..n {
            for row in 0..=col {
                pr.push(row);
                pc.push(col);
                pv.push(qp.h[(row, col)]);
            }
        }
        let p = CscMatrix::new_from_triplets(n, n, pr, pc, pv);
        let (mut ar, mut ac, mut av, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            ar.extend([2 * i, 2 * i + 1]);
            ac.extend([i, i]);
            av.extend([1.0, -1.0]);
            b.extend([qp.ub[i], -qp.lb[i]]);
        }
        for j in 0..r {
            for i in 0..n {
                if qp.rows[(j, i)] != 0.0 {
                    ar.extend([2 * n + 2 * j, 2 * n + 2 * j + 1]);
                    ac.extend([i, i]);
                    av.extend([qp.rows[(j, i)], -qp.rows[(j, i)]]);
                }
            }
            b.extend([qp.ru[j], -qp.rl[j]]);
        }
        let a = CscMatrix::new_from_triplets(2 * (n + r), n, ar, ac, av);
        let cones = [SupportedConeT::NonnegativeConeT(2 * (n + r))];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .unwrap();
        let mut solver = DefaultSolver::new(&p, qp.g.as_slice(), &a, &b, &cones, settings).unwrap();
        solver.solve();
        assert_eq!(solver.solution.status, SolverStatus::Solved);
        let want = DVector::from_column_slice(&solver.solution.x);
        assert!((&qp.x - &want).amax() < 1e-6, "{} vs {}", qp.x, want);
        // Some rows bind, so the test exercises the row terms.
        let gx = qp.rows.rows(0, r) * &qp.x;
        assert!((0..r).any(|j| (gx[j] - qp.ru[j]).abs() < 1e-6));
    }

    /// The column-oriented Cholesky against nalgebra's on a random SPD matrix.
    #[test]
    fn cholesky_matches_nalgebra() {
        let n = 9;
        let a = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        let spd = &a * a.transpose() + DMatrix::identity(n, n);
        let mut l = spd.clone();
        assert!(cholesky_in_place(&mut l));
        let want = spd.clone().cholesky().unwrap().l();
        for j in 0..n {
            for i in j..n {
                assert!((l[(i, j)] - want[(i, j)]).abs() < 1e-10);
            }
        }
        let mut not_pd = spd.clone();
        not_pd[(4, 4)] = -1.0;
        assert!(!cholesky_in_place(&mut not_pd));
    }
}
