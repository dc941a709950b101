//! "No allocation inside the step loop" (DESIGN §6, the simulation's hot path): a counting
//! global allocator checks that RK4 steps with signal recording, and right-hand-side
//! evaluations of the vehicle, allocate nothing once their buffers exist (the signal buffer
//! is reserved before the loop).

use seatopt::model::Model;
use seatopt::simulation::integrator::{Rk4, TimeGrid};
use seatopt::simulation::manoeuvre::reference_schedule;
use seatopt::simulation::signals::{SignalLayout, Signals};
use seatopt::simulation::vehicle::VehicleDynamics;

mod common;
#[path = "common/counting_allocator.rs"]
mod counting_allocator;

use common::sharp_bump;
use counting_allocator::allocations_in;

#[test]
fn the_counter_sees_allocations() {
    let (n, v) = allocations_in(|| vec![1.0f64; 3]);
    assert!(n >= 1 && v.len() == 3);
}

#[test]
fn rk4_steps_over_the_bump_with_recording_allocate_nothing() {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    // 0.6 s: the front tyres run onto the bump (≈ 0.36 s) and over its top.
    let grid = TimeGrid::new(m.grid.step, 0.6).unwrap();
    let mut d = VehicleDynamics::new(
        &model,
        &m.road,
        reference_schedule(&model),
        m.initial.seat_preload,
    );
    let mut rk4 = Rk4::new(d.state_len(), grid);
    let (layout, names) = SignalLayout::new(&model);
    let width = names.len();
    let mut signals = Signals {
        names,
        data: Vec::with_capacity((grid.steps + 1) * width),
    };
    let mut y = m.initial.y.clone();
    let mut stored = 0;
    let (n, result) =
        allocations_in(|| rk4.run(&mut d, 0, &mut y, &layout, &mut signals, |_, _| stored += 1));
    result.unwrap();
    assert_eq!(stored, grid.steps + 1);
    assert_eq!(signals.rows(), grid.steps + 1);
    let climb = signals.index("tyre_front_left_contact_z_m").unwrap();
    let peak = (0..signals.rows())
        .map(|r| signals.get(r, climb))
        .fold(0.0, f64::max);
    assert!(
        peak > 0.09,
        "the front tyre reached {peak} m, not the bump's top"
    );
    assert_eq!(n, 0, "{n} allocations in {} RK4 steps", grid.steps);
}

#[test]
fn right_hand_side_evaluations_allocate_nothing() {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let mut d = VehicleDynamics::new(
        &model,
        &m.road,
        reference_schedule(&model),
        m.initial.seat_preload,
    );
    let mut dy = vec![0.0; d.state_len()];
    let mut y = m.initial.y.clone();
    let x = model.coordinate_index("x1").unwrap();
    let (n, result) = allocations_in(|| -> Result<(), seatopt::error::SimulationError> {
        // Move the vehicle forward in 1 cm steps over the bump (the tyres climb into it).
        for k in 0..200 {
            y[x] = m.initial.y[x] + 0.01 * k as f64;
            d.rhs(0.0, &y, &mut dy)?;
            let _ = d.seat_and_base_acceleration(&y);
        }
        Ok(())
    });
    result.unwrap();
    assert_eq!(n, 0, "{n} allocations in 200 right-hand sides");
}
