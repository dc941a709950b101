//! The seat-laboratory measures (docs/design.md#16-what-seat-laboratories-measure): SEAT from a
//! run's own signals recomputed by hand, the rig's passive transmissibility against the
//! analytic transfer function, every generated input inside its class's tolerance band, a SEAT
//! value against its spectral prediction, and `study seat-test --quick` end to end.

mod common;

use seatopt::model::Model;
use seatopt::objective::iso2631::{wk_filter, wk_gain};
use seatopt::objective::seat_value::FLOOR_ACCELERATION_COLUMN;
use seatopt::objective::seat_value_of_signals;
use seatopt::simulation::manoeuvre::reference_schedule;
use seatopt::simulation::signals::col;
use seatopt::study::seat_test::rig::passive_transmissibility;
use seatopt::study::seat_test::spectra::{multisine, TestClass};
use seatopt::study::seat_test::welch::{cross_spectra, Window};
use seatopt::study::seat_test::{run, SeatTestSettings};

/// SEAT = a_w(seat)/a_w(floor) by hand from the sharp-bump run's own columns: W_k-filtered,
/// squared, trapezoid-integrated over the same duration (which cancels in the ratio).
#[test]
fn seat_value_by_hand_from_a_runs_signals() {
    let model = Model::default_vehicle();
    let run = common::sharp_bump(&model)
        .simulate(&reference_schedule(&model))
        .unwrap();
    let s = &run.signals;
    let dt = s.get(1, col::TIME) - s.get(0, col::TIME);
    let seat = s.column(col::SEAT_ACC);
    let floor = s.column(s.index(FLOOR_ACCELERATION_COLUMN).unwrap());
    let mean_square = |a: &[f64]| {
        let w: Vec<f64> = wk_filter(a, dt).iter().map(|v| v * v).collect();
        w.iter().sum::<f64>() - 0.5 * (w[0] + w[w.len() - 1])
    };
    let by_hand = (mean_square(&seat) / mean_square(&floor)).sqrt();
    let got = seat_value_of_signals(s, 0).unwrap();
    assert!(
        (got - by_hand).abs() < 1e-12 * by_hand,
        "{got} vs {by_hand}"
    );
    // The floor moves and the seat isolates part of it: a ratio, not a copy of either signal.
    assert!(by_hand > 0.05 && by_hand < 5.0, "{by_hand}");
    assert_ne!(floor, seat);
}

/// The rig's passive seat (no end-stop contact) against |(c + jωd)/(c − ω²m + jωd)| on every
/// line of 0.5–20 Hz away from the resonance (outside ±20 % of f_n), within 1 %.
#[test]
fn passive_transmissibility_matches_the_transfer_function() {
    let s = SeatTestSettings::quick();
    let (mass, driver) = (s.seat_frame_mass_kg + 98.0, 98.0);
    let rig = s.rig(driver);
    let floor = {
        let mut m = multisine(
            TestClass::Em(6),
            0.5 * s.step_s,
            2 * s.period_steps,
            2,
            40.0,
            3,
        );
        m.acceleration.push(m.acceleration[0]);
        m.velocity.push(m.velocity[0]);
        m
    };
    let mut passive = s.controllers().remove(0);
    assert_eq!(passive.name(), "passive");
    let run = rig.run(&floor, passive.as_mut());
    assert!(run.end_stop_entries.is_empty());
    let n = s.period_steps;
    let spectra = cross_spectra(
        &run.floor[n..2 * n],
        &run.seat[n..2 * n],
        run.step,
        n,
        Window::Boxcar,
    );
    let f_n = (s.stiffness / mass).sqrt() / (2.0 * std::f64::consts::PI);
    let mut checked = 0;
    for (f, h) in spectra.frequency.iter().zip(spectra.transmissibility()) {
        if *f < 0.5 || *f > 20.0 || (f / f_n - 1.0).abs() < 0.2 {
            continue;
        }
        let exact = passive_transmissibility(mass, s.stiffness, s.damping, *f);
        assert!((h / exact - 1.0).abs() < 0.01, "{f} Hz: {h} vs {exact}");
        checked += 1;
    }
    assert!(checked > 100, "{checked} lines");
}

/// Every class's generated input, Welch-estimated (boxcar segments of one period, averaged over
/// two periods), lies inside G ± 10 % of the peak on every line up to 40 Hz, and its r.m.s.
/// is the target's √∫G df (to 40 Hz) within 1 %.
#[test]
fn every_generated_input_is_inside_its_tolerance_band() {
    let (step, n) = (0.002, 4096);
    for class in TestClass::ALL.into_iter().chain([TestClass::Broadband]) {
        let m = multisine(class, step, n, 2, 40.0, 11);
        let spectra = cross_spectra(&m.acceleration, &m.acceleration, step, n, Window::Boxcar);
        let peak = class.peak_psd();
        for (&f, &p) in spectra.frequency.iter().zip(&spectra.pxx) {
            if f > 0.0 && f <= 40.0 {
                let (lo, hi) = class.tolerance(f, peak);
                assert!(
                    p >= lo && p <= hi,
                    "{} at {f} Hz: {p} not in [{lo}, {hi}]",
                    class.name()
                );
            }
        }
        let rms = (m.acceleration.iter().map(|a| a * a).sum::<f64>() / m.acceleration.len() as f64)
            .sqrt();
        assert!(
            (rms / class.target_rms(40.0) - 1.0).abs() < 0.01,
            "{}: {rms}",
            class.name()
        );
    }
}

/// The passive seat's SEAT on EM6 against its spectral prediction
/// √(Σ G |W_k|² |H|² / Σ G |W_k|²) over the input's lines, within 2 % (the W_k filter starts
/// from rest at the analysed window).
#[test]
fn passive_seat_value_matches_its_spectral_prediction() {
    let mut s = SeatTestSettings::quick();
    s.classes = vec![TestClass::Em(6), TestClass::Em(1)];
    s.roads = false;
    s.periods = 3;
    let outcome = run(&s).unwrap();
    let df = 1.0 / (s.period_steps as f64 * s.step_s);
    for class in &s.classes {
        for &driver in &s.driver_masses_kg {
            let m = s.seat_frame_mass_kg + driver;
            let (mut num, mut den) = (0.0, 0.0);
            for k in 1..=(40.0 / df) as usize {
                let f = k as f64 * df;
                let g = class.target_psd(f) * wk_gain(f).powi(2);
                num += g * passive_transmissibility(m, s.stiffness, s.damping, f).powi(2);
                den += g;
            }
            let predicted = (num / den).sqrt();
            let row = outcome
                .rows
                .iter()
                .find(|r| {
                    r.class == class.name()
                        && r.driver_mass_kg == driver
                        && r.controller == "passive"
                })
                .unwrap();
            assert!(
                (row.seat_value / predicted - 1.0).abs() < 0.02,
                "{}: {} vs {predicted}",
                class.name(),
                row.seat_value
            );
        }
    }
}

/// `study seat-test --quick`: every class and the broadband input × two drivers × the eight
/// controllers (four laws, LQR, MPC, two oracles) plus the smooth bump, the CSV's columns,
/// every input inside its band, the oracles marked, and the figures written.
#[test]
fn seat_test_quick_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("seat-test");
    let text = common::ok(&common::study(&[
        "seat-test",
        "--quick",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(!text.contains("outside their tolerance"), "{text}");
    let csv = std::fs::read_to_string(out.join("seat-test.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for column in [
        "class",
        "driver_mass_kg",
        "controller",
        "seat_value",
        "resonance_hz",
        "peak_transmissibility",
        "end_stop_hits",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "{column} in {header}"
        );
    }
    assert_eq!(csv.lines().count(), 1 + (16 + 1 + 1) * 2 * 8);
    for name in ["lqr-clipped", "mpc", "mpc-oracle", "lqr-preview-oracle"] {
        assert!(
            csv.lines()
                .any(|l| l.starts_with(&format!("EM6,ISO 7096,98,{name},"))),
            "{name}"
        );
    }
    assert!(csv
        .lines()
        .any(|l| l.starts_with("EM6,ISO 7096,55,skyhook,")));
    assert!(csv
        .lines()
        .any(|l| l.starts_with("smooth-bump,recorded,98,hybrid,")));
    let md = std::fs::read_to_string(out.join("seat-test.md")).unwrap();
    assert!(md.contains("## SEAT, driver 55 kg") && md.contains("| EM9 |"));
    // The oracles are marked as upper bounds in every table that heads them.
    assert!(md.contains("| mpc-oracle † |") && md.contains("upper bounds"));
    for f in [
        "seat_test_transmissibility.svg",
        "seat_test_seat_values.svg",
    ] {
        assert!(out.join("figures").join(f).exists(), "{f}");
    }
}
