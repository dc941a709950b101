//! The seat-decoupled low-fidelity model (docs/design.md#12-multi-fidelity-optimisation): the 1-DOF
//! seat and driver on the recorded motion of the cabin floor under the seat.
//!
//! The seat body's slider is a prismatic joint along the cabin-fixed axis e with coordinate z; its
//! row of the equations of motion (paper eq. 12) is m e·a_G = F + m g⃗·e with F = −c(t) z − d(t)
//! ż + F₀ (docs/design.md#2-the-default-vehicle). Writing the centre of mass G = P + z e, with P
//! the cabin point under it at z = 0, e·a_G = e·a_P + z̈ + z e·ë, so
//!
//! z̈ = F/m + (g⃗·e − e·a_P) − κ z,   κ = e·(ω × (ω × e)),
//!
//! and the seat origin O = Q + z e (Q cabin-fixed) has the vertical acceleration
//! a_O,z = a_Q,z + z̈ e_z + 2 ż ė_z + z ë_z, ė = ω × e, ë = α × e + ω × (ω × e).
//! Every full run records the floor terms u = g⃗·e − e·a_P, κ, a_Q,z, e_z, ė_z, ë_z at each
//! step ([`floor_sample`], columns [`FLOOR_COLUMNS`]); given them, only (z, ż) is integrated
//! (RK4 on the same grid, floor terms at the half steps by 4-point cubic interpolation).
//! The seat's end stops ([`EndStops`], when the vehicle has them) join F beyond their travel,
//! as in the full model. The model is exact but for the seat's reaction on the cabin, which it
//! leaves out.

use super::integrator::TimeGrid;
use super::seat::SeatSchedule;
use super::signals::Signals;
pub use super::signals::{floor_sample, FLOOR_COLUMNS};
pub use super::slider::Slider;
use crate::model::elements::EndStops;

/// Which seat signal the decoupled model returns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeatOutput {
    /// Inertial vertical acceleration of the seat origin.
    Absolute,
    /// z̈, the acceleration along the slider relative to the cabin.
    Relative,
}

/// The recorded floor motion of one full run with the seat's data: the low-fidelity model.
#[derive(Clone, Debug, PartialEq)]
pub struct DecoupledSeat {
    /// The time grid of the recorded run.
    pub grid: TimeGrid,
    /// Seat + driver mass m, kg.
    pub mass: f64,
    /// Level-control preload F₀, N.
    pub preload: f64,
    /// (z, ż) at t = 0.
    pub initial: [f64; 2],
    /// The floor terms, one vector per [`FLOOR_COLUMNS`] entry, one value per step.
    pub floor: [Vec<f64>; 6],
    /// The seat's end stops, whose force joins F beyond their travel (none: a free slider).
    pub end_stops: Option<EndStops>,
    /// u and κ at the half steps t_k + h/2 (cubic interpolation), one value per step.
    midpoints: [Vec<f64>; 2],
}

/// A decoupled run: the signal and (z, ż) at every step.
#[derive(Clone, Debug, PartialEq)]
pub struct DecoupledRun {
    /// The seat signal, one value per step from the start step.
    pub signal: Vec<f64>,
    /// (z, ż) at every step from the start step.
    pub states: Vec<[f64; 2]>,
}

impl DecoupledSeat {
    /// The model from recorded floor terms (each of length `grid.steps + 1`).
    pub fn new(
        grid: TimeGrid,
        mass: f64,
        preload: f64,
        initial: [f64; 2],
        floor: [Vec<f64>; 6],
    ) -> DecoupledSeat {
        let mid = |i: usize| (0..grid.steps).map(|k| midpoint(&floor[i], k)).collect();
        let midpoints = [mid(0), mid(1)];
        DecoupledSeat {
            grid,
            mass,
            preload,
            initial,
            floor,
            end_stops: None,
            midpoints,
        }
    }

    /// The same with the seat's end stops `stops` (e.g. the model's, `model.seat.end_stops`).
    pub fn with_end_stops(mut self, stops: Option<EndStops>) -> Self {
        self.end_stops = stops;
        self
    }

    /// The end stops' force at travel `z`, N (0 inside their travel or without stops).
    pub fn end_stop_force(&self, z: f64) -> f64 {
        self.end_stops.map_or(0.0, |e| e.force(z))
    }

    /// dF/dz of the end stops at travel `z`, N/m (0 inside their travel or without stops):
    /// the term a linearisation of [`Self::simulate`]'s dynamics adds to −c.
    pub fn end_stop_slope(&self, z: f64) -> f64 {
        self.end_stops.map_or(0.0, |e| e.force_slope(z))
    }

    /// The model from a full run's signals (rows from t = 0) on `grid`, with the slider's end
    /// stops; `None` when the floor columns are missing or the row count does not match the
    /// grid.
    pub fn from_signals(
        signals: &Signals,
        grid: TimeGrid,
        slider: &Slider,
        preload: f64,
        initial: [f64; 2],
    ) -> Option<DecoupledSeat> {
        if signals.rows() != grid.steps + 1 {
            return None;
        }
        let column = |name: &str| signals.index(name).map(|c| signals.column(c));
        let floor = [
            column(FLOOR_COLUMNS[0])?,
            column(FLOOR_COLUMNS[1])?,
            column(FLOOR_COLUMNS[2])?,
            column(FLOOR_COLUMNS[3])?,
            column(FLOOR_COLUMNS[4])?,
            column(FLOOR_COLUMNS[5])?,
        ];
        Some(
            DecoupledSeat::new(grid, slider.mass, preload, initial, floor)
                .with_end_stops(slider.end_stops),
        )
    }

    /// u and κ at the half steps t_k + h/2, one value per step (the cubic interpolation
    /// [`DecoupledSeat::simulate`] uses).
    pub fn half_step_floor(&self) -> [&[f64]; 2] {
        [&self.midpoints[0], &self.midpoints[1]]
    }

    /// z̈ for seat parameters cd = [c, d], floor terms u, κ and state (z, ż).
    fn acceleration(&self, cd: [f64; 2], u: f64, kappa: f64, s: [f64; 2]) -> f64 {
        // 1/m is taken once per run: a division per stage would lengthen the serial chain.
        let inv_mass = 1.0 / self.mass;
        let mut f = self.preload - cd[0] * s[0] - cd[1] * s[1];
        let stop = self.end_stop_force(s[0]);
        if stop != 0.0 {
            f += stop;
        }
        f * inv_mass + u - kappa * s[0]
    }

    /// The seat signal at step k for state `s` with z̈ = `zdd`.
    fn output(&self, kind: SeatOutput, k: usize, s: [f64; 2], zdd: f64) -> f64 {
        match kind {
            SeatOutput::Relative => zdd,
            SeatOutput::Absolute => {
                let f = &self.floor;
                f[2][k] + zdd * f[3][k] + 2.0 * s[1] * f[4][k] + s[0] * f[5][k]
            }
        }
    }

    /// Integrates (z, ż) from step `start` with state `s0` to the end of the grid with the
    /// seat schedule `seat`: classical RK4, the floor terms interpolated at half steps.
    pub fn simulate(
        &self,
        seat: &SeatSchedule,
        kind: SeatOutput,
        start: usize,
        s0: [f64; 2],
    ) -> DecoupledRun {
        let (h, steps) = (self.grid.step, self.grid.steps);
        let len = steps + 1 - start.min(steps);
        let mut run = DecoupledRun {
            signal: Vec::with_capacity(len),
            states: Vec::with_capacity(len),
        };
        let start = start.min(steps);
        let cd = half_step_samples(seat, h, start, steps);
        let (u, kappa) = (&self.floor[0], &self.floor[1]);
        let (um, km) = (&self.midpoints[0], &self.midpoints[1]);
        let mut s = s0;
        for k in start..steps {
            let i = 2 * (k - start);
            let f = |cd: [f64; 2], u: f64, kp: f64, s: [f64; 2]| {
                [s[1], self.acceleration(cd, u, kp, s)]
            };
            let k1 = f(cd[i], u[k], kappa[k], s);
            run.states.push(s);
            run.signal.push(self.output(kind, k, s, k1[1]));
            let s2 = [s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]];
            let k2 = f(cd[i + 1], um[k], km[k], s2);
            let s3 = [s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]];
            let k3 = f(cd[i + 1], um[k], km[k], s3);
            let s4 = [s[0] + h * k3[0], s[1] + h * k3[1]];
            let k4 = f(cd[i + 2], u[k + 1], kappa[k + 1], s4);
            for i in 0..2 {
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        let last = cd[2 * (steps - start)];
        let zdd = self.acceleration(last, u[steps], kappa[steps], s);
        run.states.push(s);
        run.signal.push(self.output(kind, steps, s, zdd));
        run
    }
}

/// Floor term `f` at the midpoint of step k by 4-point cubic interpolation (quadratic or
/// linear at the ends of the record).
fn midpoint(f: &[f64], k: usize) -> f64 {
    let n = f.len();
    if k >= 1 && k + 2 < n {
        (9.0 * (f[k] + f[k + 1]) - f[k - 1] - f[k + 2]) / 16.0
    } else if k + 2 < n {
        (3.0 * f[k] + 6.0 * f[k + 1] - f[k + 2]) / 8.0
    } else if k >= 1 {
        (3.0 * f[k + 1] + 6.0 * f[k] - f[k - 1]) / 8.0
    } else {
        0.5 * (f[k] + f[k + 1])
    }
}

/// [c(t), d(t)] at t = i h/2 for i = 2 start … 2 steps, walking the spline's segments once
/// (the same interpolation as [`SeatSchedule`]: held outside the nodes, linear between).
fn half_step_samples(seat: &SeatSchedule, h: f64, start: usize, steps: usize) -> Vec<[f64; 2]> {
    let times = seat.node_times();
    let values: Vec<[f64; 2]> = times
        .iter()
        .map(|&t| [seat.stiffness(t), seat.damping(t)])
        .collect();
    let last = times.len() - 1;
    let mut segment = 0;
    (2 * start..=2 * steps)
        .map(|i| {
            let t = i as f64 * 0.5 * h;
            if t <= times[0] {
                return values[0];
            }
            if t >= times[last] {
                return values[last];
            }
            while times[segment + 1] <= t {
                segment += 1;
            }
            let (t0, t1) = (times[segment], times[segment + 1]);
            let r = (t - t0) / (t1 - t0);
            let (v0, v1) = (values[segment], values[segment + 1]);
            [v0[0] + r * (v1[0] - v0[0]), v0[1] + r * (v1[1] - v0[1])]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seat on a floor at rest in gravity with a constant schedule: the decoupled model is
    /// the damped oscillator z̈ = (−c z − d ż + F₀)/m − g, whose static point is z = (F₀ − m g)/c.
    #[test]
    fn oscillator_on_a_still_floor_settles_at_its_static_point() {
        let grid = TimeGrid::new(1e-3, 3.0).unwrap();
        let n = grid.steps + 1;
        let (m, c, d, g) = (105.0, 9.0e4, 1500.0, 9.81);
        let floor = [
            vec![-g; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![1.0; n],
            vec![0.0; n],
            vec![0.0; n],
        ];
        let seat_model = DecoupledSeat::new(grid, m, m * g + 900.0, [0.0, 0.0], floor);
        let schedule = SeatSchedule::constant(c, d);
        let run = seat_model.simulate(&schedule, SeatOutput::Relative, 0, [0.0, 0.0]);
        let z_static = 900.0 / c;
        let last = run.states.last().unwrap();
        assert!((last[0] - z_static).abs() < 1e-9 * z_static.max(1.0) + 1e-9);
        // The first half-period overshoots: a damped oscillator with ζ ≈ 0.26.
        let zeta = d / (2.0 * (c * m).sqrt());
        let overshoot = run.states.iter().map(|s| s[0]).fold(0.0, f64::max) / z_static - 1.0;
        let expected = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            (overshoot - expected).abs() < 1e-3,
            "{overshoot} vs {expected}"
        );
        assert!((run.signal[0] - 900.0 / m).abs() < 1e-12);
    }

    #[test]
    fn cubic_midpoint_is_exact_for_cubics() {
        let grid = TimeGrid::new(0.1, 1.0).unwrap();
        let cubic = |t: f64| 1.0 + t - 2.0 * t * t + 0.5 * t * t * t;
        let f: Vec<f64> = (0..=grid.steps).map(|k| cubic(grid.time(k))).collect();
        assert!((midpoint(&f, 4) - cubic(0.45)).abs() < 1e-12);
        let quadratic = |t: f64| 2.0 - t + 3.0 * t * t;
        let q: Vec<f64> = (0..=grid.steps).map(|k| quadratic(grid.time(k))).collect();
        assert!((midpoint(&q, 0) - quadratic(0.05)).abs() < 1e-12);
        assert!((midpoint(&q, 9) - quadratic(0.95)).abs() < 1e-12);
    }

    #[test]
    fn half_step_samples_match_the_schedule() {
        let seat = SeatSchedule::from_nodes(
            vec![0.2, 0.4, 0.6],
            vec![1e4, 3e4, 2e4],
            vec![100.0, 300.0, 200.0],
        )
        .unwrap();
        let samples = half_step_samples(&seat, 0.01, 3, 100);
        for (n, cd) in samples.iter().enumerate() {
            let t = (6 + n) as f64 * 0.005;
            assert!((cd[0] - seat.stiffness(t)).abs() < 1e-9, "c at {t}");
            assert!((cd[1] - seat.damping(t)).abs() < 1e-9, "d at {t}");
        }
    }
}
