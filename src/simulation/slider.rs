//! The seat's slider: the prismatic, childless seat link that the decoupled seat model
//! (docs/design.md#12-multi-fidelity-optimisation) and the recorded floor motion are built on.

use crate::model::elements::EndStops;
use crate::model::{JointKind, Model};

/// The seat's slider, when the model's seat can be decoupled: a prismatic link with the
/// seat's inertia and no child links.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slider {
    /// Link of the seat coordinate.
    pub link: usize,
    /// Its parent (the cabin) link.
    pub parent: usize,
    /// Seat coordinate index in q.
    pub coordinate: usize,
    /// Seat + driver mass m, kg.
    pub mass: f64,
    /// The seat's end stops, if the vehicle has them.
    pub end_stops: Option<EndStops>,
}

impl Slider {
    /// The slider of `model`'s seat, or `None` when the seat is absent or not a childless
    /// prismatic link carrying the seat body's inertia.
    pub fn of(model: &Model) -> Option<Slider> {
        let seat = model.seat.as_ref()?;
        let link = model.coordinate_link[seat.coordinate];
        let l = &model.links[link];
        let prismatic = matches!(l.kind, JointKind::Tx | JointKind::Ty | JointKind::Tz);
        let childless = !model.links.iter().any(|k| k.parent == Some(link));
        let mass = l.inertia.as_ref().map_or(0.0, |b| b.mass);
        (prismatic && childless && link == seat.link && mass > 0.0).then_some(Slider {
            link,
            parent: l.parent?,
            coordinate: seat.coordinate,
            mass,
            end_stops: seat.end_stops,
        })
    }
}
