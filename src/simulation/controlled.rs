//! A manoeuvre driven by a [`Controller`] on the sampled interface
//! (docs/control.md#the-sampled-interface): every control period T_c the controller is handed
//! the [`Measurement`] built from the state at t_k alone and returns (c, d), which is clipped to
//! the bounds, held over the period and realised through the first-order [`Actuator`]. Both
//! integrator families drive it through their step hooks; the loop allocates nothing.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::actuator::Actuator;
use super::controller::{Controller, Measurement, SeatCommand};
use super::integrator::{StepHooks, TimeGrid};
use super::manoeuvre::{reference_schedule, Manoeuvre, Run};
use super::recursive;
use super::road::RoadSurface;
use super::signals::Signals;
use super::vehicle::VehicleDynamics;
use crate::error::SimulationError;

/// Settings of the sampled controller interface: when the controller is called, what its
/// actuator and preview sensor are, and the bounds of its command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlSettings {
    /// Control period T_c, s (default 0.005). The run's integration step is the largest step
    /// at or below the manoeuvre's that divides T_c ([`Self::step_for`]), so that every sample
    /// falls on a step boundary.
    pub control_period: f64,
    /// Actuator time constant τ, s (default 0.01, a magnetorheological damper; 0: no lag).
    pub actuator_time_constant: f64,
    /// Preview range, m ahead of the front wheels (default 8; 0: a single sample at the
    /// wheels).
    pub preview_range: f64,
    /// Spacing of the preview samples, m (default 0.05).
    pub preview_spacing: f64,
    /// Standard deviation of the preview sensor's additive Gaussian noise, m (default 0).
    pub preview_noise_std: f64,
    /// Seed of the preview noise (default 0).
    pub preview_seed: u64,
    /// Stiffness bounds (c_min, c_max), N/m (default (1e4, 1.5e5), the paper's).
    pub stiffness_bounds: (f64, f64),
    /// Damping bounds (d_min, d_max), N·s/m (default (10, 4000), the paper's).
    pub damping_bounds: (f64, f64),
}

impl Default for ControlSettings {
    fn default() -> Self {
        Self {
            control_period: 0.005,
            actuator_time_constant: 0.01,
            preview_range: 8.0,
            preview_spacing: 0.05,
            preview_noise_std: 0.0,
            preview_seed: 0,
            stiffness_bounds: (1e4, 1.5e5),
            damping_bounds: (10.0, 4000.0),
        }
    }
}

impl ControlSettings {
    /// Errors naming the first field whose value is out of range.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| {
            (v.is_finite() && v > 0.0)
                .then_some(())
                .ok_or_else(|| format!("{name} = {v}: must be a finite value > 0"))
        };
        let non_negative = |name: &str, v: f64| {
            (v.is_finite() && v >= 0.0)
                .then_some(())
                .ok_or_else(|| format!("{name} = {v}: must be a finite value ≥ 0"))
        };
        let bounds = |name: &str, (lo, hi): (f64, f64)| {
            (lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi)
                .then_some(())
                .ok_or_else(|| {
                    format!("{name} = ({lo}, {hi}): must be finite with 0 ≤ lower ≤ upper")
                })
        };
        positive("control_period", self.control_period)?;
        non_negative("actuator_time_constant", self.actuator_time_constant)?;
        non_negative("preview_range", self.preview_range)?;
        positive("preview_spacing", self.preview_spacing)?;
        non_negative("preview_noise_std", self.preview_noise_std)?;
        bounds("stiffness_bounds", self.stiffness_bounds)?;
        bounds("damping_bounds", self.damping_bounds)
    }

    /// The integration step of a controlled run whose manoeuvre steps at `step`: the largest
    /// T_c / m (m = 1, 2, …) not above `step` (up to a relative 1e-9), so that the samples
    /// t_k = k·T_c are step boundaries and the step never grows (4 ms → 2.5 ms at T_c = 5 ms;
    /// 1.25 ms stays).
    pub fn step_for(&self, step: f64) -> f64 {
        self.control_period / self.steps_per_period(step) as f64
    }

    /// Integration steps per control period at the manoeuvre step `step` ([`Self::step_for`]).
    pub fn steps_per_period(&self, step: f64) -> usize {
        ((self.control_period / step) * (1.0 - 1e-9))
            .ceil()
            .max(1.0) as usize
    }

    /// Number of preview samples: 0, s, 2s, … up to the range.
    pub fn preview_len(&self) -> usize {
        (self.preview_range / self.preview_spacing + 1e-9).floor() as usize + 1
    }

    /// The command clipped to the bounds.
    pub fn clip(&self, c: SeatCommand) -> SeatCommand {
        let (s, d) = (self.stiffness_bounds, self.damping_bounds);
        SeatCommand {
            stiffness: c.stiffness.clamp(s.0, s.1),
            damping: c.damping.clamp(d.0, d.1),
        }
    }
}

/// The controller's compute time per call over a run, µs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComputeTimes {
    /// Median, µs.
    pub median_us: f64,
    /// 99th percentile (nearest rank), µs.
    pub p99_us: f64,
    /// Maximum, µs.
    pub max_us: f64,
}

impl ComputeTimes {
    /// The statistics of `seconds` (one entry per call); zeros for none.
    pub fn of(seconds: &[f64]) -> Self {
        if seconds.is_empty() {
            return Self {
                median_us: 0.0,
                p99_us: 0.0,
                max_us: 0.0,
            };
        }
        let mut sorted = seconds.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let rank = |p: f64| sorted[((p * n as f64).ceil() as usize).clamp(1, n) - 1] * 1e6;
        let median = if n % 2 == 1 {
            sorted[n / 2]
        } else {
            0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
        };
        Self {
            median_us: median * 1e6,
            p99_us: rank(0.99),
            max_us: sorted[n - 1] * 1e6,
        }
    }
}

/// Runs `call` (a controller's `command`) and appends its wall seconds to `wall` and its
/// thread CPU seconds to `cpu`. The CPU interval encloses the wall one: it includes the wall
/// clock's two reads and part of its own (a thread CPU clock read is a system call, about
/// 1–2 µs here). Allocates nothing when the vectors have room.
pub fn timed_call<R>(wall: &mut Vec<f64>, cpu: &mut Vec<f64>, call: impl FnOnce() -> R) -> R {
    let cpu_clock = cpu_time::ThreadTime::now();
    let clock = Instant::now();
    let out = call();
    wall.push(clock.elapsed().as_secs_f64());
    cpu.push(cpu_clock.elapsed().as_secs_f64());
    out
}

/// One controlled simulation's outcome.
#[derive(Clone, Debug)]
pub struct ControlledRun {
    /// The simulation (signals on the controlled run's grid, [`ControlSettings::step_for`]).
    pub run: Run,
    /// The integration step used, s.
    pub step: f64,
    /// The sample times t_k = k·T_c, s.
    pub sample_times: Vec<f64>,
    /// The commands after clipping, one per sample.
    pub commands: Vec<SeatCommand>,
    /// Wall seconds of each `command` call (std::time::Instant), one per sample: the
    /// controller's compute plus whatever the machine's scheduler added.
    pub command_seconds: Vec<f64>,
    /// Thread CPU seconds of each `command` call (`cpu_time::ThreadTime`), one per sample:
    /// the controller's own compute, without the time its thread was not running.
    pub command_cpu_seconds: Vec<f64>,
}

impl ControlledRun {
    /// Median, 99th percentile and maximum of the controller's own compute per call (its
    /// thread's CPU time: what a dedicated core would spend).
    pub fn compute_times(&self) -> ComputeTimes {
        ComputeTimes::of(&self.command_cpu_seconds)
    }

    /// The same statistics of the wall time per call (the compute plus the scheduler's
    /// delays on a shared machine).
    pub fn wall_times(&self) -> ComputeTimes {
        ComputeTimes::of(&self.command_seconds)
    }
}

impl Manoeuvre<'_> {
    /// Simulates the manoeuvre from t = 0 on its own road with `controller` setting the seat
    /// through the sampled interface (`settings`, validated first).
    pub fn simulate_controlled(
        &self,
        controller: &mut dyn Controller,
        settings: &ControlSettings,
    ) -> Result<ControlledRun, SimulationError> {
        simulate_controlled_on_road(self, &self.road, controller, settings)
    }
}

/// [`Manoeuvre::simulate_controlled`] over any road surface (e.g. an ISO 8608 road), from the
/// manoeuvre's initial state with its integrator. The seat starts at the model's reference
/// (c, d), its setting through the steady rolling before t = 0; the first command is taken at
/// t = 0.
pub fn simulate_controlled_on_road<R: RoadSurface + ?Sized>(
    manoeuvre: &Manoeuvre<'_>,
    road: &R,
    controller: &mut dyn Controller,
    settings: &ControlSettings,
) -> Result<ControlledRun, SimulationError> {
    settings.validate().map_err(SimulationError::Input)?;
    let model = manoeuvre.model;
    if model.seat.is_none() {
        return Err(SimulationError::Input(
            "a controlled run needs a vehicle with a seat".into(),
        ));
    }
    let cpu = cpu_time::ThreadTime::now();
    let wall = Instant::now();
    let per_period = settings.steps_per_period(manoeuvre.grid.step);
    let step = settings.control_period / per_period as f64;
    let duration = manoeuvre.grid.time(manoeuvre.grid.steps);
    let grid = TimeGrid::new(step, duration)?;
    let reference = reference_schedule(model);
    let mut d = VehicleDynamics::new(
        model,
        road,
        reference.clone(),
        manoeuvre.initial.seat_preload,
    );
    let initial = SeatCommand {
        stiffness: reference.stiffness(0.0),
        damping: reference.damping(0.0),
    };
    d.actuator = Some(Actuator::at_rest(settings.actuator_time_constant, initial));
    controller.reset();
    let mut sampler = Sampler::new(controller, settings, per_period, grid, model.tyres.len());
    let mut y = manoeuvre.initial.y.clone();
    let mut signals = Signals {
        names: manoeuvre.signal_names().to_vec(),
        data: Vec::new(),
    };
    manoeuvre.integrate_on(grid, &mut d, 0, &mut y, &mut signals, &mut sampler)?;
    Ok(ControlledRun {
        run: Run {
            signals,
            cpu_seconds: cpu.elapsed().as_secs_f64(),
            wall_seconds: wall.elapsed().as_secs_f64(),
        },
        step,
        sample_times: sampler.times,
        commands: sampler.commands,
        command_seconds: sampler.seconds,
        command_cpu_seconds: sampler.cpu_seconds,
    })
}

/// The step hooks of a controlled run: at every `per_period`-th step, the measurement, the
/// controller's call (timed) and the actuator's new period. Its buffers are sized up front.
struct Sampler<'c> {
    controller: &'c mut dyn Controller,
    settings: &'c ControlSettings,
    per_period: usize,
    /// Tyres of the front axle (the largest wheel-centre x at the first sample, within 0.5 m).
    front: Vec<usize>,
    preview: Vec<f64>,
    noise: Option<ChaCha8Rng>,
    times: Vec<f64>,
    commands: Vec<SeatCommand>,
    seconds: Vec<f64>,
    cpu_seconds: Vec<f64>,
}

impl<'c> Sampler<'c> {
    fn new(
        controller: &'c mut dyn Controller,
        settings: &'c ControlSettings,
        per_period: usize,
        grid: TimeGrid,
        tyres: usize,
    ) -> Self {
        let samples = grid.steps.div_ceil(per_period);
        Self {
            controller,
            settings,
            per_period,
            front: Vec::with_capacity(tyres),
            preview: vec![0.0; settings.preview_len()],
            noise: (settings.preview_noise_std > 0.0)
                .then(|| ChaCha8Rng::seed_from_u64(settings.preview_seed)),
            times: Vec::with_capacity(samples),
            commands: Vec::with_capacity(samples),
            seconds: Vec::with_capacity(samples),
            cpu_seconds: Vec::with_capacity(samples),
        }
    }

    /// The preview from the state in `d`: road heights ahead of the front wheel centres, the
    /// mean over the front wheels' tracks, plus the sensor's noise.
    fn fill_preview<R: RoadSurface + ?Sized>(&mut self, d: &VehicleDynamics<'_, R>) {
        let (model, ws) = (d.model, &d.ws);
        let centre = |i: usize| {
            let t = &model.tyres[i];
            ws.rotation[t.link] * t.centre + ws.position[t.link]
        };
        if self.front.is_empty() {
            let x_max = (0..model.tyres.len())
                .map(|i| centre(i).x)
                .fold(f64::NEG_INFINITY, f64::max);
            self.front
                .extend((0..model.tyres.len()).filter(|&i| centre(i).x > x_max - 0.5));
        }
        let spacing = self.settings.preview_spacing;
        let share = 1.0 / self.front.len().max(1) as f64;
        for (j, h) in self.preview.iter_mut().enumerate() {
            let ahead = j as f64 * spacing;
            let sum: f64 = self
                .front
                .iter()
                .map(|&i| {
                    let c = centre(i);
                    d.road.height(c.x + ahead, c.y)
                })
                .sum();
            *h = sum * share;
        }
        if let Some(rng) = &mut self.noise {
            let std = self.settings.preview_noise_std;
            for h in &mut self.preview {
                *h += std * standard_normal(rng);
            }
        }
    }
}

/// A standard normal draw (Box–Muller).
fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>();
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl<R: RoadSurface + ?Sized> StepHooks<R> for Sampler<'_> {
    fn store(&mut self, _k: usize, _y: &[f64]) {}

    fn sample(
        &mut self,
        k: usize,
        t: f64,
        y: &[f64],
        d: &mut VehicleDynamics<'_, R>,
    ) -> Result<bool, SimulationError> {
        if !k.is_multiple_of(self.per_period) {
            return Ok(false);
        }
        let model = d.model;
        let Some(seat) = &model.seat else {
            return Ok(false);
        };
        let n = model.dof();
        let c = seat.coordinate;
        let origin = &model.bodies[seat.body].frame.offset;
        let seat_velocity = recursive::point_velocity(&d.ws, Some(seat.link), origin).z;
        let (acc, floor) = d.seat_and_base_acceleration(y);
        self.fill_preview(d);
        let m = Measurement {
            time: t,
            speed: model
                .drive
                .as_ref()
                .map_or(0.0, |dr| y[n + dr.speed_coordinate]),
            travel: y[c],
            relative_velocity: y[n + c],
            seat_velocity,
            seat_acceleration: acc.z,
            floor_acceleration: floor.z,
            preview: &self.preview,
            preview_spacing: self.settings.preview_spacing,
        };
        let controller = &mut *self.controller;
        let raw = timed_call(&mut self.seconds, &mut self.cpu_seconds, || {
            controller.command(&m)
        });
        if !(raw.stiffness.is_finite() && raw.damping.is_finite()) {
            return Err(SimulationError::Input(format!(
                "controller '{}' commanded c = {}, d = {} at t = {t} s: must be finite",
                self.controller.name(),
                raw.stiffness,
                raw.damping
            )));
        }
        let command = self.settings.clip(raw);
        self.times.push(t);
        self.commands.push(command);
        let Some(actuator) = &mut d.actuator else {
            return Ok(false);
        };
        let before = actuator.realised(t);
        actuator.command(t, command);
        Ok(actuator.realised(t) != before)
    }
}
