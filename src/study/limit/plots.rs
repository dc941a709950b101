//! The limit study's figure (docs/design.md#10-outputs): per bump, the cabin-floor acceleration
//! under the seat, the two limits' damping d(t) and stiffness c(t) (the admissible one's commands)
//! for each criterion beside the paper's 15-node schedule, and the seat acceleration of the
//! reference seat and of both limits.

use std::path::Path;

use crate::study::error::Result;

use super::cases::CaseResult;
use super::report::case_name;
use crate::figures::{write_svg_grid, Figure, Series, SeriesStyle};

/// Writes `limit_<bump>.svg` for every bump in `cases`; returns the file names.
pub fn write_figures(cases: &[CaseResult], out: &Path) -> Result<Vec<String>> {
    let mut bumps: Vec<_> = cases.iter().map(|c| c.bump).collect();
    bumps.dedup();
    let mut names = Vec::new();
    for bump in bumps {
        let of_bump: Vec<&CaseResult> = cases.iter().filter(|c| c.bump == bump).collect();
        let mut floor = Figure::new(
            format!("{} bump: cabin floor under the seat", bump.name()),
            "time t [s]",
            "floor acceleration a_floor [m/s²]",
        );
        let mut damping = Figure::new("seat damping", "time t [s]", "damping d(t) [N·s/m]");
        let mut stiffness = Figure::new("seat stiffness", "time t [s]", "stiffness c(t) [kN/m]");
        let mut seat = Figure::new(
            "seat acceleration",
            "time t [s]",
            "seat acceleration a [m/s²]",
        );
        for case in &of_bump {
            let name = case_name(case);
            let pts = |v: &[f64]| case.times.iter().copied().zip(v.iter().copied()).collect();
            floor = floor.with_series(Series::new(
                format!("at the limit, {name}"),
                pts(&case.floor_acc),
                SeriesStyle::Line,
            ));
            for d in case
                .designs
                .iter()
                .filter(|d| d.design.contains("limit") || d.design.contains("paper"))
            {
                let (t, dv, cv) = &d.schedule;
                let label = format!("{}, {name}", d.design);
                damping = damping.with_series(Series::new(
                    label.clone(),
                    t.iter().copied().zip(dv.iter().copied()).collect(),
                    SeriesStyle::Line,
                ));
                let c: Vec<(f64, f64)> = t.iter().zip(cv).map(|(t, c)| (*t, c / 1e3)).collect();
                stiffness = stiffness.with_series(Series::new(label, c, SeriesStyle::Line));
            }
            seat = seat.with_series(Series::new(
                format!("unconstrained limit, {name}"),
                pts(&case.seat_acc.1),
                SeriesStyle::Line,
            ));
            seat = seat.with_series(Series::new(
                format!("admissible limit, {name}"),
                pts(&case.admissible_acc),
                SeriesStyle::Line,
            ));
        }
        if let Some(case) = of_bump.first() {
            let pts = case
                .times
                .iter()
                .copied()
                .zip(case.seat_acc.0.iter().copied())
                .collect();
            seat = seat.with_series(Series::new("reference seat", pts, SeriesStyle::Line));
        }
        let name = format!("limit_{}.svg", bump.name());
        write_svg_grid(&[floor, seat, damping, stiffness], 2, &out.join(&name))?;
        names.push(name);
    }
    Ok(names)
}
