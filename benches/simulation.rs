//! Cost of the vehicle simulation (docs/design.md#6-initial-state-and-integration): one
//! right-hand-side evaluation `VehicleDynamics::rhs` (kinematics, CRBA + RNEA, forces, contacts,
//! Fiala tyres, reduced solve, steering reactions) at the sharp-bump manoeuvre's initial state and
//! at a state with the front tyres on the bump, and one full 3 s manoeuvre with the reference seat:
//! with the default integrator and step (ETDRK4 with contact-event substeps, 4 ms), and for
//! comparison the paper's RK4 at 1 ms, RK4 with the mass matrix frozen over each step at 1.25 ms
//! (the previous default) and plain ETDRK4 at 1.25 ms. Targets: RHS ≤ 1.5 µs, manoeuvre ≤ 10 ms
//! (medians).
//!
//! Run: `cargo bench --bench simulation`.

#[path = "../tests/common/mod.rs"]
mod common;

use common::sharp_bump;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use seatopt::model::Model;
use seatopt::simulation::integrator::IntegratorKind;
use seatopt::simulation::manoeuvre::{reference_schedule, Manoeuvre, ManoeuvreSettings, RK4_STEP};
use seatopt::simulation::road::{Bump, Road};
use seatopt::simulation::vehicle::VehicleDynamics;

/// Time at which the front tyres are on the sharp bump's top (edge reached at ≈ 0.36 s).
const ON_BUMP: f64 = 0.42;

fn sharp_bump_with(model: &Model, settings: ManoeuvreSettings) -> Manoeuvre<'_> {
    Manoeuvre::new(model, &Road::Bump(Bump::Sharp), &settings).expect("sharp-bump manoeuvre")
}

/// The state of the reference run at `t`, from its stored states.
fn state_at(m: &Manoeuvre<'_>, t: f64) -> Vec<f64> {
    let k = m.grid.step_at_or_before(t);
    let mut y = Vec::new();
    m.simulate_with(&reference_schedule(m.model), |j, s| {
        if j == k {
            y = s.to_vec()
        }
    })
    .expect("reference run");
    y
}

fn rhs(c: &mut Criterion) {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let seat = reference_schedule(&model);
    let mut d = VehicleDynamics::new(&model, &m.road, seat, m.initial.seat_preload);
    let mut dy = vec![0.0; d.state_len()];
    let on_bump = state_at(&m, ON_BUMP);
    d.rhs(ON_BUMP, &on_bump, &mut dy).unwrap();
    let raised = d.out.tyres.iter().filter(|o| o.contact.z > 0.05).count();
    assert_eq!(raised, 2, "the front tyres are on the bump at {ON_BUMP} s");
    let mut group = c.benchmark_group("rhs");
    group.bench_function("initial_state", |b| {
        b.iter(|| {
            d.rhs(0.0, black_box(&m.initial.y), &mut dy).unwrap();
            black_box(dy[20])
        })
    });
    group.bench_function("front_tyres_on_bump", |b| {
        b.iter(|| {
            d.rhs(ON_BUMP, black_box(&on_bump), &mut dy).unwrap();
            black_box(dy[20])
        })
    });
    group.finish();
}

fn manoeuvre(c: &mut Criterion) {
    let model = Model::default_vehicle();
    let seat = reference_schedule(&model);
    let mut group = c.benchmark_group("manoeuvre");
    group.sample_size(20);
    let rk4 = ManoeuvreSettings {
        step: 1e-3,
        integrator: IntegratorKind::Rk4,
        ..Default::default()
    };
    let at_rk4_step = |integrator| ManoeuvreSettings {
        step: RK4_STEP,
        integrator,
        ..Default::default()
    };
    // The default: ETDRK4 that redoes the steps with a contact event as substeps, at 4 ms,
    // within 0.06 % of a fine RK4 run on both bumps (docs/speed.md).
    for (name, settings) in [
        ("sharp_bump_3s_reference_seat", ManoeuvreSettings::default()),
        ("sharp_bump_3s_rk4_1ms", rk4),
        (
            "sharp_bump_3s_rk4_frozen_mass_1.25ms",
            at_rk4_step(IntegratorKind::Rk4FrozenMass),
        ),
        (
            "sharp_bump_3s_etdrk4_1.25ms",
            at_rk4_step(IntegratorKind::Etdrk4),
        ),
    ] {
        let m = sharp_bump_with(&model, settings);
        group.bench_function(name, |b| {
            b.iter(|| black_box(m.simulate(black_box(&seat)).unwrap().signals.data.len()))
        });
    }
    group.finish();
}

criterion_group!(benches, rhs, manoeuvre);
criterion_main!(benches);
