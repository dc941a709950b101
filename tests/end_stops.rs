//! The seat's end stops as physics (docs/control.md#end-stops): a seat soft enough to reach
//! them is stopped by them, with the jolt in its acceleration, and the decoupled seat model,
//! which carries the same stops, follows the full model through the impact.

use seatopt::model::Model;
use seatopt::simulation::decoupled_seat::{DecoupledSeat, SeatOutput, Slider};
use seatopt::simulation::manoeuvre::{Manoeuvre, ManoeuvreSettings};
use seatopt::simulation::road::{Bump, Road};
use seatopt::simulation::seat::SeatSchedule;
use seatopt::simulation::signals::Signals;

fn column(s: &Signals, name: &str) -> Vec<f64> {
    s.column(s.index(name).unwrap())
}

fn largest(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn a_soft_seat_is_stopped_by_the_end_stops_and_the_decoupled_model_follows() {
    let with = Model::default_vehicle();
    let stops = with
        .seat
        .as_ref()
        .unwrap()
        .end_stops
        .expect("the truck's end stops");
    assert_eq!(stops.travel, 0.075);
    let mut without = with.clone();
    without.seat.as_mut().unwrap().end_stops = None;
    let settings = ManoeuvreSettings {
        duration: 2.0,
        ..ManoeuvreSettings::default()
    };
    // The softest seat the bounds allow.
    let soft = SeatSchedule::constant(1e4, 10.0);
    let free_run = Manoeuvre::new(&without, &Road::Bump(Bump::Sharp), &settings)
        .unwrap()
        .simulate(&soft)
        .unwrap();
    let m = Manoeuvre::new(&with, &Road::Bump(Bump::Sharp), &settings).unwrap();
    let stopped = m.simulate(&soft).unwrap();
    let (free, held) = (
        largest(&column(&free_run.signals, "seat_travel_m")),
        largest(&column(&stopped.signals, "seat_travel_m")),
    );
    eprintln!("travel without stops {free:.4} m, with {held:.4} m");
    assert!(free > 0.1, "the soft seat travels {free} m without stops");
    assert!(
        held > stops.travel && held < 0.5 * (free + stops.travel),
        "{held} m"
    );
    // The stop's force shows in the seat force: beyond the spring's reach (c·z ≤ 1e4·z).
    let force = column(&stopped.signals, "seat_force_N");
    let travel = column(&stopped.signals, "seat_travel_m");
    let preload = m.initial.seat_preload;
    let k = travel
        .iter()
        .position(|z| z.abs() == held)
        .expect("the largest travel");
    let beyond = (force[k] - preload + 1e4 * travel[k]).abs();
    let expected = stops.force(travel[k]).abs();
    assert!(expected > 100.0, "the stop pushes {expected} N");
    // The damper's part −d·ż is at most 10 N·s/m · a few m/s at the turning point.
    assert!(
        (beyond - expected).abs() < 0.05 * expected,
        "{beyond} vs {expected}"
    );
    // The jolt: the peak seat acceleration grows.
    let (a_free, a_held) = (
        largest(&column(&free_run.signals, "seat_acc_mps2")),
        largest(&column(&stopped.signals, "seat_acc_mps2")),
    );
    eprintln!("peak seat acceleration without stops {a_free:.3}, with {a_held:.3} m/s²");
    assert!(a_held > a_free);
    // The decoupled model from the recorded floor motion carries the stops and follows.
    let slider = Slider::of(&with).unwrap();
    let (y, n) = (&m.initial.y, with.dof());
    let initial = [y[slider.coordinate], y[n + slider.coordinate]];
    let seat =
        DecoupledSeat::from_signals(&stopped.signals, m.grid, &slider, preload, initial).unwrap();
    assert_eq!(seat.end_stops, Some(stops));
    let run = seat.simulate(&soft, SeatOutput::Absolute, 0, initial);
    let decoupled = largest(&run.states.iter().map(|s| s[0]).collect::<Vec<_>>());
    let gap = (decoupled - held).abs() / held;
    eprintln!("decoupled largest travel {decoupled:.4} m vs full {held:.4} m ({gap:.2e})");
    assert!(gap < 0.02, "{decoupled} vs {held}");
    let free_seat = seat.clone().with_end_stops(None);
    let loose = free_seat.simulate(&soft, SeatOutput::Absolute, 0, initial);
    let loose = largest(&loose.states.iter().map(|s| s[0]).collect::<Vec<_>>());
    assert!(loose > decoupled * 1.05, "{loose} vs {decoupled}");
}
