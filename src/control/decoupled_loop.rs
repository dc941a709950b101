//! A controller in closed loop with the seat-decoupled model (docs/limit.md): the seat on a
//! recorded cabin-floor motion, sampled every T_c, the command clipped, held and realised
//! through the first-order actuator lag, the end stops as a force. It is the quick test bench
//! for controllers (the full model's controlled simulation is in `simulation`); it leaves
//! out only the seat's reaction on the cabin.

use std::time::Instant;

use crate::simulation::controller::{Controller, EndStops, Measurement};
use crate::simulation::decoupled_seat::DecoupledSeat;

/// The loop's settings.
#[derive(Clone, Copy, Debug)]
pub struct LoopSettings {
    /// Control period T_c, s (a whole number of the record's steps).
    pub period: f64,
    /// Actuator time constant τ, s.
    pub lag: f64,
    /// Bounds of c and d.
    pub bounds: [(f64, f64); 2],
    /// The seat realised at t = 0, (c, d).
    pub initial: [f64; 2],
    /// End stops.
    pub stops: EndStops,
    /// Forward speed, m/s.
    pub speed: f64,
    /// Preview range and spacing, m.
    pub preview: (f64, f64),
}

/// The loop's outcome.
#[derive(Clone, Debug, Default)]
pub struct LoopRun {
    /// Seat acceleration at every step of the record, m/s².
    pub acceleration: Vec<f64>,
    /// Travel z − z₀ at every step, m.
    pub travel: Vec<f64>,
    /// Realised (c, d) at every step.
    pub realised: Vec<[f64; 2]>,
    /// The controller's compute per call, wall seconds.
    pub step_seconds: Vec<f64>,
    /// The controller's compute per call, CPU seconds of the calling thread (what the wall
    /// time is without the machine's other load).
    pub step_cpu_seconds: Vec<f64>,
}

/// Runs `controller` on `seat`'s record; `road(x)` is the road height at distance x travelled
/// by the front axle (the preview reads it ahead, with no noise).
pub fn run_decoupled(
    controller: &mut dyn Controller,
    seat: &DecoupledSeat,
    road: &dyn Fn(f64) -> f64,
    s: &LoopSettings,
) -> LoopRun {
    let (h, steps) = (seat.grid.step, seat.grid.steps);
    let per = ((s.period / h).round() as usize).max(1);
    let lag_decay = |dt: f64| {
        if s.lag > 0.0 {
            (-dt / s.lag).exp()
        } else {
            0.0
        }
    };
    let f = &seat.floor;
    let [um, km] = seat.half_step_floor();
    let z0 = seat.initial[0];
    let mut x = [seat.initial[0], seat.initial[1]];
    let mut realised = s.initial;
    let mut command = s.initial;
    let mut floor_velocity = 0.0;
    let count = (s.preview.0 / s.preview.1).floor() as usize + 1;
    let mut preview = vec![0.0; count];
    let mut run = LoopRun::default();
    let accel = |cd: [f64; 2], u: f64, kp: f64, x: [f64; 2]| {
        let force = seat.preload - cd[0] * (x[0] - z0) - cd[1] * x[1] + s.stops.force(x[0] - z0);
        force / seat.mass + u - kp * x[0]
    };
    controller.reset();
    for k in 0..=steps {
        let zdd = accel(realised, f[0][k], f[1][k], x);
        let a = f[2][k] + zdd * f[3][k] + 2.0 * x[1] * f[4][k] + x[0] * f[5][k];
        if k % per == 0 && k < steps {
            let t = k as f64 * h;
            let distance = s.speed * t;
            for (i, p) in preview.iter_mut().enumerate() {
                *p = road(distance + i as f64 * s.preview.1);
            }
            let m = Measurement {
                time: t,
                speed: s.speed,
                travel: x[0] - z0,
                relative_velocity: x[1],
                seat_velocity: floor_velocity + x[1] * f[3][k],
                seat_acceleration: a,
                floor_acceleration: f[2][k],
                preview: &preview,
                preview_spacing: s.preview.1,
            };
            let (clock, cpu) = (Instant::now(), cpu_time::ThreadTime::now());
            let c = controller.command(&m);
            run.step_cpu_seconds.push(cpu.elapsed().as_secs_f64());
            run.step_seconds.push(clock.elapsed().as_secs_f64());
            command = [
                c.stiffness.clamp(s.bounds[0].0, s.bounds[0].1),
                c.damping.clamp(s.bounds[1].0, s.bounds[1].1),
            ];
        }
        run.acceleration.push(a);
        run.travel.push(x[0] - z0);
        run.realised.push(realised);
        if k == steps {
            break;
        }
        // RK4 with the realised (c, d) following the held command exactly (the lag's
        // solution at the stage times).
        let at = |frac: f64| {
            let d = lag_decay(frac * h);
            [
                command[0] + (realised[0] - command[0]) * d,
                command[1] + (realised[1] - command[1]) * d,
            ]
        };
        let (c1, c2, c4) = (realised, at(0.5), at(1.0));
        let rate = |cd, u, kp, x: [f64; 2]| [x[1], accel(cd, u, kp, x)];
        let k1 = rate(c1, f[0][k], f[1][k], x);
        let k2 = rate(
            c2,
            um[k],
            km[k],
            [x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]],
        );
        let k3 = rate(
            c2,
            um[k],
            km[k],
            [x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]],
        );
        let k4 = rate(
            c4,
            f[0][k + 1],
            f[1][k + 1],
            [x[0] + h * k3[0], x[1] + h * k3[1]],
        );
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        realised = c4;
        floor_velocity += 0.5 * h * (f[2][k] + f[2][k + 1]);
    }
    run
}
