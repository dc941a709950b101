//! The exponential integrator (DESIGN §3, §6): Cox–Matthews ETDRK4 with the tyres'
//! longitudinal slip damping as its linear part, so the stiff wheel-spin mode
//! (τ = I·V/(CSLIP·R²) ≈ 0.6 ms) is integrated exactly and the ride by what is, for every
//! other component, classical RK4 (with no tyre in contact it *is* RK4).
//!
//! Each tyre is a damper −c g gᵀ q̇ on the generalized velocities (g = J_Cᵀ e_x the
//! direction of its contact point's slip velocity, c = (∂F_x/∂κ) / max(|V_x|, v_min)), so
//! the linear part, frozen at the start of each step, is L = −Ũ G̃ᵀ on the velocities with
//! G̃ = G C^½ and Ũ = A⁻¹ G̃ (rank = number of tyres m). Its matrix functions follow from the
//! m × m symmetric S = G̃ᵀ Ũ: L^k = (−1)^k Ũ S^(k−1) G̃ᵀ gives
//! φ_k(τL) = I/k! − τ Ũ φ_(k+1)(−τS) G̃ᵀ, and φ_(k+1)(−τS) = V φ_(k+1)(−τΛ) Vᵀ from one
//! Jacobi eigendecomposition S = V Λ Vᵀ per step; the operators are applied in that
//! eigenbasis (Û = Ũ V, Ĝ = G̃ V), where they are diagonal. As in `rk4-frozen-mass`, the
//! three later stages of a step reuse the mass matrix A and its factors of the first (a lag of
//! at most one step, ≈ 1e-5 relative on the criteria), which saves a quarter of the work.
//! Plain [`Etdrk4::new`] forms A and L at every step, so each step depends on (t_k, y_k)
//! alone. [`Etdrk4::with_substeps`] (`etdrk4-substeps`, the default integrator) redoes, as
//! substeps, each step in which a tyre's contact jumps to another piece of the road (the sharp
//! bump's corners), and forms A and its factors only at every
//! [`super::integrator::MASS_REFRESH_STEPS`]-th step of the grid and L only then or when a
//! tyre's row of G̃ has drifted by [`LINEAR_PART_DRIFT`]: the criteria stay within 0.06 % of
//! a fine RK4 run at 4 ms steps on both bumps. A run restarted from a stored state at a
//! multiple of the refresh interval reproduces the full run bit for bit. The step loop
//! allocates nothing.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DefaultAllocator, Dim, Matrix4, OMatrix, Vector3};

use super::contact::ContactPiece;
use super::integrator::{StepHooks, TimeGrid};
use super::road::RoadSurface;
use super::signals::{SignalLayout, Signals};
use super::vehicle::VehicleDynamics;
use crate::error::SimulationError;

/// φ_k(x) for k = 0..=4 (φ_0 = eˣ, φ_(k+1)(x) = (φ_k(x) − 1/k!)/x), for real x ≤ 0.
pub fn phi_functions(x: f64) -> [f64; 5] {
    const INV_FACT: [f64; 5] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0];
    if x.abs() > 1.0 {
        let mut p = [x.exp(), 0.0, 0.0, 0.0, 0.0];
        for k in 0..4 {
            p[k + 1] = (p[k] - INV_FACT[k]) / x;
        }
        return p;
    }
    // φ_k(x) = Σ_j x^j / (j + k)!: Horner over 20 terms (|x| ≤ 1: error < 1e-19).
    let mut p = [0.0; 5];
    for (k, pk) in p.iter_mut().enumerate() {
        let mut s = 0.0;
        for j in (0..20).rev() {
            // 1/(j + k)! = (1/k!) / ((k+1)…(k+j)).
            s = 1.0 + s * x / (j + k + 1) as f64;
        }
        *pk = s * INV_FACT[k];
    }
    p
}

/// A function of the step's linear part, r ↦ c₀ r − τ Û diag(ψ) Ĝᵀ r on the velocities
/// and c₀ r on every other component, in the eigenbasis of S (Ĝ = G̃ V, Û = Ũ V).
struct Operator {
    c0: f64,
    tau: f64,
    /// ψ at each eigenvalue of S.
    psi: Vec<f64>,
}

/// The linear part of one step and its functions.
struct SlipLinearPart {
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

const E_HALF: usize = 0;
const P1_HALF: usize = 1;
const E_FULL: usize = 2;
const F1: usize = 3;
const F2: usize = 4;
const F3: usize = 5;

impl SlipLinearPart {
    fn new(n: usize, m: usize) -> Self {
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
    fn build<R: RoadSurface + ?Sized>(&mut self, d: &mut VehicleDynamics<'_, R>, h: f64) {
        self.decompose(d);
        self.rotate_into_eigenbasis();
        self.functions(h);
    }

    /// G̃'s rows g_i √c_i (each tyre's slip direction scaled by the root of its slip damping)
    /// at the last evaluation of `d`, into `g_now`.
    fn slip_rows<R: RoadSurface + ?Sized>(&mut self, d: &VehicleDynamics<'_, R>) {
        let n = self.n;
        for i in 0..self.m {
            let c = d.out.tyres[i].slip_damping.max(0.0);
            d.slip_direction(i, c.sqrt(), &mut self.g_now[i * n..][..n]);
        }
    }

    /// Whether a row of G̃ ([`Self::slip_rows`]) has moved from the one L was built from by
    /// more than `tolerance` of the larger of the two rows' norms.
    fn drifted(&self, tolerance: f64) -> bool {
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
    fn combine<const K: usize>(&self, terms: [(usize, &[f64], f64); K], out: &mut [f64]) {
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
    fn remainder(&mut self, y: &[f64], f: &mut [f64]) {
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

/// The truck's tyre count, for which [`SlipLinearPart::combine`] and
/// [`SlipLinearPart::remainder`] form all projections in one pass (other counts take a loop
/// per mode, with the same arithmetic).
const TYRES: usize = 4;

/// z[k][j] = Ĝ_kᵀ r_j for the M modes (rows of `g`, length `n`) and the K vectors `r`, all in
/// one pass over the coordinates: each sum runs in coordinate order from −0 as `Iterator::sum`
/// does (so bit for bit a dot product per pair), but the M·K sums advance side by side
/// instead of one latency-bound chain after another.
#[inline(always)]
fn project<const M: usize, const K: usize>(g: &[f64], n: usize, r: [&[f64]; K]) -> [[f64; K]; M] {
    let g: [&[f64]; M] = std::array::from_fn(|k| &g[k * n..][..n]);
    let r = r.map(|r| &r[..n]);
    let mut z = [[-0.0; K]; M];
    for i in 0..n {
        for (zk, gk) in z.iter_mut().zip(&g) {
            for (zkj, rj) in zk.iter_mut().zip(&r) {
                *zkj += gk[i] * rj[i];
            }
        }
    }
    z
}

/// out += Σ_k c_k Û_k (rows of `u`, length `n`), the modes added to each entry in order k =
/// 0, 1, … as M passes, one per mode, would.
#[inline(always)]
fn update<const M: usize>(u: &[f64], n: usize, c: &[f64; M], out: &mut [f64]) {
    let u: [&[f64]; M] = std::array::from_fn(|k| &u[k * n..][..n]);
    for (i, o) in out[..n].iter_mut().enumerate() {
        for (uk, ck) in u.iter().zip(c) {
            *o += ck * uk[i];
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

/// Cyclic Jacobi eigendecomposition of the symmetric m × m `a` (row-major, destroyed):
/// eigenvalues into `lambda`, eigenvectors as the columns of `v`. Four tyres (the default
/// vehicle) take a fixed-size 4 × 4 path on the stack, which the compiler unrolls; other
/// counts the same algorithm on the m × m matrices `dynamic` (resized only when m changes).
/// Both give the same result, bit for bit.
fn jacobi_eigen(
    a: &mut [f64],
    v: &mut [f64],
    lambda: &mut [f64],
    m: usize,
    dynamic: &mut [DMatrix<f64>; 2],
) {
    if m == 4 {
        let (mut work, mut vectors) = (Matrix4::zeros(), Matrix4::zeros());
        jacobi_eigen_in(a, v, lambda, &mut work, &mut vectors);
    } else {
        let [work, vectors] = dynamic;
        if work.nrows() != m {
            *work = DMatrix::zeros(m, m);
            *vectors = DMatrix::zeros(m, m);
        }
        jacobi_eigen_in(a, v, lambda, work, vectors);
    }
}

/// [`jacobi_eigen`] with the square matrices `work` and `vectors` of its dimension as buffers.
fn jacobi_eigen_in<D: Dim>(
    a: &mut [f64],
    v: &mut [f64],
    lambda: &mut [f64],
    work: &mut OMatrix<f64, D, D>,
    vectors: &mut OMatrix<f64, D, D>,
) where
    DefaultAllocator: Allocator<D, D>,
{
    let m = work.nrows();
    for i in 0..m {
        for j in 0..m {
            work[(i, j)] = a[i * m + j];
        }
    }
    vectors.fill_with_identity();
    jacobi_sweeps(work, vectors);
    for i in 0..m {
        lambda[i] = work[(i, i)];
        for j in 0..m {
            v[i * m + j] = vectors[(i, j)];
            a[i * m + j] = work[(i, j)];
        }
    }
}

/// The Jacobi sweeps on `a` (symmetric, destroyed: diagonal on return), accumulating the
/// rotations into `v` (identity on entry): at most 20 cyclic sweeps, until the off-diagonal
/// mass is below 1e-30 of the squared trace norm.
fn jacobi_sweeps<D: Dim>(a: &mut OMatrix<f64, D, D>, v: &mut OMatrix<f64, D, D>)
where
    DefaultAllocator: Allocator<D, D>,
{
    let m = a.nrows();
    let scale: f64 = (0..m).map(|i| a[(i, i)].abs()).sum::<f64>();
    for _sweep in 0..20 {
        let mut off = 0.0;
        for i in 0..m {
            for j in i + 1..m {
                off += 2.0 * a[(i, j)] * a[(i, j)];
            }
        }
        if off.is_nan() || off <= 1e-30 * scale * scale {
            break;
        }
        for p in 0..m {
            for q in p + 1..m {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..m {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..m {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
                for k in 0..m {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
}

/// ETDRK4 buffers.
pub struct Etdrk4 {
    n0: Vec<f64>,
    na: Vec<f64>,
    nb: Vec<f64>,
    nc: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    tmp: Vec<f64>,
    linear: SlipLinearPart,
    grid: TimeGrid,
    /// Substeps a step is redone in when a tyre's contact piece changes within it (0: never).
    substeps: usize,
    /// The step's start state and its tyres' contact pieces, for a redo.
    y_start: Vec<f64>,
    pieces: Vec<(ContactPiece, Vector3<f64>)>,
    /// Steps k with k % `mass_refresh` = 0 begin with a full evaluation (the mass matrix and
    /// its factors at y_k); the others with [`VehicleDynamics::rhs_with_last_mass`].
    mass_refresh: usize,
    /// Whether a full evaluation came after the linear part was last built.
    mass_refreshed: bool,
    /// The tyres' contact pieces at the last full evaluation.
    refresh_pieces: Vec<ContactPiece>,
    /// The step the linear part's functions were formed for (NaN: none yet).
    linear_step: f64,
}

/// How far a row of the linear part's G̃ (a tyre's slip direction scaled by the root of its
/// slip damping) may move, relative to its norm, before a step between two refreshes of the
/// mass matrix forms the linear part afresh (with the mass matrix's last factors): 1 %.
/// Without this check a linear part four steps old left the smooth bump at 7.5 km/h 0.59 %
/// off (the wheel-spin modes are faster at low speed); with it, 0.05 %, as with a linear part
/// formed at every step (docs/speed.md).
pub const LINEAR_PART_DRIFT: f64 = 0.01;

/// The smallest turn of a tyre's longitudinal axis (so of its contact normal) across a step
/// in which its contact changed piece that counts as a contact event, rad: 0.2 (11°). The
/// sharp bump's ramp feet turn it by some 40° at once; the vertices of a smooth profile's
/// polyline (every 1 cm) by at most 3°, and they cost no accuracy (docs/speed.md).
pub const CONTACT_EVENT_TURN: f64 = 0.2;

impl Etdrk4 {
    /// Buffers for `n` coordinates (state length 2n + 1) and `tyres` tyres on `grid`.
    pub fn new(n: usize, tyres: usize, grid: TimeGrid) -> Self {
        let v = || vec![0.0; 2 * n + 1];
        Self {
            n0: v(),
            na: v(),
            nb: v(),
            nc: v(),
            a: v(),
            b: v(),
            c: v(),
            tmp: v(),
            linear: SlipLinearPart::new(n, tyres),
            grid,
            substeps: 0,
            y_start: v(),
            pieces: vec![(ContactPiece::default(), Vector3::zeros()); tyres],
            mass_refresh: 1,
            mass_refreshed: true,
            refresh_pieces: vec![ContactPiece::default(); tyres],
            linear_step: f64::NAN,
        }
    }

    /// The same, redoing as `substeps` equal substeps every step in which a tyre's contact
    /// moves to another piece of the road polyline ([`ContactPiece::same`]): the sharp bump's
    /// corners, where the contact normal turns at once; and with the mass matrix, its factors
    /// and the linear part formed at every `mass_refresh`-th step of the grid (and at each
    /// substep of a redone step) and reused in between
    /// ([`super::integrator::IntegratorKind::Etdrk4Substeps`]). A restart at a step k
    /// reproduces the full run bit for bit when k is a multiple of `mass_refresh`.
    pub fn with_substeps(
        n: usize,
        tyres: usize,
        grid: TimeGrid,
        substeps: usize,
        mass_refresh: usize,
    ) -> Self {
        Self {
            substeps,
            mass_refresh: mass_refresh.max(1),
            ..Self::new(n, tyres, grid)
        }
    }

    /// A step's first evaluation at (t_k, y_k) into `n0`: full at the refresh steps, with the
    /// last mass matrix otherwise.
    fn first_evaluation<R: RoadSurface + ?Sized>(
        &mut self,
        d: &mut VehicleDynamics<'_, R>,
        k: usize,
        t: f64,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        let moved = self
            .refresh_pieces
            .iter()
            .zip(&d.out.tyres)
            .any(|(p, o)| !p.same(&o.contact_piece));
        if k.is_multiple_of(self.mass_refresh) || moved {
            self.refresh_evaluation(d, t, y)
        } else {
            d.rhs_with_last_mass(t, y, &mut self.n0)
        }
    }

    /// A full evaluation at (t, y) into `n0` (the mass matrix and its factors formed there),
    /// noted as the last refresh with the tyres' contact pieces.
    fn refresh_evaluation<R: RoadSurface + ?Sized>(
        &mut self,
        d: &mut VehicleDynamics<'_, R>,
        t: f64,
        y: &[f64],
    ) -> Result<(), SimulationError> {
        d.rhs(t, y, &mut self.n0)?;
        self.mass_refreshed = true;
        for (p, o) in self.refresh_pieces.iter_mut().zip(&d.out.tyres) {
            *p = o.contact_piece;
        }
        Ok(())
    }

    /// Integrates from step `start` (state `y`, overwritten) to the grid's end, recording a
    /// signal row at every step from `start` to N inclusive, with the hooks called as in
    /// [`super::integrator::Rk4::run`] (the same contract).
    pub fn run<R: RoadSurface + ?Sized>(
        &mut self,
        d: &mut VehicleDynamics<'_, R>,
        start: usize,
        y: &mut [f64],
        layout: &SignalLayout,
        signals: &mut Signals,
        hooks: &mut impl StepHooks<R>,
    ) -> Result<(), SimulationError> {
        let grid = self.grid;
        signals
            .data
            .reserve((grid.steps + 1 - start) * signals.names.len());
        let h = grid.step;
        // Whether `n0` and `d` already hold the evaluation at (t_k, y_k) (made to look for a
        // contact event at the end of the step before).
        let mut evaluated = false;
        let cos_turn = CONTACT_EVENT_TURN.cos();
        for k in start..grid.steps {
            let t = grid.time(k);
            hooks.store(k, y);
            if !evaluated {
                self.first_evaluation(d, k, t, y)?;
            }
            if hooks.sample(k, t, y, d)? {
                self.first_evaluation(d, k, t, y)?;
            }
            layout.record(signals, t, y, d);
            evaluated = false;
            if self.substeps == 0 {
                self.step(d, t, h, y)?;
                continue;
            }
            self.y_start.copy_from_slice(y);
            for (p, o) in self.pieces.iter_mut().zip(&d.out.tyres) {
                *p = (o.contact_piece, o.slip_direction);
            }
            self.step(d, t, h, y)?;
            let t_next = grid.time(k + 1);
            self.first_evaluation(d, k + 1, t_next, y)?;
            evaluated = true;
            let moved = self.pieces.iter().zip(&d.out.tyres).any(|((p, e), o)| {
                let turned = e.dot(&o.slip_direction) < cos_turn;
                !p.same(&o.contact_piece) && turned
            });
            if moved {
                y.copy_from_slice(&self.y_start);
                let hs = h / self.substeps as f64;
                for j in 0..self.substeps {
                    let ts = t + j as f64 * hs;
                    if j == 0 {
                        self.refresh_evaluation(d, ts, y)?;
                    } else {
                        d.rhs_frozen_mass(ts, y, &mut self.n0)?;
                    }
                    self.step(d, ts, hs, y)?;
                }
                self.refresh_evaluation(d, t_next, y)?;
            }
        }
        let t_end = grid.time(grid.steps);
        hooks.store(grid.steps, y);
        if !evaluated {
            d.rhs(t_end, y, &mut self.n0)?;
        }
        layout.record(signals, t_end, y, d);
        Ok(())
    }

    /// One ETDRK4 step of `h` from (t, y), `n0` and `d` holding the evaluation there.
    fn step<R: RoadSurface + ?Sized>(
        &mut self,
        d: &mut VehicleDynamics<'_, R>,
        t: f64,
        h: f64,
        y: &mut [f64],
    ) -> Result<(), SimulationError> {
        let lp = &mut self.linear;
        lp.slip_rows(d);
        if self.mass_refreshed || h != self.linear_step || lp.drifted(LINEAR_PART_DRIFT) {
            lp.build(d, h);
            self.linear_step = h;
            self.mass_refreshed = false;
        }
        lp.remainder(y, &mut self.n0);
        // a = e(h/2) y + h/2 φ1(h/2) N(y)
        lp.combine(
            [(E_HALF, &*y, 1.0), (P1_HALF, &self.n0, 0.5 * h)],
            &mut self.a,
        );
        d.rhs_frozen_mass(t + 0.5 * h, &self.a, &mut self.na)?;
        lp.remainder(&self.a, &mut self.na);
        // b = e(h/2) y + h/2 φ1(h/2) N(a)
        lp.combine(
            [(E_HALF, &*y, 1.0), (P1_HALF, &self.na, 0.5 * h)],
            &mut self.b,
        );
        d.rhs_frozen_mass(t + 0.5 * h, &self.b, &mut self.nb)?;
        lp.remainder(&self.b, &mut self.nb);
        // c = e(h/2) a + h/2 φ1(h/2) (2 N(b) − N(y))
        for ((s, &nb), &n0) in self.tmp.iter_mut().zip(&self.nb).zip(&self.n0) {
            *s = 2.0 * nb - n0;
        }
        lp.combine(
            [(E_HALF, &self.a, 1.0), (P1_HALF, &self.tmp, 0.5 * h)],
            &mut self.c,
        );
        d.rhs_frozen_mass(t + h, &self.c, &mut self.nc)?;
        lp.remainder(&self.c, &mut self.nc);
        // y ← e(h) y + h (f1 N(y) + 2 f2 (N(a) + N(b)) + f3 N(c))
        self.tmp.copy_from_slice(y);
        for ((s, &na), &nb) in self.b.iter_mut().zip(&self.na).zip(&self.nb) {
            *s = na + nb;
        }
        let terms = [
            (E_FULL, &self.tmp[..], 1.0),
            (F1, &self.n0, h),
            (F2, &self.b, 2.0 * h),
            (F3, &self.nc, h),
        ];
        lp.combine(terms, y);
        if y.iter().any(|v| !v.is_finite()) {
            return Err(d.diverged(t + h, y, "non-finite state"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-pass projections and update give bit for bit what a dot product per (mode,
    /// vector) pair and one pass per mode give (values of mixed sign and magnitude).
    #[test]
    fn projections_in_one_pass_are_the_per_pair_dot_products_bit_for_bit() {
        let n = 20;
        let value = |seed: usize| {
            let x = (seed as f64 * 0.754_877_666).sin();
            x * 10f64.powi((seed % 7) as i32 - 3)
        };
        let g: Vec<f64> = (0..TYRES * n).map(value).collect();
        let u: Vec<f64> = (0..TYRES * n).map(|i| value(i + 1000)).collect();
        let r: Vec<Vec<f64>> = (0..3)
            .map(|j| (0..n).map(|i| value(i + 2000 + 100 * j)).collect())
            .collect();
        let z = project::<TYRES, 3>(&g, n, [&r[0], &r[1], &r[2]]);
        for (k, zk) in z.iter().enumerate() {
            for (j, zkj) in zk.iter().enumerate() {
                let dot: f64 = g[k * n..][..n].iter().zip(&r[j]).map(|(a, b)| a * b).sum();
                assert_eq!(zkj.to_bits(), dot.to_bits(), "mode {k}, vector {j}");
            }
        }
        let c = [1.5, -0.25, 3.0e-3, -7.0e2];
        let mut one_pass: Vec<f64> = (0..n).map(|i| value(i + 3000)).collect();
        let mut per_mode = one_pass.clone();
        update(&u, n, &c, &mut one_pass);
        for (k, ck) in c.iter().enumerate() {
            for (o, &ui) in per_mode.iter_mut().zip(&u[k * n..][..n]) {
                *o += ck * ui;
            }
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one_pass), bits(&per_mode));
    }

    /// φ_1..φ_3 in closed form.
    fn closed_form(x: f64) -> [f64; 4] {
        let e = x.exp();
        [
            e,
            (e - 1.0) / x,
            (e - 1.0 - x) / (x * x),
            (e - 1.0 - x - 0.5 * x * x) / (x * x * x),
        ]
    }

    #[test]
    fn phi_functions_match_their_closed_forms_on_both_branches() {
        for x in [-0.5, -0.999, -1.001, -3.0, -40.0] {
            let p = phi_functions(x);
            for (k, c) in closed_form(x).iter().enumerate() {
                assert!((p[k] - c).abs() < 1e-12, "φ_{k}({x}) = {} vs {c}", p[k]);
            }
        }
        assert_eq!(phi_functions(0.0), [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0]);
    }

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 1.0];
        let (mut work, mut v, mut lambda) = (a, [0.0; 9], [0.0; 3]);
        let mut dynamic = [DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)];
        jacobi_eigen(&mut work, &mut v, &mut lambda, 3, &mut dynamic);
        // A v_k = λ_k v_k for every column k.
        for k in 0..3 {
            for i in 0..3 {
                let av: f64 = (0..3).map(|j| a[i * 3 + j] * v[j * 3 + k]).sum();
                assert!((av - lambda[k] * v[i * 3 + k]).abs() < 1e-12);
            }
        }
        let trace: f64 = lambda.iter().sum();
        assert!((trace - 8.0).abs() < 1e-12);
    }

    #[test]
    fn jacobi_fixed_size_path_matches_the_dynamic_one_bit_for_bit() {
        let a = [
            5.0, 0.3, -0.2, 0.01, 0.3, 4.0, 0.5, 0.0, -0.2, 0.5, 3.0, 0.7, 0.01, 0.0, 0.7, 2.5,
        ];
        let (mut fixed, mut v_fixed, mut l_fixed) = (a, [0.0; 16], [0.0; 4]);
        let mut unused = [DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)];
        jacobi_eigen(&mut fixed, &mut v_fixed, &mut l_fixed, 4, &mut unused);
        let (mut dynamic, mut v_dyn, mut l_dyn) = (a, [0.0; 16], [0.0; 4]);
        let (mut work, mut vectors) = (DMatrix::zeros(4, 4), DMatrix::zeros(4, 4));
        jacobi_eigen_in(
            &mut dynamic,
            &mut v_dyn,
            &mut l_dyn,
            &mut work,
            &mut vectors,
        );
        assert_eq!(l_fixed, l_dyn);
        assert_eq!(v_fixed, v_dyn);
        for k in 0..4 {
            for i in 0..4 {
                let av: f64 = (0..4).map(|j| a[i * 4 + j] * v_fixed[j * 4 + k]).sum();
                assert!((av - l_fixed[k] * v_fixed[i * 4 + k]).abs() < 1e-12);
            }
        }
    }
}
