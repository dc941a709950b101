//! Fixtures shared by the integration tests (DESIGN §1–6, §10): the paper's sharp-bump
//! manoeuvre, a general kinematic tree, and the `study` binary run as a user would.
//! Each test crate uses only part of it.
#![allow(dead_code)]

use std::process::{Command, Output};

use seatopt::model::Model;
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{HeightProfile, Road};
use seatopt::simulation::vehicle::VehicleDynamics;

/// A general tree: rotated placements, products of inertia, a body fixed to the ground, an
/// attachment carrying a jointed body, two branches (coordinates a–f).
pub const GENERAL_TREE: &str = include_str!("general_tree.toml");

/// The paper's manoeuvre over the sharp bump with the default settings (1 ms, 3 s).
pub fn sharp_bump(model: &Model) -> Manoeuvre<'_> {
    Manoeuvre::new(model, &Road::SharpBump, &ManoeuvreSettings::default())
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
