//! The seat alone on a vertical shaker (docs/design.md#16-what-seat-laboratories-measure): the
//! 1-DOF seat and driver, level-controlled to mid-travel, on a prescribed floor acceleration
//! a_f(t), its suspension set by a [`Controller`] and limited by its [`EndStops`]:
//!
//!   m z̈ = −c z − d ż + F_stop(z) − m a_f,   a_seat = a_f + z̈
//!
//! (z the travel from mid-travel; the preload cancels gravity). Classical RK4 with step 2·h on a
//! floor record of step h (the odd samples are the half steps); the controller is called every
//! `control_every` steps (t_k = k·T_c) with the sensors' values at t_k, and its command,
//! clipped to the bounds, is held until the next call and realised through the first-order
//! actuator lag τ ṡ = u − s of the control study (docs/control.md#the-sampled-interface),
//! solved exactly at the stage times, its first stage's value chosen so that RK4's weights
//! integrate the exponential exactly over the step (so that τ → 0 tends to τ = 0, realised at
//! once). The seat starts realised at [`Rig::initial`].

use std::f64::consts::PI;

use nalgebra::Complex;

use super::spectra::FloorMotion;
use crate::simulation::controlled::timed_call;
use crate::simulation::controller::{Controller, EndStops, Measurement, SeatCommand};

/// The rig's seat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rig {
    /// Suspended mass m (seat frame + driver), kg.
    pub mass: f64,
    /// Stiffness bounds (c_min, c_max), N/m.
    pub stiffness_bounds: (f64, f64),
    /// Damping bounds (d_min, d_max), N·s/m.
    pub damping_bounds: (f64, f64),
    /// The end stops.
    pub end_stops: EndStops,
    /// Rig steps between two controller calls (≥ 1).
    pub control_every: usize,
    /// Actuator time constant τ, s (0: no lag).
    pub actuator_lag: f64,
    /// The seat realised at t = 0 (the nominal seat).
    pub initial: SeatCommand,
}

/// One rig run, one value per rig step (2·h) from t = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct RigRun {
    /// Rig step, s.
    pub step: f64,
    /// Floor acceleration a_f, m/s².
    pub floor: Vec<f64>,
    /// Seat acceleration a_f + z̈, m/s².
    pub seat: Vec<f64>,
    /// Travel z, m.
    pub travel: Vec<f64>,
    /// Rig steps at which the seat entered an end stop (|z| crossing the free travel outwards).
    pub end_stop_entries: Vec<usize>,
    /// Wall seconds of each `command` call (std::time::Instant), one per call.
    pub command_seconds: Vec<f64>,
    /// Thread CPU seconds of each `command` call (`cpu_time::ThreadTime`), one per call: the
    /// controller's own compute, without the time its thread was not running.
    pub command_cpu_seconds: Vec<f64>,
}

impl Rig {
    /// z̈ for the command `cmd`, floor acceleration `a_f` and state (z, ż).
    fn acceleration(&self, cmd: SeatCommand, a_f: f64, s: [f64; 2]) -> f64 {
        let force = -cmd.stiffness * s[0] - cmd.damping * s[1] + self.end_stops.force(s[0]);
        force / self.mass - a_f
    }

    /// The command clipped to the bounds.
    fn clip(&self, cmd: SeatCommand) -> SeatCommand {
        SeatCommand {
            stiffness: cmd
                .stiffness
                .clamp(self.stiffness_bounds.0, self.stiffness_bounds.1),
            damping: cmd
                .damping
                .clamp(self.damping_bounds.0, self.damping_bounds.1),
        }
    }

    /// Runs `controller` on `floor` from rest at mid-travel.
    pub fn run(&self, floor: &FloorMotion, controller: &mut dyn Controller) -> RigRun {
        controller.reset();
        let (a, v) = (&floor.acceleration, &floor.velocity);
        let steps = (a.len().saturating_sub(1)) / 2;
        let h = 2.0 * floor.step;
        let mut run = RigRun {
            step: h,
            floor: Vec::with_capacity(steps + 1),
            seat: Vec::with_capacity(steps + 1),
            travel: Vec::with_capacity(steps + 1),
            // An entry needs a step outside after one inside: at most one per two steps.
            end_stop_entries: Vec::with_capacity(steps / 2 + 1),
            command_seconds: Vec::with_capacity(steps / self.control_every.max(1) + 1),
            command_cpu_seconds: Vec::with_capacity(steps / self.control_every.max(1) + 1),
        };
        let mut s = [0.0, 0.0];
        let mut realised = self.initial;
        let mut cmd = realised;
        let decay = |frac: f64| {
            if self.actuator_lag > 0.0 {
                (-frac * h / self.actuator_lag).exp()
            } else {
                0.0
            }
        };
        let (half, whole) = (decay(0.5), decay(1.0));
        // The first stage's share of the old seat: RK4 weighs the stages 1/6, 4/6, 1/6, so
        // the realised e^{−t/τ} at the half and whole step and this value at t_k integrate
        // the exact mean (τ/h)(1 − e^{−h/τ}) over the step. It is e^{0} = 1 to O((h/τ)⁴) for a
        // resolved lag and → 0 as τ → 0, where the seat is the command over the whole step
        // (the point value 1 would leave a sixth of the old seat in every commanded step).
        let first = if self.actuator_lag > 0.0 {
            let mean = -self.actuator_lag / h * (-h / self.actuator_lag).exp_m1();
            (6.0 * mean - 4.0 * half - whole).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let toward = |from: SeatCommand, to: SeatCommand, d: f64| SeatCommand {
            stiffness: to.stiffness + (from.stiffness - to.stiffness) * d,
            damping: to.damping + (from.damping - to.damping) * d,
        };
        let mut outside = false;
        for k in 0..=steps {
            let i = 2 * k;
            if k % self.control_every.max(1) == 0 {
                let m = Measurement {
                    time: k as f64 * h,
                    speed: 0.0,
                    travel: s[0],
                    relative_velocity: s[1],
                    seat_velocity: v[i] + s[1],
                    // At t_k⁻: the realised seat before the new command acts.
                    seat_acceleration: a[i] + self.acceleration(realised, a[i], s),
                    floor_acceleration: a[i],
                    preview: &[],
                    preview_spacing: 0.0,
                };
                // Timed as the controlled simulation times it.
                let raw = timed_call(
                    &mut run.command_seconds,
                    &mut run.command_cpu_seconds,
                    || controller.command(&m),
                );
                cmd = self.clip(raw);
                if self.actuator_lag <= 0.0 {
                    realised = cmd;
                }
            }
            let (c1, c2, c4) = (
                toward(realised, cmd, first),
                toward(realised, cmd, half),
                toward(realised, cmd, whole),
            );
            let k1 = [s[1], self.acceleration(c1, a[i], s)];
            run.floor.push(a[i]);
            run.seat.push(a[i] + k1[1]);
            run.travel.push(s[0]);
            let now_outside = s[0].abs() > self.end_stops.travel;
            if now_outside && !outside {
                run.end_stop_entries.push(k);
            }
            outside = now_outside;
            if k == steps {
                break;
            }
            let stage = |s: [f64; 2], d: [f64; 2], f: f64| [s[0] + f * d[0], s[1] + f * d[1]];
            let s2 = stage(s, k1, 0.5 * h);
            let k2 = [s2[1], self.acceleration(c2, a[i + 1], s2)];
            let s3 = stage(s, k2, 0.5 * h);
            let k3 = [s3[1], self.acceleration(c2, a[i + 1], s3)];
            let s4 = stage(s, k3, h);
            let k4 = [s4[1], self.acceleration(c4, a[i + 2], s4)];
            for j in 0..2 {
                s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            realised = c4;
        }
        run
    }
}

/// The analytic transmissibility |a_seat/a_f| of a passive linear seat (mass `m`, stiffness
/// `c`, damping `d`) at `f` Hz: |(c + jωd) / (c − ω²m + jωd)|.
pub fn passive_transmissibility(m: f64, c: f64, d: f64, f: f64) -> f64 {
    let w = 2.0 * PI * f;
    (Complex::new(c, w * d) / Complex::new(c - w * w * m, w * d)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::laws::{by_name, LawDesign};

    const NOMINAL: SeatCommand = SeatCommand {
        stiffness: 9.0e4,
        damping: 1500.0,
    };

    fn rig(lag: f64) -> Rig {
        Rig {
            mass: 123.0,
            stiffness_bounds: (1e4, 1.5e5),
            damping_bounds: (10.0, 4000.0),
            end_stops: EndStops {
                travel: 0.075,
                stiffness: 2e5,
                progressive_stiffness: 1e9,
            },
            control_every: 2,
            actuator_lag: lag,
            initial: NOMINAL,
        }
    }

    /// a_f = Σ A cos(ωt + φ) of three lines (2, 5.3, 11 Hz) at step `step`, `n` samples,
    /// with its exact velocity.
    fn floor(step: f64, n: usize) -> FloorMotion {
        let lines = [(2.0, 1.5, 0.3), (5.3, 1.0, 1.1), (11.0, 0.7, 2.0)];
        let at = |t: f64, d: bool| -> f64 {
            lines
                .iter()
                .map(|&(f, a, p)| {
                    let w = 2.0 * PI * f;
                    if d {
                        a / w * ((w * t + p).sin() - p.sin())
                    } else {
                        a * (w * t + p).cos()
                    }
                })
                .sum()
        };
        FloorMotion {
            step,
            acceleration: (0..n).map(|k| at(k as f64 * step, false)).collect(),
            velocity: (0..n).map(|k| at(k as f64 * step, true)).collect(),
        }
    }

    fn skyhook() -> Box<dyn Controller> {
        let design = LawDesign {
            passive: NOMINAL,
            schedule: None,
            design_arrival: 0.0,
            design_speed: 0.0,
            skyhook: 2000.0,
            groundhook: 1000.0,
            hybrid: (2000.0, 1000.0),
            damping_bounds: (10.0, 4000.0),
        };
        by_name("skyhook", &design).unwrap()
    }

    /// The rig as it was before the actuator lag (the command, clipped, acts at once and is
    /// held over the control period), written out again as the reference.
    fn held_command_rig(r: &Rig, floor: &FloorMotion, c: &mut dyn Controller) -> Vec<f64> {
        c.reset();
        let (a, v, h) = (&floor.acceleration, &floor.velocity, 2.0 * floor.step);
        let steps = (a.len() - 1) / 2;
        let mut s = [0.0, 0.0];
        let mut cmd = r.initial;
        let mut seat = Vec::new();
        for k in 0..=steps {
            let i = 2 * k;
            if k % r.control_every == 0 {
                let m = Measurement {
                    time: k as f64 * h,
                    speed: 0.0,
                    travel: s[0],
                    relative_velocity: s[1],
                    seat_velocity: v[i] + s[1],
                    seat_acceleration: a[i] + r.acceleration(cmd, a[i], s),
                    floor_acceleration: a[i],
                    preview: &[],
                    preview_spacing: 0.0,
                };
                cmd = r.clip(c.command(&m));
            }
            let f = |s: [f64; 2], j: usize| [s[1], r.acceleration(cmd, a[j], s)];
            let k1 = f(s, i);
            seat.push(a[i] + k1[1]);
            if k == steps {
                break;
            }
            let k2 = f([s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]], i + 1);
            let k3 = f([s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]], i + 1);
            let k4 = f([s[0] + h * k3[0], s[1] + h * k3[1]], i + 2);
            for j in 0..2 {
                s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        seat
    }

    /// With τ = 0 the rig is the held-command rig it was before the lag (to the bit), and it
    /// tends to it as τ → 0 (as τ/h: within 10⁻³ of the seat's peak at τ = 1 µs, 10⁻⁵ at
    /// 10 ns), for a law whose command changes every period; with τ = 10 ms it is not.
    #[test]
    fn no_lag_is_the_held_command_rig() {
        let f = floor(1.25e-3, 4001);
        let want = held_command_rig(&rig(0.0), &f, skyhook().as_mut());
        let max = want.iter().fold(0.0, |m: f64, a| m.max(a.abs()));
        let worst = |lag: f64| {
            let got = rig(lag).run(&f, skyhook().as_mut());
            assert_eq!(got.seat.len(), want.len());
            got.seat
                .iter()
                .zip(&want)
                .fold(0.0, |m: f64, (g, w)| m.max((g - w).abs()))
                / max
        };
        assert_eq!(worst(0.0), 0.0);
        let (w6, w8, w2) = (worst(1e-6), worst(1e-8), worst(1e-2));
        eprintln!("worst |Δa_seat| / max: τ = 1 µs {w6:.2e}, 10 ns {w8:.2e}, 10 ms {w2:.2e}");
        assert!(w6 < 1e-3 && w8 < 1e-5, "{w6} {w8}");
        assert!(w2 > 1e-2, "{w2}");
    }

    /// Commands the nominal stiffness and damping `damping` from t = 0; records each call's
    /// measurement (t, z, ż, a_seat).
    struct Step {
        damping: f64,
        seen: Vec<[f64; 4]>,
    }

    impl Controller for Step {
        fn name(&self) -> &str {
            "step"
        }
        fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
            self.seen
                .push([m.time, m.travel, m.relative_velocity, m.seat_acceleration]);
            SeatCommand {
                stiffness: NOMINAL.stiffness,
                damping: self.damping,
            }
        }
    }

    /// A step of the damping command from d₀ = 1500 to 3500 N·s/m at t = 0 is realised as
    /// d₀ + (3500 − d₀)(1 − e^{−t/τ}): the damping recovered from each call's measured seat
    /// acceleration, d = (F_stop(z) − c z − m a_seat)/ż, follows it to 10⁻⁸; and the travel
    /// is the lagged ODE's (z, ż, d with τ ḋ = u − d, RK4 at 10 µs) to 10⁻⁶ of its peak.
    #[test]
    fn a_step_command_is_realised_through_the_lag() {
        let (tau, d1) = (0.01, 3500.0);
        let r = rig(tau);
        let f = floor(1.25e-3, 241);
        let mut step = Step {
            damping: d1,
            seen: Vec::new(),
        };
        let run = r.run(&f, &mut step);
        let mut checked = 0;
        for &[t, z, zd, a] in &step.seen {
            if zd.abs() < 1e-4 {
                continue;
            }
            let d = (r.end_stops.force(z) - NOMINAL.stiffness * z - r.mass * a) / zd;
            let want = d1 + (NOMINAL.damping - d1) * (-t / tau).exp();
            assert!((d - want).abs() < 1e-8 * d1, "t = {t}: {d} vs {want}");
            checked += 1;
        }
        assert!(checked > 50, "{checked}");
        // The reference: the continuous ODE with the lag as a state, at a fine step.
        let floor_at = |t: f64| {
            [(2.0, 1.5, 0.3), (5.3, 1.0, 1.1), (11.0, 0.7, 2.0)]
                .iter()
                .map(|&(fr, amp, p): &(f64, f64, f64)| amp * (2.0 * PI * fr * t + p).cos())
                .sum::<f64>()
        };
        let rhs = |t: f64, x: [f64; 3]| {
            let force = -NOMINAL.stiffness * x[0] - x[2] * x[1] + r.end_stops.force(x[0]);
            [x[1], force / r.mass - floor_at(t), (d1 - x[2]) / tau]
        };
        let (dt, mut x) = (1e-5, [0.0, 0.0, NOMINAL.damping]);
        let mut peak: f64 = 0.0;
        let mut worst: f64 = 0.0;
        for (k, &z) in run.travel.iter().enumerate() {
            let t = k as f64 * run.step;
            worst = worst.max((z - x[0]).abs());
            peak = peak.max(z.abs());
            for j in 0..250 {
                let t = t + j as f64 * dt;
                let add = |x: [f64; 3], d: [f64; 3], s: f64| {
                    [x[0] + s * d[0], x[1] + s * d[1], x[2] + s * d[2]]
                };
                let k1 = rhs(t, x);
                let k2 = rhs(t + 0.5 * dt, add(x, k1, 0.5 * dt));
                let k3 = rhs(t + 0.5 * dt, add(x, k2, 0.5 * dt));
                let k4 = rhs(t + dt, add(x, k3, dt));
                for i in 0..3 {
                    x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
        }
        assert!(worst < 1e-6 * peak, "{worst} of {peak}");
    }
}
