//! The ETDRK4 integrator (Cox–Matthews) over the vehicle's equations, with the tyres' slip
//! damping as its exactly integrated linear part ([`super::linear_part`]), the contact-event
//! substeps and the mass-matrix refresh of `etdrk4-substeps`.

use nalgebra::Vector3;

use super::super::contact::ContactPiece;
use super::super::integrator::{StepHooks, TimeGrid};
use super::super::road::RoadSurface;
use super::super::signals::{SignalLayout, Signals};
use super::super::vehicle::VehicleDynamics;
use super::linear_part::{SlipLinearPart, E_FULL, E_HALF, F1, F2, F3, P1_HALF};
use crate::error::SimulationError;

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
    /// ([`crate::simulation::integrator::IntegratorKind::Etdrk4Substeps`]). A restart at a step k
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
    /// [`crate::simulation::integrator::Rk4::run`] (the same contract).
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
