//! "No allocation inside the step loop" (docs/design.md#6-initial-state-and-integration, the
//! simulation's hot path): a counting global allocator checks that every integrator's steps with
//! signal recording, and right-hand-side evaluations of the vehicle, allocate nothing once their
//! buffers exist (the signal buffer is reserved before the loop).

use seatopt::model::Model;
use seatopt::simulation::exponential::Etdrk4;
use seatopt::simulation::integrator::{
    IntegratorKind, Rk4, TimeGrid, ETDRK4_SUBSTEPS, MASS_REFRESH_STEPS,
};
use seatopt::simulation::manoeuvre::reference_schedule;
use seatopt::simulation::signals::{SignalLayout, Signals};
use seatopt::simulation::vehicle::VehicleDynamics;

mod common;
#[path = "common/counting_allocator.rs"]
mod counting_allocator;

use common::{reference_dynamics, sharp_bump};
use counting_allocator::allocations_in;

#[test]
fn the_counter_sees_allocations() {
    let (n, v) = allocations_in(|| vec![1.0f64; 3]);
    assert!(n >= 1 && v.len() == 3);
}

/// Steps one integrator over the bump for 0.6 s with recording (the front tyres run onto the
/// bump at ≈ 0.36 s and over its top) and asserts that the loop allocated nothing.
fn steps_over_the_bump_allocate_nothing(integrator: IntegratorKind) {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let grid = TimeGrid::new(m.grid.step, 0.6).unwrap();
    let mut d = reference_dynamics(&m);
    let (len, n_dof, tyres) = (d.state_len(), model.dof(), model.tyres.len());
    let (layout, names) = SignalLayout::new(&model);
    let width = names.len();
    let mut signals = Signals {
        names,
        data: Vec::with_capacity((grid.steps + 1) * width),
    };
    let mut y = m.initial.y.clone();
    let mut stored = 0;
    let (mut rk4, mut etd) = match integrator {
        IntegratorKind::Rk4 => (Some(Rk4::new(len, grid)), None),
        IntegratorKind::Rk4FrozenMass => (Some(Rk4::with_frozen_mass(len, grid)), None),
        IntegratorKind::Etdrk4 => (None, Some(Etdrk4::new(n_dof, tyres, grid))),
        IntegratorKind::Etdrk4Substeps => (
            None,
            Some(Etdrk4::with_substeps(
                n_dof,
                tyres,
                grid,
                ETDRK4_SUBSTEPS,
                MASS_REFRESH_STEPS,
            )),
        ),
    };
    let (n, result) = allocations_in(|| {
        let mut store = |_: usize, _: &[f64]| stored += 1;
        match (&mut rk4, &mut etd) {
            (Some(r), _) => r.run(&mut d, 0, &mut y, &layout, &mut signals, &mut store),
            (_, Some(e)) => e.run(&mut d, 0, &mut y, &layout, &mut signals, &mut store),
            _ => unreachable!(),
        }
    });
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
    let name = integrator.name();
    assert_eq!(n, 0, "{n} allocations in {} {name} steps", grid.steps);
}

#[test]
fn rk4_steps_over_the_bump_with_recording_allocate_nothing() {
    steps_over_the_bump_allocate_nothing(IntegratorKind::Rk4);
}

#[test]
fn the_default_and_etdrk4_steps_over_the_bump_allocate_nothing() {
    steps_over_the_bump_allocate_nothing(IntegratorKind::Rk4FrozenMass);
    steps_over_the_bump_allocate_nothing(IntegratorKind::Etdrk4);
    // The front tyres meet the bump's foot within the 0.6 s: steps redone as substeps.
    steps_over_the_bump_allocate_nothing(IntegratorKind::Etdrk4Substeps);
}

#[test]
fn right_hand_side_evaluations_allocate_nothing() {
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let mut d = reference_dynamics(&m);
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

#[test]
fn semi_active_seat_on_a_two_track_road_allocates_nothing() {
    use seatopt::simulation::random_road::{IsoRoadSettings, RoadClass, TwoTrackRoad};
    use seatopt::simulation::seat::SemiActiveDamping;
    let model = Model::default_vehicle();
    let m = sharp_bump(&model);
    let road = TwoTrackRoad::iso8608(&IsoRoadSettings::new(RoadClass::C, 1, 0.0, 40.0)).unwrap();
    let law = SemiActiveDamping {
        sky_gain: 3000.0,
        ground_gain: 500.0,
        bounds: (10.0, 4000.0),
    };
    let seat = reference_schedule(&model).with_semi_active(law);
    let mut d = VehicleDynamics::new(&model, &road, seat, m.initial.seat_preload);
    let mut dy = vec![0.0; d.state_len()];
    let mut y = m.initial.y.clone();
    let x = model.coordinate_index("x1").unwrap();
    let (n, result) = allocations_in(|| -> Result<(), seatopt::error::SimulationError> {
        for k in 0..200 {
            y[x] = m.initial.y[x] + 0.05 * k as f64;
            d.rhs(0.0, &y, &mut dy)?;
        }
        Ok(())
    });
    result.unwrap();
    assert_eq!(n, 0, "{n} allocations in 200 right-hand sides");
}

/// The allocations of one controlled run of `duration` over the sharp bump with `integrator`
/// and the controller `name` (preview noise on, so that its generator draws every sample).
fn controlled_run_allocations(integrator: IntegratorKind, name: &str, duration: f64) -> usize {
    use seatopt::control::laws::{by_name, LawDesign};
    use seatopt::simulation::controlled::ControlSettings;
    use seatopt::simulation::controller::SeatCommand;
    use seatopt::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
    use seatopt::simulation::road::{Bump, Road};
    use seatopt::simulation::seat::SeatSchedule;
    let model = Model::default_vehicle();
    let settings = ManoeuvreSettings {
        duration,
        integrator,
        step: integrator.default_step(),
        ..ManoeuvreSettings::default()
    };
    let m = Manoeuvre::new(&model, &Road::Bump(Bump::Sharp), &settings).unwrap();
    let schedule =
        SeatSchedule::from_nodes(vec![0.2, 0.6], vec![3e4, 1.2e5], vec![300.0, 3000.0]).unwrap();
    let design = LawDesign {
        passive: SeatCommand {
            stiffness: 6e4,
            damping: 900.0,
        },
        schedule: Some(schedule),
        design_arrival: 0.36,
        design_speed: 10.0 / 3.6,
        skyhook: 2500.0,
        groundhook: 400.0,
        hybrid: (2000.0, 300.0),
        damping_bounds: (10.0, 4000.0),
    };
    let mut controller = by_name(name, &design).unwrap();
    let control = ControlSettings {
        preview_noise_std: 0.002,
        ..ControlSettings::default()
    };
    let (n, run) = allocations_in(|| m.simulate_controlled(controller.as_mut(), &control));
    let run = run.unwrap();
    assert_eq!(run.command_seconds.len(), run.sample_times.len());
    n
}

/// A controlled run allocates its buffers up front: as many allocations for 0.9 s as for
/// 0.6 s (both over the bump), for every integrator and every controller of the layer.
#[test]
fn controlled_runs_allocate_nothing_per_step() {
    use seatopt::control::laws::NAMES;
    for integrator in IntegratorKind::ALL {
        for name in NAMES {
            let short = controlled_run_allocations(integrator, name, 0.6);
            let long = controlled_run_allocations(integrator, name, 0.9);
            assert_eq!(
                short,
                long,
                "{} {name}: {short} vs {long}",
                integrator.name()
            );
        }
    }
}
