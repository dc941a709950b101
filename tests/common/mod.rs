//! Fixtures shared by the integration tests (docs/design.md#1-multibody-formalism to
//! #6-initial-state-and-integration, #10-outputs): the paper's sharp-bump manoeuvre, a general
//! kinematic tree, and the `study` binary run as a user would. Each test crate uses only part of
//! it.
#![allow(dead_code)]

use std::process::{Command, Output};

use seatopt::model::Model;
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, HeightProfile, Road};
use seatopt::simulation::seat::SeatSchedule;
use seatopt::simulation::vehicle::VehicleDynamics;

/// A general tree: rotated placements, products of inertia, a body fixed to the ground, an
/// attachment carrying a jointed body, two branches (coordinates a–f).
pub const GENERAL_TREE: &str = include_str!("general_tree.toml");

/// The paper's manoeuvre over the sharp bump with the default settings (3 s; the default
/// integrator, etdrk4-substeps, at its 4 ms step).
pub fn sharp_bump(model: &Model) -> Manoeuvre<'_> {
    Manoeuvre::new(
        model,
        &Road::Bump(Bump::Sharp),
        &ManoeuvreSettings::default(),
    )
    .expect("the sharp-bump manoeuvre")
}

/// The right-hand side of manoeuvre `m` with the model's reference seat and `m`'s preload.
pub fn reference_dynamics<'m>(m: &'m Manoeuvre<'m>) -> VehicleDynamics<'m, HeightProfile> {
    VehicleDynamics::new(
        m.model,
        &m.road,
        reference_schedule(m.model),
        m.initial.seat_preload,
    )
}

/// The signals of `m` with `seat` restarted at step `k` from the state a full run stored
/// there, and the full run's signals from step `k` on (rows of one step each, the same
/// layout): equal bit for bit where a restart reproduces the full run.
pub fn restarted_and_full_signals(
    m: &Manoeuvre<'_>,
    seat: &SeatSchedule,
    k: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut stored = Vec::new();
    let full = m
        .simulate_with(seat, |j, y| {
            if j == k {
                stored = y.to_vec()
            }
        })
        .expect("the full run");
    let restarted = m
        .simulate_from(seat, k, &stored, |_, _| {})
        .expect("the restarted run");
    let w = full.signals.names.len();
    (restarted.signals.data, full.signals.data[k * w..].to_vec())
}

/// Runs the `study` binary with `args`.
pub fn study(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_study"))
        .args(args)
        .output()
        .expect("the study binary runs")
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Standard output of a successful run without a panic.
pub fn ok(o: &Output) -> String {
    let err = stderr(o);
    assert!(o.status.success(), "exit {:?}: {err}", o.status.code());
    assert!(!err.contains("panicked"), "{err}");
    stdout(o)
}
