//! The control study's figure (docs/control.md#the-control-study): every controller's fraction
//! of the admissible limit against the scenario's perturbation (speed, bump arrival shift,
//! height factor, driver mass), one panel per bump, criterion and group, the design case
//! drawn in each perturbation's panel; CSV roads in a panel of their own, against speed.

use std::path::Path;

use super::controllers::ControllerKind;
use super::definition::ControlStudy;
use super::rows::Row;
use super::scenario::{Group, Scenario};
use super::summary::is_design_case;
use crate::figures::{write_svg_grid, Figure, LegendCorner, Series, SeriesStyle};
use crate::objective::CriterionKind;
use crate::study::error::Result;
use crate::study::robustness::definition::Bump;

/// The figure's file name under `figures/`.
pub const FRACTION_FIGURE: &str = "control_fraction.svg";

/// The x of a scenario in its group's panel, and the axis description.
fn abscissa(group: Group, s: &Scenario) -> (f64, &'static str) {
    match group {
        Group::Speed | Group::CsvRoad | Group::RandomRoad => (s.speed_kmh, "speed v [km/h]"),
        Group::Arrival => (s.arrival_shift_s, "bump arrival shift [s]"),
        Group::Height => (s.height_factor, "bump height factor [–]"),
        Group::Driver => (s.driver_mass_kg, "driver mass [kg]"),
    }
}

fn criterion_symbol(c: CriterionKind) -> &'static str {
    match c {
        CriterionKind::Omega1 => "Ω1",
        CriterionKind::Omega2 => "Ω2",
        CriterionKind::OmegaRef => "Ω_ref",
    }
}

/// One panel: the rows of `group` (and the design case, for a perturbation group).
fn panel(
    study: &ControlStudy,
    rows: &[Row],
    bump: Option<Bump>,
    criterion: CriterionKind,
    group: Group,
) -> Option<Figure> {
    let in_panel = |r: &&Row| {
        r.criterion == criterion
            && r.scenario.bump == bump
            && (r.scenario.group == group
                || (group != Group::Speed && group != Group::CsvRoad && is_design_case(study, r)))
    };
    let mine: Vec<&Row> = rows.iter().filter(in_panel).collect();
    if !mine.iter().any(|r| r.scenario.group == group) {
        return None;
    }
    let place = bump.map_or("CSV roads".to_string(), |b| format!("{} bump", b.name()));
    let mut x_label = "";
    let mut fig = Figure::new(
        format!(
            "{place}, {}: {}",
            criterion_symbol(criterion),
            group_name(group)
        ),
        "",
        "fraction of the admissible limit [–]",
    );
    for (index, &c) in study.controllers.iter().enumerate() {
        if c == ControllerKind::Reference {
            continue; // 0 by definition
        }
        let mut points: Vec<(f64, f64)> = mine
            .iter()
            .filter(|r| r.controller == Some(c))
            .map(|r| {
                let (x, label) = abscissa(group, r.scenario);
                x_label = label;
                (x, r.fraction_of_limit)
            })
            .collect();
        if points.is_empty() {
            continue;
        }
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let label = if c.is_upper_bound() {
            format!("{c} (upper bound)")
        } else {
            c.to_string()
        };
        fig = fig.with_series(
            Series::new(label, points, SeriesStyle::LineWithMarkers).with_colour(index),
        );
    }
    fig.x_label = x_label.into();
    fig.legend = LegendCorner::LowerLeft;
    // A controller far below the reference seat (the clipped LQR on the sharp bump reaches
    // −14) would squash every other curve into a line: fractions below FLOOR are clipped, and
    // the axis says so (the tables keep every value).
    let values = || fig.series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
    let lowest = values()
        .filter(|v| v.is_finite())
        .fold(f64::INFINITY, f64::min);
    if lowest < FLOOR {
        let highest = values().filter(|v| v.is_finite()).fold(1.0_f64, f64::max);
        let span = highest - FLOOR;
        fig.y_range = Some((FLOOR - 0.05 * span, highest + 0.05 * span));
        fig.y_label = format!("{} (clipped below {FLOOR})", fig.y_label);
    }
    Some(fig)
}

/// The lowest fraction a panel draws (below it the curves leave the panel).
const FLOOR: f64 = -1.0;

fn group_name(group: Group) -> &'static str {
    match group {
        Group::Speed => "speed",
        Group::Arrival => "arrival",
        Group::Height => "height",
        Group::Driver => "driver",
        Group::RandomRoad => "random roads",
        Group::CsvRoad => "speed",
    }
}

/// Writes the figure into `dir`; returns its path relative to the results folder.
pub fn write_figures(study: &ControlStudy, rows: &[Row], dir: &Path) -> Result<Vec<String>> {
    let groups = [Group::Speed, Group::Arrival, Group::Height, Group::Driver];
    let mut figs = Vec::new();
    for &bump in &study.base.bumps {
        for &criterion in &study.criteria {
            figs.extend(
                groups
                    .iter()
                    .filter_map(|&g| panel(study, rows, Some(bump), criterion, g)),
            );
        }
    }
    for &criterion in &study.criteria {
        figs.extend(panel(study, rows, None, criterion, Group::CsvRoad));
    }
    if figs.is_empty() {
        return Ok(Vec::new());
    }
    // One legend for the grid (every panel has the same controllers and colours), in the
    // first panel's lower left, with room below its curves so that it covers none of them.
    for fig in &mut figs[1..] {
        fig.legend = LegendCorner::Hidden;
    }
    figs[0].leave_room_for_legend(0.14, 0.1);
    let columns = figs.len().min(groups.len());
    write_svg_grid(&figs, columns, &dir.join(FRACTION_FIGURE))?;
    Ok(vec![format!("figures/{FRACTION_FIGURE}")])
}
