//! How every run of the control study is scored, controllers and limit alike: the metrics of
//! the seat acceleration over the scored window, the SEAT-style ratio (W_k r.m.s. seat over
//! floor) and the seat's largest travel.

use crate::model::Model;
use crate::objective::iso2631::weighted_rms;
use crate::objective::{CriterionKind, Metrics, Scoring};
use crate::simulation::integrator::TimeGrid;
use crate::simulation::signals::{col, Signals};

/// A run's scores.
#[derive(Clone, Debug, PartialEq)]
pub struct Scores {
    /// Metrics over the window.
    pub metrics: Metrics,
    /// W_k r.m.s. of the seat acceleration over that of the cabin floor under it.
    pub seat_ratio: f64,
    /// Largest |z − z(0)| of the seat coordinate over the whole run, m.
    pub travel_m: f64,
}

/// The value of `criterion` in `m`.
pub fn criterion_value(m: &Metrics, criterion: CriterionKind) -> f64 {
    match criterion {
        CriterionKind::Omega1 => m.omega1,
        CriterionKind::Omega2 => m.omega2,
        CriterionKind::OmegaRef => m.omega_ref,
    }
}

/// Scores the signals `s` of a run of `model` over `window` (s).
pub fn score(model: &Model, s: &Signals, window: (f64, f64)) -> Scores {
    let times = s.column(col::TIME);
    let acc = s.column(col::SEAT_ACC);
    let floor = s.column(col::CABIN_ACC);
    let first = times.partition_point(|&t| t < window.0 - 1e-9);
    let last = times.partition_point(|&t| t <= window.1 + 1e-9);
    let a = &acc[first..last];
    let step = times.get(1).map_or(1e-3, |t1| t1 - times[0]);
    // The window's own uniform grid (the paper's n_e = 10, C = 1).
    let grid = TimeGrid {
        step,
        steps: a.len().saturating_sub(1),
    };
    let metrics = Scoring::paper(&grid).metrics(a);
    let floor_rms = weighted_rms(&floor[first..last], step);
    let seat_ratio = if floor_rms > 0.0 {
        weighted_rms(a, step) / floor_rms
    } else {
        f64::NAN
    };
    let seat = model
        .seat
        .as_ref()
        .map(|st| &model.coordinates[st.coordinate]);
    let column = seat.and_then(|name| s.index(&format!("q_{name}_m")));
    let travel_m = column.map_or(0.0, |c| {
        let z = s.column(c);
        z.iter().fold(0.0, |m: f64, v| m.max((v - z[0]).abs()))
    });
    Scores {
        metrics,
        seat_ratio,
        travel_m,
    }
}
