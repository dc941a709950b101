//! Figures of the robustness study (docs/design.md#13-robustness-and-real-time-alternatives): Δa_w
//! and ΔΩ_ref against speed per design (one panel per bump), the perturbations (arrival, height,
//! driver) as grouped bars of ΔΩ_ref, and a_w on the random roads per class against speed.

use std::path::Path;

use crate::study::error::Result;

use super::definition::{Bump, Design, RobustnessStudy};
use super::report::{change_percent, reference_outcome};
use super::scenario::{Group, ScenarioResult};
use crate::figures::{write_svg_grid, Figure, LegendCorner, Series, SeriesStyle};

/// Writes the figures into `dir`; returns their paths relative to the results folder.
pub fn write_figures(
    study: &RobustnessStudy,
    results: &[ScenarioResult],
    dir: &Path,
) -> Result<Vec<String>> {
    let mut names = Vec::new();
    let mut put = |name: &str, figs: Vec<Figure>, columns: usize| -> Result<()> {
        if !figs.is_empty() {
            write_svg_grid(&figs, columns, &dir.join(name))?;
            names.push(format!("figures/{name}"));
        }
        Ok(())
    };
    let mut speed = Vec::new();
    for &bump in &study.bumps {
        speed.push(against_speed(study, results, bump, "a_w", |m| m.a_w));
        speed.push(against_speed(study, results, bump, "Ω_ref", |m| {
            m.omega_ref
        }));
    }
    put("robustness_speed.svg", speed, 2)?;
    let bars: Vec<Figure> = study
        .bumps
        .iter()
        .map(|&b| perturbation_bars(study, results, b))
        .collect();
    put("robustness_perturbations.svg", bars, 1)?;
    let roads: Vec<Figure> = study
        .road_classes
        .iter()
        .map(|&c| {
            let rows: Vec<&ScenarioResult> = results
                .iter()
                .filter(|r| r.scenario.road_class == Some(c))
                .collect();
            let series = merge_indistinguishable(per_design(study, &rows, |r, o| {
                Some((r.scenario.speed_kmh, o.metrics.a_w))
            }));
            // a_w rises with speed: the upper left is empty.
            let mut fig = Figure::new(
                format!("ISO 8608 class {} road", c.name()),
                "speed v [km/h]",
                "a_w [m/s²]",
            )
            .with_all(series);
            fig.legend = LegendCorner::UpperLeft;
            fig
        })
        .collect();
    put("robustness_random_roads.svg", roads, 3)?;
    Ok(names)
}

trait WithAll {
    fn with_all(self, series: Vec<Series>) -> Self;
}

impl WithAll for Figure {
    fn with_all(self, series: Vec<Series>) -> Self {
        series.into_iter().fold(self, Figure::with_series)
    }
}

/// One series per design of the points `point(result, outcome)`, each in its design's own
/// palette entry (its place in the study's list, so a design has one colour in every
/// figure).
fn per_design(
    study: &RobustnessStudy,
    rows: &[&ScenarioResult],
    point: impl Fn(&ScenarioResult, &super::scenario::Outcome) -> Option<(f64, f64)>,
) -> Vec<Series> {
    study
        .designs
        .iter()
        .enumerate()
        .filter_map(|(index, &d)| {
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter_map(|r| {
                    r.outcomes
                        .iter()
                        .find(|o| o.design == d)
                        .and_then(|o| point(r, o))
                })
                .collect();
            (!points.is_empty()).then(|| {
                Series::new(d.name(), points, SeriesStyle::LineWithMarkers).with_colour(index)
            })
        })
        .collect()
}

/// Share of a figure's y span within which two lines cannot be told apart (0.5 %: about
/// the line's width on a panel).
const INDISTINGUISHABLE: f64 = 0.005;

/// Merges each series that lies within [`INDISTINGUISHABLE`] of the figure's y span of an
/// earlier one at every point into that one: drawn apart, the later line would hide the
/// earlier. The label says how close: "earlier = later" where the points are the same to
/// 1e-9 (e.g. a semi-active law whose optimal gain came out 0 is the passive seat),
/// "earlier ~ later" otherwise (e.g. hybrid, whose groundhook part came out negligible,
/// against skyhook). The tables keep the exact values.
fn merge_indistinguishable(series: Vec<Series>) -> Vec<Series> {
    let ys = series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
    let (lo, hi) = ys
        .filter(|y| y.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
    let tolerance = INDISTINGUISHABLE * (hi - lo);
    let mut out: Vec<Series> = Vec::new();
    for s in series {
        let exact = out.iter().position(|o| coincide(&o.points, &s.points));
        let close = || {
            out.iter().position(|o| {
                o.points.len() == s.points.len()
                    && o.points.iter().zip(&s.points).all(|(p, q)| {
                        (p.0 - q.0).abs() <= 1e-9 * p.0.abs().max(1.0)
                            && (p.1 - q.1).abs() <= tolerance
                    })
            })
        };
        let (found, joiner) = match exact {
            Some(i) => (Some(i), "="),
            None => (close(), "~"),
        };
        match found {
            Some(i) => out[i].label = format!("{} {joiner} {}", out[i].label, s.label),
            None => out.push(s),
        }
    }
    out
}

/// Whether two point lists are the same to 1e-9 (relative to the larger magnitude, at least
/// 1): on a figure they are one line.
fn coincide(a: &[(f64, f64)], b: &[(f64, f64)]) -> bool {
    let close = |u: f64, v: f64| (u - v).abs() <= 1e-9 * u.abs().max(v.abs()).max(1.0);
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(p, q)| close(p.0, q.0) && close(p.1, q.1))
}

/// Δ(metric) % against the reference, per design, against speed.
fn against_speed(
    study: &RobustnessStudy,
    results: &[ScenarioResult],
    bump: Bump,
    what: &str,
    metric: impl Fn(&crate::objective::Metrics) -> f64,
) -> Figure {
    let rows: Vec<&ScenarioResult> = results
        .iter()
        .filter(|r| r.scenario.group == Group::Speed && r.scenario.bump == Some(bump))
        .collect();
    let series = merge_indistinguishable(per_design(study, &rows, |r, o| {
        let reference = reference_outcome(r)?;
        Some((
            r.scenario.speed_kmh,
            change_percent(metric(&o.metrics), metric(&reference.metrics)),
        ))
    }));
    let mut fig = Figure::new(
        format!("{} bump: {what} against the reference seat", bump.name()),
        "speed v [km/h] (design: the optimised speed)",
        format!("Δ{what} [%]"),
    )
    .with_all(series);
    // Every corner holds data (the reference's 0 % line runs along the top on the right):
    // room above the data for the legend's entries, one per design.
    fig.leave_room_for_legend(0.06, 1.0);
    fig
}

/// Grouped bars of ΔΩ_ref per perturbation scenario, one bar outline per design.
fn perturbation_bars(study: &RobustnessStudy, results: &[ScenarioResult], bump: Bump) -> Figure {
    let rows: Vec<&ScenarioResult> = results
        .iter()
        .filter(|r| {
            r.scenario.bump == Some(bump)
                && matches!(
                    r.scenario.group,
                    Group::Arrival | Group::Height | Group::Driver
                )
        })
        .collect();
    let labels: Vec<String> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let sc = &r.scenario;
            let what = match sc.group {
                Group::Arrival => format!("t{:+}s", sc.arrival_shift_s),
                Group::Height => format!("h×{}", sc.height_factor),
                _ => format!("{}kg", sc.driver_mass_kg),
            };
            format!("{} {what}", i + 1)
        })
        .collect();
    let designs: Vec<Design> = study.designs.clone();
    let width = 0.8 / designs.len() as f64;
    let mut fig = Figure::new(
        format!("{} bump: perturbations off the design case", bump.name()),
        labels.join(", "),
        "ΔΩ_ref against the reference [%]",
    );
    for (j, &d) in designs.iter().enumerate() {
        let mut points = Vec::new();
        for (i, r) in rows.iter().enumerate() {
            let (Some(o), Some(reference)) = (
                r.outcomes.iter().find(|o| o.design == d),
                reference_outcome(r),
            ) else {
                continue;
            };
            let y = change_percent(o.metrics.omega_ref, reference.metrics.omega_ref);
            let x = (i + 1) as f64 + (j as f64 - 0.5 * (designs.len() - 1) as f64) * width;
            let (a, b) = (x - 0.45 * width, x + 0.45 * width);
            points.extend([(a, 0.0), (a, y), (b, y), (b, 0.0)]);
        }
        fig = fig.with_series(Series::new(d.name(), points, SeriesStyle::Line));
    }
    // Bars hang from 0 in every group: room on the right for the legend.
    fig.x_range = Some((0.4, rows.len() as f64 + 3.9));
    fig
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coincident_points_are_one_line_and_distinct_ones_are_not() {
        let a = vec![(5.0, -20.0), (10.0, -37.5)];
        let same = vec![(5.0, -20.0 * (1.0 + 1e-12)), (10.0, -37.5)];
        let apart = vec![(5.0, -20.0), (10.0, -37.4)];
        assert!(coincide(&a, &same));
        assert!(!coincide(&a, &apart));
        assert!(!coincide(&a, &a[..1]));
    }

    #[test]
    fn lines_closer_than_the_figure_can_show_share_one_entry() {
        let line = |label: &str, ys: [f64; 3]| {
            let points = [5.0, 10.0, 15.0].into_iter().zip(ys).collect();
            Series::new(label, points, SeriesStyle::LineWithMarkers)
        };
        // Span 100: within 0.5 (0.5 %) at every point merges, 1.0 off at one point does not.
        let merged = merge_indistinguishable(vec![
            line("reference", [0.0, 0.0, 0.0]),
            line("skyhook", [-20.0, -50.0, -100.0]),
            line("hybrid", [-20.4, -50.1, -99.6]),
            line("groundhook", [-21.0, -50.0, -100.0]),
            line("passive", [-21.0, -50.0, -100.0]),
        ]);
        let labels: Vec<&str> = merged.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(
            labels,
            ["reference", "skyhook ~ hybrid", "groundhook = passive"]
        );
    }
}
