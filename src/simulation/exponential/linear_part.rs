//! The linear part of ETDRK4's step: the tyres' longitudinal slip damping L = −Ũ G̃ᵀ on the
//! velocities, decomposed in the eigenbasis of S = G̃ᵀ A⁻¹ G̃, and the functions of it that
//! the step applies (e^(hL/2), φ1(hL/2), e^(hL) and the weights f1, f2, f3).

use nalgebra::DMatrix;

use super::super::linalg::jacobi_eigen;
use super::super::road::RoadSurface;
use super::super::vehicle::VehicleDynamics;
use super::phi::phi_functions;
use super::projection::{project, update, TYRES};

/// A function of the step's linear part, r ↦ c₀ r − τ Û diag(ψ) Ĝᵀ r on the velocities
/// and c₀ r on every other component, in the eigenbasis of S (Ĝ = G̃ V, Û = Ũ V).
pub(super) struct Operator {
    c0: f64,
    tau: f64,
    /// ψ at each eigenvalue of S.
    psi: Vec<f64>,
}

/// The linear part of one step and its functions.
pub(super) struct SlipLinearPart {
    n: usize,
    m: usize,
    /// G̃, tyre-major (m rows of length n), then Ĝ = G̃ V, mode-major.
    g: Vec<f64>,
    /// G̃ at the last evaluation ([`Self::slip_rows`]) and as the linear part was built from.
    g_now: Vec<f64>,
    g_built: Vec<f64>,
    /// Ũ = A⁻¹ G̃, tyre-major, then Û = Ũ V, mode-major.
    u: Vec<f64>,
    /// S = G̃ᵀ Ũ, then its eigenvectors V (row-major, columns are eigenvectors).
    s: Vec<f64>,
    v: Vec<f64>,
    lambda: Vec<f64>,
    /// Scratch for the change of basis (m × n).
    rotated: Vec<f64>,
    /// e^(hL/2), φ1(hL/2), e^(hL) and the ETDRK4 weights f1, f2, f3 at hL.
    ops: [Operator; 6],
    /// Scratch: Ĝᵀ r.
    z: Vec<f64>,
    /// Buffers of the eigendecomposition for a tyre count other than four.
    jacobi: [DMatrix<f64>; 2],
}

pub(super) const E_HALF: usize = 0;
pub(super) const P1_HALF: usize = 1;
pub(super) const E_FULL: usize = 2;
pub(super) const F1: usize = 3;
pub(super) const F2: usize = 4;
pub(super) const F3: usize = 5;

impl SlipLinearPart {
    pub(super) fn new(n: usize, m: usize) -> Self {
        let op = || Operator {
            c0: 0.0,
            tau: 0.0,
            psi: vec![0.0; m],
        };
        Self {
            n,
            m,
            g: vec![0.0; m * n],
            g_now: vec![0.0; m * n],
            g_built: vec![0.0; m * n],
            u: vec![0.0; m * n],
            s: vec![0.0; m * m],
            v: vec![0.0; m * m],
            lambda: vec![0.0; m],
            rotated: vec![0.0; m * n],
            ops: [op(), op(), op(), op(), op(), op()],
            z: vec![0.0; m],
            jacobi: [DMatrix::zeros(m, m), DMatrix::zeros(m, m)],
        }
    }

    /// Forms L from the last evaluation of `d` (after [`Self::slip_rows`] there) and its
    /// functions for step `h`.
    pub(super) fn build<R: RoadSurface + ?Sized>(
        &mut self,
        d: &mut VehicleDynamics<'_, R>,
        h: f64,
    ) {
        self.decompose(d);
        self.rotate_into_eigenbasis();
        self.functions(h);
    }

    /// G̃'s rows g_i √c_i (each tyre's slip direction scaled by the root of its slip damping)
    /// at the last evaluation of `d`, into `g_now`.
    pub(super) fn slip_rows<R: RoadSurface + ?Sized>(&mut self, d: &VehicleDynamics<'_, R>) {
        let n = self.n;
        for i in 0..self.m {
            let c = d.out.tyres[i].slip_damping.max(0.0);
            d.slip_direction(i, c.sqrt(), &mut self.g_now[i * n..][..n]);
        }
    }

    /// Whether a row of G̃ ([`Self::slip_rows`]) has moved from the one L was built from by
    /// more than `tolerance` of the larger of the two rows' norms.
    pub(super) fn drifted(&self, tolerance: f64) -> bool {
        let n = self.n;
        (0..self.m).any(|i| {
            let (now, built) = (&self.g_now[i * n..][..n], &self.g_built[i * n..][..n]);
            let (mut diff, mut a, mut b) = (0.0, 0.0, 0.0);
            for (x, y) in now.iter().zip(built) {
                diff += (x - y) * (x - y);
                a += x * x;
                b += y * y;
            }
            diff > tolerance * tolerance * a.max(b)
        })
    }

    /// G̃ (from [`Self::slip_rows`]), Ũ = A⁻¹ G̃ with the factors of `d` and S = G̃ᵀ Ũ, and
    /// S's eigenvalues (`lambda`, the slip modes' rates, 1/s) and eigenvectors (`v`).
    fn decompose<R: RoadSurface + ?Sized>(&mut self, d: &mut VehicleDynamics<'_, R>) {
        let (n, m) = (self.n, self.m);
        self.g_built.copy_from_slice(&self.g_now);
        self.g.copy_from_slice(&self.g_now);
        self.u.copy_from_slice(&self.g);
        d.solve_mass_matrix_columns(&mut self.u, m);
        for i in 0..m {
            for j in 0..=i {
                let gi = &self.g[i * n..][..n];
                let uj = &self.u[j * n..][..n];
                let s: f64 = gi.iter().zip(uj).map(|(a, b)| a * b).sum();
                self.s[i * m + j] = s;
                self.s[j * m + i] = s;
            }
        }
        jacobi_eigen(
            &mut self.s,
            &mut self.v,
            &mut self.lambda,
            m,
            &mut self.jacobi,
        );
    }

    /// G̃ → Ĝ = G̃ V and Ũ → Û = Ũ V: L = −Û Ĝᵀ with Ĝᵀ Û = Λ, so each function of L is
    /// diagonal in this basis.
    fn rotate_into_eigenbasis(&mut self) {
        let (n, m, v) = (self.n, self.m, &self.v);
        for b in [&mut self.g, &mut self.u] {
            self.rotated.iter_mut().for_each(|x| *x = 0.0);
            for k in 0..m {
                let out = &mut self.rotated[k * n..][..n];
                for i in 0..m {
                    let c = v[i * m + k];
                    for (o, &x) in out.iter_mut().zip(&b[i * n..][..n]) {
                        *o += c * x;
                    }
                }
            }
            b.copy_from_slice(&self.rotated);
        }
    }

    /// The operators' ψ(−τλ) for step `h` at the eigenvalues of [`Self::decompose`].
    fn functions(&mut self, h: f64) {
        let scalings = [
            (0.5, 1.0),
            (0.5, 1.0),
            (1.0, 1.0),
            (1.0, 1.0 / 6.0),
            (1.0, 1.0 / 6.0),
            (1.0, 1.0 / 6.0),
        ];
        for (op, (tau, c0)) in self.ops.iter_mut().zip(scalings) {
            op.tau = tau * h;
            op.c0 = c0;
        }
        for (k, &l) in self.lambda.iter().enumerate() {
            let l = l.max(0.0);
            let half = phi_functions(-0.5 * h * l);
            let full = phi_functions(-h * l);
            let psi = [
                half[1],
                half[2],
                full[1],
                full[2] - 3.0 * full[3] + 4.0 * full[4],
                full[3] - 2.0 * full[4],
                -full[3] + 4.0 * full[4],
            ];
            for (op, psi) in self.ops.iter_mut().zip(psi) {
                op.psi[k] = psi;
            }
        }
    }

    /// out = Σ_j s_j · Op_j(r_j) for the terms (operator, full state vector r_j, scale s_j)
    /// (velocities at `n..2n`): one pass over `out` for the c₀ parts, then per mode k one
    /// projection Ĝ_kᵀ r_j per term and a single update along Û_k.
    pub(super) fn combine<const K: usize>(
        &self,
        terms: [(usize, &[f64], f64); K],
        out: &mut [f64],
    ) {
        let (n, m) = (self.n, self.m);
        let mut c0 = [0.0; K];
        for (c, &(which, _, scale)) in c0.iter_mut().zip(&terms) {
            *c = scale * self.ops[which].c0;
        }
        for (i, o) in out.iter_mut().enumerate() {
            *o = c0.iter().zip(&terms).map(|(c, (_, r, _))| c * r[i]).sum();
        }
        if m == TYRES {
            let z = project::<TYRES, K>(&self.g, n, terms.map(|(_, r, _)| &r[n..2 * n]));
            let mut c = [0.0; TYRES];
            for (k, (ck, zk)) in c.iter_mut().zip(&z).enumerate() {
                for (&(which, _, scale), &zkj) in terms.iter().zip(zk) {
                    let op = &self.ops[which];
                    *ck -= scale * op.tau * op.psi[k] * zkj;
                }
            }
            update(&self.u, n, &c, &mut out[n..2 * n]);
            return;
        }
        for k in 0..m {
            let gk = &self.g[k * n..][..n];
            let mut c = 0.0;
            for &(which, r, scale) in &terms {
                let op = &self.ops[which];
                let z: f64 = gk.iter().zip(&r[n..2 * n]).map(|(a, b)| a * b).sum();
                c -= scale * op.tau * op.psi[k] * z;
            }
            for (o, &ui) in out[n..2 * n].iter_mut().zip(&self.u[k * n..][..n]) {
                *o += c * ui;
            }
        }
    }

    /// f ← N = f − L y (the nonlinear remainder), L y = −Û Ĝᵀ y_v.
    pub(super) fn remainder(&mut self, y: &[f64], f: &mut [f64]) {
        let (n, m) = (self.n, self.m);
        let yv = &y[n..2 * n];
        if m == TYRES {
            let z = project::<TYRES, 1>(&self.g, n, [yv]).map(|[zk]| zk);
            update(&self.u, n, &z, &mut f[n..2 * n]);
            return;
        }
        for k in 0..m {
            self.z[k] = self.g[k * n..][..n]
                .iter()
                .zip(yv)
                .map(|(a, b)| a * b)
                .sum();
        }
        let fv = &mut f[n..2 * n];
        for k in 0..m {
            let c = self.z[k];
            for (o, &ui) in fv.iter_mut().zip(&self.u[k * n..][..n]) {
                *o += c * ui;
            }
        }
    }
}

/// The largest rate (1/s) of the tyres' longitudinal-slip (wheel-spin) modes at the last
/// evaluation of `d`: the largest eigenvalue of S = G̃ᵀ A⁻¹ G̃, so that the linear part L has
/// the eigenvalue −rate. An explicit method with real-axis stability limit ρ (RK4: 2.785) is
/// stable for these modes when step · rate ≤ ρ. 0 without tyre contact. Allocates (once per
/// manoeuvre, not in the step loop).
pub fn slip_mode_rate<R: RoadSurface + ?Sized>(d: &mut VehicleDynamics<'_, R>) -> f64 {
    let mut lp = SlipLinearPart::new(d.model.dof(), d.model.tyres.len());
    lp.slip_rows(d);
    lp.decompose(d);
    lp.lambda.iter().copied().fold(0.0, f64::max)
}
