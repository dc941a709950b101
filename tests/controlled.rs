//! The sampled controller interface against the continuous seat (docs/control.md): a constant
//! controller is the passive seat bit for bit, sampled skyhook at one step without lag is the
//! continuous law to within the zero-order hold's first-order error, and a controller sees
//! only the state at its own sample time.

use seatopt::control::laws::{SemiActive, TimeSchedule};
use seatopt::model::Model;
use seatopt::simulation::controlled::ControlSettings;
use seatopt::simulation::controller::{Controller, Measurement, SeatCommand};
use seatopt::simulation::integrator::IntegratorKind;
use seatopt::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, Road};
use seatopt::simulation::seat::{SeatSchedule, SemiActiveDamping};
use seatopt::simulation::signals::Signals;

/// The sharp bump for 1.5 s (the front axle over it and the rear onto it) with `integrator`
/// at `step`.
fn manoeuvre(model: &Model, integrator: IntegratorKind, step: f64) -> Manoeuvre<'_> {
    let settings = ManoeuvreSettings {
        step,
        duration: 1.5,
        integrator,
        ..ManoeuvreSettings::default()
    };
    Manoeuvre::new(model, &Road::Bump(Bump::Sharp), &settings).expect("the sharp-bump manoeuvre")
}

/// Peak |a| and RMS of the seat acceleration.
fn peak_and_rms(s: &Signals) -> (f64, f64) {
    let a = s.column(s.index("seat_acc_mps2").unwrap());
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let rms = (a.iter().map(|v| v * v).sum::<f64>() / a.len() as f64).sqrt();
    (peak, rms)
}

const FAMILIES: [IntegratorKind; 2] = [
    IntegratorKind::Rk4FrozenMass,
    IntegratorKind::Etdrk4Substeps,
];

#[test]
fn a_constant_controller_is_the_passive_seat_bit_for_bit() {
    let model = Model::default_vehicle();
    let seat = model.seat.as_ref().unwrap();
    let reference = SeatCommand {
        stiffness: seat.reference_stiffness,
        damping: seat.reference_damping,
    };
    let other = SeatCommand {
        stiffness: 4.2e4,
        damping: 700.0,
    };
    for integrator in FAMILIES {
        let settings = ControlSettings::default();
        let step = settings.step_for(integrator.default_step());
        let m = manoeuvre(&model, integrator, step);
        // The seat starts at its reference (c, d): with the default lag a constant reference
        // command is the reference seat; without lag any constant command is its own seat.
        for (command, lag) in [(reference, 0.01), (other, 0.0)] {
            let settings = ControlSettings {
                actuator_time_constant: lag,
                ..ControlSettings::default()
            };
            let passive = m
                .simulate(&SeatSchedule::constant(command.stiffness, command.damping))
                .unwrap();
            let mut constant = seatopt::control::laws::Passive(command);
            let controlled = m.simulate_controlled(&mut constant, &settings).unwrap();
            assert_eq!(controlled.step, step);
            assert_eq!(controlled.run.signals.names, passive.signals.names);
            let same = controlled.run.signals.data == passive.signals.data;
            assert!(
                same,
                "{} with τ = {lag}: not bit for bit",
                integrator.name()
            );
            assert_eq!(controlled.commands.len(), controlled.command_seconds.len());
            // One CPU time per call; the calls' CPU intervals nest inside the run's own (the
            // same thread clock), so they sum to at most the run's CPU time; and the typical
            // call's CPU time exceeds its wall time only by the clock reads it encloses (a
            // thread CPU clock read is a system call of 1–2 µs; single calls can take longer
            // when the first read faults in the clock's pages, so the median is checked).
            let cpu = &controlled.command_cpu_seconds;
            assert_eq!(cpu.len(), controlled.commands.len());
            assert!(cpu.iter().all(|&c| c >= 0.0));
            let total: f64 = cpu.iter().sum();
            assert!(
                total <= controlled.run.cpu_seconds + 1e-6,
                "calls {total} s of CPU in a run of {} s",
                controlled.run.cpu_seconds
            );
            let mut excess: Vec<f64> = cpu
                .iter()
                .zip(&controlled.command_seconds)
                .map(|(c, w)| c - w)
                .collect();
            excess.sort_by(f64::total_cmp);
            let median = excess[excess.len() / 2];
            assert!(median <= 5e-6, "median CPU − wall {median} s");
        }
    }
}

/// Sampled skyhook at T_c = one step without lag holds the law's damping of t_k over the
/// step, where the continuous law re-evaluates it at every stage: a zero-order hold, whose
/// error is first order in the step. Measured on the sharp bump (1.5 s): the relative change
/// of the seat acceleration's peak and RMS, at h and h/2, for each integrator family.
#[test]
fn sampled_skyhook_at_one_step_without_lag_is_the_continuous_law() {
    let model = Model::default_vehicle();
    let passive = SeatCommand {
        stiffness: 9e4,
        damping: 1000.0,
    };
    let law = SemiActiveDamping {
        sky_gain: 2000.0,
        ground_gain: 0.0,
        bounds: (10.0, 4000.0),
    };
    let continuous =
        SeatSchedule::constant(passive.stiffness, passive.damping).with_semi_active(law);
    for integrator in FAMILIES {
        let mut gaps = Vec::new();
        for step in [integrator.default_step(), 0.5 * integrator.default_step()] {
            let m = manoeuvre(&model, integrator, step);
            let settings = ControlSettings {
                control_period: step,
                actuator_time_constant: 0.0,
                ..ControlSettings::default()
            };
            let mut sky = SemiActive {
                name: "skyhook",
                passive,
                law,
            };
            let sampled = m.simulate_controlled(&mut sky, &settings).unwrap();
            assert_eq!(sampled.step, step);
            let exact = m.simulate(&continuous).unwrap();
            let (p0, r0) = peak_and_rms(&exact.signals);
            let (p1, r1) = peak_and_rms(&sampled.run.signals);
            let gap = ((p1 - p0) / p0).abs().max(((r1 - r0) / r0).abs());
            eprintln!(
                "{} h = {step}: peak {p0:.5} vs {p1:.5}, RMS {r0:.5} vs {r1:.5}, gap {gap:.2e}",
                integrator.name()
            );
            gaps.push(gap);
        }
        assert!(gaps[0] < 5e-3, "{}: {gaps:?}", integrator.name());
        // First order: halving the step halves the gap.
        let ratio = gaps[1] / gaps[0];
        assert!(
            (0.4..0.6).contains(&ratio),
            "{}: {gaps:?}",
            integrator.name()
        );
    }
}

/// Records each measurement with the step it was taken at.
struct Recorder {
    inner: TimeSchedule,
    seen: Vec<(f64, f64, f64, f64, f64, usize)>,
}

impl Controller for Recorder {
    fn name(&self) -> &str {
        "recorder"
    }

    fn command(&mut self, m: &Measurement<'_>) -> SeatCommand {
        let preview = m.preview.len();
        let row = (
            m.time,
            m.travel,
            m.relative_velocity,
            m.seat_acceleration,
            m.floor_acceleration,
            preview,
        );
        self.seen.push(row);
        self.inner.command(m)
    }
}

#[test]
fn the_controller_sees_the_state_at_its_own_sample_time_only() {
    let model = Model::default_vehicle();
    // A schedule that moves the seat, so that the signals differ from step to step.
    let schedule = SeatSchedule::from_nodes(
        vec![0.3, 0.6, 0.9],
        vec![3e4, 1.4e5, 6e4],
        vec![200.0, 3500.0, 800.0],
    )
    .unwrap();
    for integrator in FAMILIES {
        let settings = ControlSettings::default();
        let m = manoeuvre(&model, integrator, integrator.default_step());
        let mut rec = Recorder {
            inner: TimeSchedule(schedule.clone()),
            seen: Vec::new(),
        };
        let run = m.simulate_controlled(&mut rec, &settings).unwrap();
        let s = &run.run.signals;
        let per = (settings.control_period / run.step).round() as usize;
        let col = |name: &str| s.index(name).unwrap();
        let (travel, acc, floor) = (
            col("seat_travel_m"),
            col("seat_acc_mps2"),
            col("cabin_acc_mps2"),
        );
        assert_eq!(rec.seen.len(), run.sample_times.len());
        for (k, &(t, z, _, a, f, preview)) in rec.seen.iter().enumerate() {
            let row = k * per;
            let tc = k as f64 * settings.control_period;
            assert!((t - tc).abs() < 1e-12, "sample {k} at {t}, not {tc}");
            assert_eq!(t, s.get(row, 0));
            // The values at t_k's row, and not the next step's (they differ: the seat moves).
            assert_eq!(z, s.get(row, travel), "sample {k}");
            assert_eq!(a, s.get(row, acc), "sample {k}");
            assert_eq!(f, s.get(row, floor), "sample {k}");
            assert_eq!(preview, settings.preview_len());
        }
        let moving = rec.seen.iter().enumerate().filter(|(k, r)| {
            let row = k * per + 1;
            row < s.rows() && r.3 != s.get(row, acc)
        });
        assert!(moving.count() > rec.seen.len() / 2);
    }
}
