//! The paper's manoeuvre (§4, docs/design.md#4-road-and-contact-point and
//! #6-initial-state-and-integration): steady rolling at the set speed, then a full-width speed bump
//! whose leading edge lies a set distance ahead of the front tyres' contact points at t = 0. Solves
//! the initial state once; each simulation reuses it.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::equilibrium::{solve_equilibrium, InitialState};
use super::exponential::{slip_mode_rate, Etdrk4};
use super::integrator::{
    IntegratorKind, Rk4, StepHooks, TimeGrid, ETDRK4_SUBSTEPS, MASS_REFRESH_STEPS,
};
use super::road::{BumpShape, HeightProfile, Road, RoadSurface, SpeedBump, DEFAULT_DX};
use super::seat::SeatSchedule;
use super::signals::{SignalLayout, Signals};
use super::vehicle::VehicleDynamics;
use crate::error::SimulationError;
use crate::model::Model;

pub use super::integrator::{DEFAULT_STEP, RK4_STEP};

/// The speed, km/h, up to which [`step_for_speed`] keeps [`DEFAULT_STEP`]: the design speed.
pub const DEFAULT_STEP_SPEED_KMH: f64 = 10.0;

/// The step for a manoeuvre at `speed_kmh`: [`DEFAULT_STEP`] up to 10 km/h; above, shorter in
/// proportion, so that the truck never travels further per step than at 10 km/h (11 mm), and
/// rounded down to a whole number of steps per 0.2 s (the seat schedule's breakpoints). On
/// the ISO 8608 roads at 60 km/h a fixed 4 ms leaves Ω_ref, peak and RMS up to 1 % off a
/// 0.25 ms RK4 run; this rule keeps them within 0.07 % (`examples/step_check.rs`,
/// docs/speed.md).
pub fn step_for_speed(speed_kmh: f64) -> f64 {
    let per_breakpoint = (0.2 / DEFAULT_STEP).round();
    let ratio = (speed_kmh / DEFAULT_STEP_SPEED_KMH).max(1.0);
    0.2 / (per_breakpoint * ratio - 1e-9).ceil()
}

/// Where the road of a manoeuvre comes from.
enum Placement<'r> {
    /// A bump shape placed `bump_distance` ahead of the front contact points.
    Bump(BumpShape),
    /// A profile in world coordinates, used as it is.
    Profile(&'r HeightProfile),
}

/// Settings of a manoeuvre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ManoeuvreSettings {
    /// Integration step, s (default [`DEFAULT_STEP`]).
    pub step: f64,
    /// Simulated time t_e, s (default 3).
    pub duration: f64,
    /// Distance from the front contact points to the bump's leading edge at t = 0, m (default 1.0).
    pub bump_distance: f64,
    /// Road sample spacing, m (default 0.01).
    pub dx: f64,
    /// The integrator (default [`IntegratorKind::Etdrk4Substeps`]).
    pub integrator: IntegratorKind,
}

impl Default for ManoeuvreSettings {
    fn default() -> Self {
        let integrator = IntegratorKind::default();
        Self {
            step: integrator.default_step(),
            duration: 3.0,
            bump_distance: 1.0,
            dx: DEFAULT_DX,
            integrator,
        }
    }
}

/// A prepared manoeuvre: model, road, initial state and time grid.
pub struct Manoeuvre<'m> {
    /// The vehicle.
    pub model: &'m Model,
    /// The road.
    pub road: HeightProfile,
    /// The steady initial state.
    pub initial: InitialState,
    /// The time grid.
    pub grid: TimeGrid,
    /// The integrator.
    pub integrator: IntegratorKind,
    /// The largest rate of the tyres' wheel-spin slip modes at the initial state, 1/s
    /// ([`slip_mode_rate`]): an explicit integrator needs step · rate within its stability
    /// limit. It grows as the speed falls (rate ∝ C_slip R² / (I V)).
    pub slip_mode_rate: f64,
    layout: SignalLayout,
    names: Vec<String>,
}

/// One simulation's outcome.
#[derive(Clone, Debug)]
pub struct Run {
    /// Recorded signals from the start step to the end.
    pub signals: Signals,
    /// CPU seconds of the calling thread.
    pub cpu_seconds: f64,
    /// Wall seconds.
    pub wall_seconds: f64,
}

impl<'m> Manoeuvre<'m> {
    /// Solves the initial state on the flat road and places `road`: a built-in bump
    /// `bump_distance` ahead of the front contact points, or the profile file read as it is.
    pub fn new(
        model: &'m Model,
        road: &Road,
        settings: &ManoeuvreSettings,
    ) -> Result<Self, SimulationError> {
        let shape = match road {
            Road::Bump(bump) => bump.shape(),
            Road::ProfileFile(path) => {
                return Self::on_profile(model, &HeightProfile::from_csv(path)?, settings)
            }
        };
        Self::placed(model, Placement::Bump(shape), settings)
    }

    /// A manoeuvre on `profile`, given in world coordinates (e.g. a flat road for tests).
    pub fn on_profile(
        model: &'m Model,
        profile: &HeightProfile,
        settings: &ManoeuvreSettings,
    ) -> Result<Self, SimulationError> {
        Self::placed(model, Placement::Profile(profile), settings)
    }

    /// A manoeuvre over the bump `shape`, placed `bump_distance` ahead of the front contact points
    /// (e.g. a scaled or swept bump, docs/design.md#13-robustness-and-real-time-alternatives).
    pub fn with_bump(
        model: &'m Model,
        shape: BumpShape,
        settings: &ManoeuvreSettings,
    ) -> Result<Self, SimulationError> {
        Self::placed(model, Placement::Bump(shape), settings)
    }

    fn placed(
        model: &'m Model,
        road: Placement<'_>,
        settings: &ManoeuvreSettings,
    ) -> Result<Self, SimulationError> {
        let grid = TimeGrid::new(settings.step, settings.duration)?;
        let reference = reference_schedule(model);
        let x_min = -20.0;
        let x_max = 20.0 + settings.duration * model.drive.as_ref().map_or(0.0, |d| d.speed) * 1.5;
        let flat = HeightProfile::flat(x_min, x_max)?;
        let initial = solve_equilibrium(model, &flat, &reference)?;
        let road = match road {
            Placement::Profile(p) => p.clone(),
            Placement::Bump(shape) => {
                let front = front_contact_x(model, &flat, &initial)?;
                let bump = SpeedBump {
                    leading_edge: front + settings.bump_distance,
                    shape: shape.clone(),
                };
                bump.profile(x_min, x_max, settings.dx)?
            }
        };
        let (layout, names) = SignalLayout::new(model);
        let slip_mode_rate = {
            let mut d = VehicleDynamics::new(model, &flat, reference, initial.seat_preload);
            let mut dy = vec![0.0; d.state_len()];
            d.rhs(0.0, &initial.y, &mut dy)?;
            slip_mode_rate(&mut d)
        };
        Ok(Self {
            model,
            road,
            initial,
            grid,
            integrator: settings.integrator,
            slip_mode_rate,
            layout,
            names,
        })
    }

    /// Errors when the explicit integrator's step is beyond its stability limit
    /// ([`Self::max_stable_step`]), naming the step, the speed, the limit and the remedies.
    pub fn check_stable(&self) -> Result<(), SimulationError> {
        self.check_stable_at(self.grid.step)
    }

    fn check_stable_at(&self, step: f64) -> Result<(), SimulationError> {
        let Some(h) = self.max_stable_step().filter(|&h| step > h) else {
            return Ok(());
        };
        let speed = self.model.drive.as_ref().map_or(0.0, |d| d.speed * 3.6);
        Err(SimulationError::Input(format!(
            "step = {step} s: {} is unstable or barely damped for the tyres' wheel-spin slip mode \
             at {speed:.1} km/h (rate {:.0} 1/s; usable for steps ≤ {h:.3e} s): use a smaller \
             step or integrator = etdrk4-substeps (the default, at 4 ms)",
            self.integrator.name(),
            self.slip_mode_rate
        )))
    }

    /// Runs the manoeuvre's integrator on `d` from step `start` (state `y`), recording into
    /// `signals` (the columns of [`Self::signal_names`]); `store(k, y)` sees every step's state.
    /// Refused ([`Self::check_stable`]) when the step is beyond the integrator's stability limit.
    pub fn integrate<R: RoadSurface + ?Sized>(
        &self,
        d: &mut VehicleDynamics<'_, R>,
        start: usize,
        y: &mut [f64],
        signals: &mut Signals,
        mut store: impl FnMut(usize, &[f64]),
    ) -> Result<(), SimulationError> {
        self.integrate_on(self.grid, d, start, y, signals, &mut store)
    }

    /// [`Self::integrate`] on `grid` (e.g. a controlled run's, whose step divides the control
    /// period) with the step hooks `hooks` ([`StepHooks`]).
    pub fn integrate_on<R: RoadSurface + ?Sized>(
        &self,
        grid: TimeGrid,
        d: &mut VehicleDynamics<'_, R>,
        start: usize,
        y: &mut [f64],
        signals: &mut Signals,
        hooks: &mut impl StepHooks<R>,
    ) -> Result<(), SimulationError> {
        self.check_stable_at(grid.step)?;
        let layout = &self.layout;
        let len = d.state_len();
        let (n, m) = (self.model.dof(), self.model.tyres.len());
        match self.integrator {
            IntegratorKind::Rk4 => Rk4::new(len, grid).run(d, start, y, layout, signals, hooks),
            IntegratorKind::Rk4FrozenMass => {
                Rk4::with_frozen_mass(len, grid).run(d, start, y, layout, signals, hooks)
            }
            IntegratorKind::Etdrk4 => {
                Etdrk4::new(n, m, grid).run(d, start, y, layout, signals, hooks)
            }
            IntegratorKind::Etdrk4Substeps => {
                Etdrk4::with_substeps(n, m, grid, ETDRK4_SUBSTEPS, MASS_REFRESH_STEPS)
                    .run(d, start, y, layout, signals, hooks)
            }
        }
    }

    /// The largest step at which the manoeuvre's explicit integrator is used for the
    /// wheel-spin slip modes ([`super::integrator::RK4_USABLE_LIMIT`]); None for ETDRK4 or
    /// without tyre contact.
    pub fn max_stable_step(&self) -> Option<f64> {
        let limit = self.integrator.slip_mode_limit()?;
        (self.slip_mode_rate > 0.0).then(|| limit / self.slip_mode_rate)
    }

    /// The same manoeuvre with ETDRK4 in place of an explicit integrator whose step is beyond
    /// [`Self::max_stable_step`] (RK4 at 1.25 ms below about 8.3 km/h); unchanged otherwise.
    /// For studies that sweep the speed.
    pub fn with_stable_integrator(mut self) -> Self {
        if self.max_stable_step().is_some_and(|h| self.grid.step > h) {
            self.integrator = IntegratorKind::Etdrk4;
        }
        self
    }

    /// Names of the recorded signal columns.
    pub fn signal_names(&self) -> &[String] {
        &self.names
    }

    /// Simulates from t = 0 with the seat schedule; `store(k, y)` sees the state at every step.
    pub fn simulate_with(
        &self,
        seat: &SeatSchedule,
        store: impl FnMut(usize, &[f64]),
    ) -> Result<Run, SimulationError> {
        self.simulate_from(seat, 0, &self.initial.y, store)
    }

    /// Simulates from t = 0 with the seat schedule.
    pub fn simulate(&self, seat: &SeatSchedule) -> Result<Run, SimulationError> {
        self.simulate_with(seat, |_, _| {})
    }

    /// The last step at or before time `t` that a restart ([`Self::simulate_from`]) from a
    /// stored state continues bit for bit like the full run: a multiple of the integrator's
    /// [`IntegratorKind::restart_interval`].
    pub fn restart_step_at_or_before(&self, t: f64) -> usize {
        let k = self.grid.step_at_or_before(t);
        k - k % self.integrator.restart_interval()
    }

    /// Simulates from step `start` with state `y0` (a state stored by an earlier run). The
    /// run continues bit for bit like the one that stored `y0` when `start` is a restart step
    /// ([`Self::restart_step_at_or_before`]); from another step the mass matrix is formed at
    /// other steps than in that run, so the two differ at the level of its lag.
    pub fn simulate_from(
        &self,
        seat: &SeatSchedule,
        start: usize,
        y0: &[f64],
        store: impl FnMut(usize, &[f64]),
    ) -> Result<Run, SimulationError> {
        let cpu = cpu_time::ThreadTime::now();
        let wall = Instant::now();
        let mut d = VehicleDynamics::new(
            self.model,
            &self.road,
            seat.clone(),
            self.initial.seat_preload,
        );
        let mut y = y0.to_vec();
        let mut signals = Signals {
            names: self.names.clone(),
            data: Vec::new(),
        };
        self.integrate(&mut d, start, &mut y, &mut signals, store)?;
        Ok(Run {
            signals,
            cpu_seconds: cpu.elapsed().as_secs_f64(),
            wall_seconds: wall.elapsed().as_secs_f64(),
        })
    }
}

/// The model's reference seat as a constant schedule (90 000 N/m, 1500 N·s/m for the truck).
pub fn reference_schedule(model: &Model) -> SeatSchedule {
    model
        .seat
        .as_ref()
        .map_or(SeatSchedule::constant(0.0, 0.0), |s| {
            SeatSchedule::constant(s.reference_stiffness, s.reference_damping)
        })
}

/// The largest x of the tyres' contact points at the initial state (the front axle's).
pub fn front_contact_x(
    model: &Model,
    flat: &HeightProfile,
    initial: &InitialState,
) -> Result<f64, SimulationError> {
    let mut d = VehicleDynamics::new(model, flat, reference_schedule(model), initial.seat_preload);
    let mut res = vec![0.0; model.dof()];
    d.net_forces(0.0, &initial.y, &mut res)?;
    d.out
        .tyres
        .iter()
        .filter(|o| o.penetration > 0.0)
        .map(|o| o.contact.x)
        .reduce(f64::max)
        .ok_or_else(|| {
            SimulationError::Input("no tyre touches the road at the initial state".into())
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_for_speed_keeps_the_distance_per_step_and_whole_steps_per_breakpoint() {
        // Up to 10 km/h the default step; above it 0.2 s / ceil(50 · V / 10 km/h).
        assert_eq!(step_for_speed(5.0), DEFAULT_STEP);
        assert_eq!(step_for_speed(10.0), 0.2 / 50.0);
        assert_eq!(step_for_speed(20.0), 0.2 / 100.0);
        assert_eq!(step_for_speed(12.5), 0.2 / 63.0);
        assert_eq!(step_for_speed(60.0), 0.2 / 300.0);
        for kmh in [10.0, 12.5, 15.0, 20.0, 40.0, 60.0] {
            let travel = kmh / 3.6 * step_for_speed(kmh);
            assert!(
                travel <= 10.0 / 3.6 * DEFAULT_STEP * (1.0 + 1e-12),
                "{kmh} km/h"
            );
        }
    }
}
