//! The time grid, the choice of integrator, and fixed-step RK4 (paper §4;
//! docs/design.md#6-initial-state-and-integration) over the vehicle's equations, recording signals
//! at every step and storing states at chosen steps so that a run can restart from them bit for
//! bit. The step loop allocates nothing (buffers and signal storage are reserved up front). The
//! exponential alternative is [`super::exponential::Etdrk4`].

use serde::{Deserialize, Serialize};

use super::road::RoadSurface;
use super::signals::{SignalLayout, Signals};
use super::vehicle::VehicleDynamics;
use crate::error::SimulationError;

/// Default integration step, s, of the default integrator (`etdrk4-substeps`), from the
/// convergence study in the README: Ω_ref, peak and RMS within 0.06 % of a fine RK4 run on
/// both bumps. It divides the seat schedule's 0.2 s breakpoints; beyond about 4.5 ms the
/// suspension's overdamped axle modes (≈ 600 1/s, integrated explicitly) go unstable, and
/// sampling the seat acceleration every 6 ms alone moves the sharp bump's peak by 0.3 %
/// (docs/speed.md).
pub const DEFAULT_STEP: f64 = 4e-3;

/// The step of the previous default integrator (`rk4-frozen-mass`), s: RK4's wheel-spin
/// slip mode needs it (h/τ ≈ 2 against RK4's limit 2.8; unstable at 1.75 ms).
pub const RK4_STEP: f64 = 1.25e-3;

/// The fixed-step integrator of a simulation (README, "Step size").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Classical RK4, the paper's. Explicit, so its step is limited by the wheel-spin slip
    /// mode (τ = I·V/(CSLIP·R²) ≈ 0.63 ms: stable at 1.5 ms, not at 1.75 ms at 10 km/h).
    Rk4,
    /// RK4 with the mass matrix A(q_k) and its factors of the step's first stage reused in
    /// the other three (each stage still evaluates every force, the kinematics and the velocity
    /// terms at its own state). This lags A by at most one step, a first-order change whose
    /// measured effect on the criteria is ≈ 1e-5 relative, and saves the mass matrix and its
    /// factorisation in three of four stages. Same stability limit as RK4.
    Rk4FrozenMass,
    /// ETDRK4 (Cox–Matthews), the exponential RK4 with the tyres' longitudinal slip damping
    /// as its exactly integrated linear part ([`super::exponential::Etdrk4`]): no wheel-spin
    /// stability limit, RK4 where no tyre touches the road; the mass matrix frozen over each
    /// step as in [`Self::Rk4FrozenMass`].
    Etdrk4,
    /// ETDRK4 that redoes a step as [`ETDRK4_SUBSTEPS`] substeps when a tyre's contact moves
    /// to another piece of the road polyline within it (the sharp bump's corners, where the
    /// contact normal turns at once), so that such events cost no accuracy at a large step,
    /// and that forms the mass matrix only every [`MASS_REFRESH_STEPS`] steps (its linear
    /// part then, or when it drifts). The default, at 4 ms: Ω_ref, peak and RMS within 0.06 %
    /// of a fine RK4 run on both bumps (docs/speed.md).
    #[default]
    Etdrk4Substeps,
}

/// Substeps of [`IntegratorKind::Etdrk4Substeps`] in a step with a contact event.
pub const ETDRK4_SUBSTEPS: usize = 8;

/// Every how many steps [`IntegratorKind::Etdrk4Substeps`] forms the mass matrix and its
/// factors afresh: at the grid's steps 0, 4, 8, …, at a step whose first evaluation finds a
/// tyre's contact on another piece of the road than at the last refresh, and in the first
/// substep of a redone step. The steps between reuse them (their linear part is formed again
/// when it drifts, [`super::exponential::LINEAR_PART_DRIFT`]), so A lags the state by at most
/// four steps (16 ms at 4 ms). Every 8 steps the sharp bump at 5 km/h is 0.18 % off a fine
/// run, against 0.08 % every 4 steps and 0.03 % at every step (docs/speed.md).
pub const MASS_REFRESH_STEPS: usize = 4;

impl IntegratorKind {
    /// Every integrator, for listings.
    pub const ALL: [IntegratorKind; 4] = [
        Self::Rk4,
        Self::Rk4FrozenMass,
        Self::Etdrk4,
        Self::Etdrk4Substeps,
    ];

    /// The largest step · rate at which an explicit method is used for the wheel-spin slip
    /// modes ([`RK4_USABLE_LIMIT`] for both RK4s). None for ETDRK4, which integrates those
    /// modes exactly.
    pub fn slip_mode_limit(self) -> Option<f64> {
        match self {
            Self::Rk4 | Self::Rk4FrozenMass => Some(RK4_USABLE_LIMIT),
            Self::Etdrk4 | Self::Etdrk4Substeps => None,
        }
    }

    /// The step this integrator is used at unless one is given, s: 4 ms for
    /// `etdrk4-substeps` ([`DEFAULT_STEP`]), 1.25 ms for the others
    /// ([`RK4_STEP`]: RK4's wheel-spin limit; plain ETDRK4's contact events).
    pub fn default_step(self) -> f64 {
        match self {
            Self::Etdrk4Substeps => DEFAULT_STEP,
            Self::Rk4 | Self::Rk4FrozenMass | Self::Etdrk4 => RK4_STEP,
        }
    }

    /// The steps a run can restart from and reproduce the full run bit for bit: the multiples
    /// of this (1 but for `etdrk4-substeps`, whose steps between two refreshes of the mass
    /// matrix depend on the state at the last refresh: [`MASS_REFRESH_STEPS`]).
    pub fn restart_interval(self) -> usize {
        match self {
            Self::Etdrk4Substeps => MASS_REFRESH_STEPS,
            Self::Rk4 | Self::Rk4FrozenMass | Self::Etdrk4 => 1,
        }
    }

    /// The name used in settings files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rk4 => "rk4",
            Self::Rk4FrozenMass => "rk4-frozen-mass",
            Self::Etdrk4 => "etdrk4",
            Self::Etdrk4Substeps => "etdrk4-substeps",
        }
    }
}

impl std::str::FromStr for IntegratorKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!(
                    "integrator '{s}': expected one of rk4, rk4-frozen-mass, etdrk4, \
                     etdrk4-substeps"
                )
            })
    }
}

/// RK4's stability limit on the negative real axis: the root of |1 + z + z²/2 + z³/6 + z⁴/24|
/// = 1 at z ≈ −2.7853.
pub const RK4_REAL_AXIS_LIMIT: f64 = 2.7853;

/// The largest step · rate of the wheel-spin slip mode at which RK4 is used, below
/// [`RK4_REAL_AXIS_LIMIT`]: 2.5, where its
/// amplification R(−2.5) ≈ 0.65 still damps the mode by a third per step. Measured on the
/// truck's sharp bump against a 0.0625 ms run: at 2.47 (10 km/h, 1.5 ms) Ω_ref, peak and RMS
/// stay within 0.035 %; at 2.58 (8 km/h, 1.25 ms) the peak is 0.15 % off (ETDRK4: 0.05 %); at
/// 2.75 (7.5 km/h, 1.25 ms), stable but barely damped, 0.2–0.4 %; beyond 2.785 the mode grows.
pub const RK4_USABLE_LIMIT: f64 = 2.5;

/// What a run does at its steps besides integrating: store states (for restarts, gradients)
/// and sample the vehicle for a controller (docs/control.md#the-sampled-interface). A closure
/// `FnMut(usize, &[f64])` is the hooks that only store.
pub trait StepHooks<R: RoadSurface + ?Sized> {
    /// Sees the state y_k at every step k ≥ start before it is advanced (and at N).
    fn store(&mut self, k: usize, y: &[f64]);

    /// Called at every step k < N once `d` holds the step's first evaluation at (t_k, y_k),
    /// before its signal row is recorded. Returns whether it changed the right-hand side at
    /// t_k itself (a command without actuator lag), so that the integrator evaluates there
    /// again. The default does nothing.
    fn sample(
        &mut self,
        _k: usize,
        _t: f64,
        _y: &[f64],
        _d: &mut VehicleDynamics<'_, R>,
    ) -> Result<bool, SimulationError> {
        Ok(false)
    }
}

impl<R: RoadSurface + ?Sized, F: FnMut(usize, &[f64])> StepHooks<R> for F {
    fn store(&mut self, k: usize, y: &[f64]) {
        self(k, y)
    }
}

/// Time grid of a simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeGrid {
    /// Step h, s.
    pub step: f64,
    /// Number of steps N (t_N = N h is the end).
    pub steps: usize,
}

impl TimeGrid {
    /// The grid for `duration` at `step` (N = round(duration / step)); errors on a bad step.
    pub fn new(step: f64, duration: f64) -> Result<Self, SimulationError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(SimulationError::Input(format!(
                "step = {step}: must be a finite value > 0"
            )));
        }
        if !(duration.is_finite() && duration >= step) {
            return Err(SimulationError::Input(format!(
                "duration = {duration}: must be finite and at least one step ({step} s)"
            )));
        }
        Ok(Self {
            step,
            steps: (duration / step).round() as usize,
        })
    }

    /// Time of step k.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.step
    }

    /// The last step index whose time is ≤ t.
    pub fn step_at_or_before(&self, t: f64) -> usize {
        (((t / self.step) + 1e-9).floor() as usize).min(self.steps)
    }
}

/// RK4 buffers.
pub struct Rk4 {
    frozen_mass: bool,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    grid: TimeGrid,
}

impl Rk4 {
    /// Buffers for a state of length `len` on `grid`.
    pub fn new(len: usize, grid: TimeGrid) -> Self {
        let v = || vec![0.0; len];
        Self {
            frozen_mass: false,
            k1: v(),
            k2: v(),
            k3: v(),
            k4: v(),
            tmp: v(),
            grid,
        }
    }

    /// The same with the mass matrix frozen over each step ([`IntegratorKind::Rk4FrozenMass`]).
    pub fn with_frozen_mass(len: usize, grid: TimeGrid) -> Self {
        Self {
            frozen_mass: true,
            ..Self::new(len, grid)
        }
    }

    /// Integrates from step `start` (state `y`, overwritten) to the grid's end, recording a
    /// signal row at every step from `start` to N inclusive; `hooks.store(k, y)` is called with
    /// the state at every step k ≥ start before it is advanced (and at N), `hooks.sample` after
    /// each step's first evaluation ([`StepHooks`]).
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
        for k in start..grid.steps {
            let t = grid.time(k);
            hooks.store(k, y);
            d.rhs(t, y, &mut self.k1)?;
            if hooks.sample(k, t, y, d)? {
                d.rhs(t, y, &mut self.k1)?;
            }
            layout.record(signals, t, y, d);
            let f = |d: &mut VehicleDynamics<'_, R>, t: f64, y: &[f64], dy: &mut [f64]| {
                if self.frozen_mass {
                    d.rhs_frozen_mass(t, y, dy)
                } else {
                    d.rhs(t, y, dy)
                }
            };
            stage(&mut self.tmp, y, &self.k1, 0.5 * h);
            f(d, t + 0.5 * h, &self.tmp, &mut self.k2)?;
            stage(&mut self.tmp, y, &self.k2, 0.5 * h);
            f(d, t + 0.5 * h, &self.tmp, &mut self.k3)?;
            stage(&mut self.tmp, y, &self.k3, h);
            f(d, t + h, &self.tmp, &mut self.k4)?;
            for (i, yi) in y.iter_mut().enumerate() {
                *yi += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
            }
            if y.iter().any(|v| !v.is_finite()) {
                return Err(d.diverged(t + h, y, "non-finite state"));
            }
        }
        let t_end = grid.time(grid.steps);
        hooks.store(grid.steps, y);
        d.rhs(t_end, y, &mut self.k1)?;
        layout.record(signals, t_end, y, d);
        Ok(())
    }
}

fn stage(out: &mut [f64], y: &[f64], k: &[f64], h: f64) {
    for i in 0..y.len() {
        out[i] = y[i] + h * k[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_integrator_runs_at_the_default_step_and_rk4_below_its_limit() {
        use super::super::manoeuvre::ManoeuvreSettings;
        let settings = ManoeuvreSettings::default();
        assert_eq!(settings.integrator, IntegratorKind::Etdrk4Substeps);
        assert_eq!(settings.integrator.default_step(), DEFAULT_STEP);
        assert_eq!(settings.step, DEFAULT_STEP);
        for k in [
            IntegratorKind::Rk4,
            IntegratorKind::Rk4FrozenMass,
            IntegratorKind::Etdrk4,
        ] {
            assert_eq!(k.default_step(), RK4_STEP);
        }
        // RK4 at 1.25 ms: step · rate = 2.06 at 10 km/h (1648 1/s), within RK4_USABLE_LIMIT.
        const { assert!(RK4_STEP * 1648.0 < RK4_USABLE_LIMIT) };
    }

    /// RK4's amplification factor R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
    fn amplification(z: f64) -> f64 {
        1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0
    }

    #[test]
    fn the_rk4_limits_are_where_their_docs_say() {
        // The stability limit is where |R| returns to 1 on the negative axis ...
        assert!((amplification(-RK4_REAL_AXIS_LIMIT) - 1.0).abs() < 1e-3);
        assert!(amplification(-RK4_REAL_AXIS_LIMIT + 0.01) < 1.0);
        assert!(amplification(-RK4_REAL_AXIS_LIMIT - 0.01) > 1.0);
        // ... and the usable one damps the mode by about a third per step.
        const { assert!(RK4_USABLE_LIMIT < RK4_REAL_AXIS_LIMIT) };
        assert!((amplification(-RK4_USABLE_LIMIT) - 0.65).abs() < 0.01);
    }
}
