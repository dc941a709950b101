//! The study's figures (docs/design.md#10-outputs; paper Figs. 10–15): decision-variable courses,
//! seat acceleration before/after, Ω1 vs Ω2 summaries, best Ω_ref against CPU seconds per case, and
//! the cabin floor's spectrum against the seat's isolation frequency.

use std::path::Path;

use crate::study::error::Result;

use super::report::StudyResults;
use super::runner::{ReferenceFile, RunFile};
use super::spectrum::{amplitude, natural_frequency};
use crate::figures::{write_svg_grid, Figure, Series, SeriesStyle};
use crate::objective::variables::VariableSet;
use crate::objective::CriterionKind;
use crate::simulation::road::Road;

/// Writes every figure of the study into `dir`; returns the file names.
pub fn write_figures(results: &StudyResults, dir: &Path) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for (bump, reference) in results.definition.bumps.iter().zip(&results.references) {
        let b = bump.short_name();
        let mut put = |name: String, figs: Vec<Figure>, columns: usize| -> Result<()> {
            write_svg_grid(&figs, columns, &dir.join(&name))?;
            names.push(name);
            Ok(())
        };
        put(
            format!("decision_variables_{b}.svg"),
            decision_variables(results, bump),
            2,
        )?;
        put(
            format!("seat_acceleration_{b}.svg"),
            seat_acceleration(results, bump, reference),
            3,
        )?;
        put(
            format!("criteria_{b}.svg"),
            criteria(results, bump, reference),
            2,
        )?;
        for &criterion in &results.definition.criteria {
            put(
                format!("convergence_{b}_{}.svg", criterion.name()),
                convergence(results, bump, criterion),
                3,
            )?;
        }
        put(
            format!("cabin_spectrum_{b}.svg"),
            vec![cabin_spectrum(reference)],
            1,
        )?;
    }
    Ok(names)
}

fn times(n: usize, step: f64) -> impl Iterator<Item = f64> {
    (0..n).map(move |k| k as f64 * step)
}

fn signal_series(label: &str, a: &[f64], step: f64) -> Series {
    Series::new(
        label,
        times(a.len(), step).zip(a.iter().copied()).collect(),
        SeriesStyle::Line,
    )
}

/// Node values of one parameter in a run, with the hold before t_1: (t, value).
fn course(run: &RunFile, prefix: &str) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = run
        .names
        .iter()
        .zip(&run.record.x_best)
        .filter_map(|(n, v)| {
            n.strip_prefix(prefix)
                .and_then(|t| t.parse::<f64>().ok())
                .map(|t| (t, *v))
        })
        .collect();
    if let Some(&(_, first)) = pts.first() {
        pts.insert(0, (0.0, first));
    }
    pts
}

fn decision_variables(results: &StudyResults, bump: &Road) -> Vec<Figure> {
    let method = results.paper_optimiser();
    let criterion = if results.definition.criteria.contains(&CriterionKind::Omega2) {
        CriterionKind::Omega2
    } else {
        results.definition.criteria[0]
    };
    let mut damping = Figure::new(
        format!(
            "Seat damping, {} bump ({}, {})",
            bump.name(),
            criterion.name(),
            method.name()
        ),
        "time t [s]",
        "seat damping d [N·s/m]",
    );
    let mut stiffness = Figure::new(
        format!(
            "Seat stiffness, {} bump ({}, {})",
            bump.name(),
            criterion.name(),
            method.name()
        ),
        "time t [s]",
        "seat stiffness c [N/m]",
    );
    for v in VariableSet::ALL {
        let Some(run) = results.run(bump, criterion, v, method) else {
            continue;
        };
        if v.has_damping() {
            damping.series.push(Series::new(
                format!("optimised {v}"),
                course(run, "damping_t"),
                SeriesStyle::LineWithMarkers,
            ));
        }
        if v.has_stiffness() {
            stiffness.series.push(Series::new(
                format!("optimised {v}"),
                course(run, "stiffness_t"),
                SeriesStyle::LineWithMarkers,
            ));
        }
    }
    let t_end = results.definition.manoeuvre.duration;
    damping.series.push(Series::new(
        "reference 1500 N·s/m",
        vec![(0.0, 1500.0), (t_end, 1500.0)],
        SeriesStyle::Line,
    ));
    stiffness.series.push(Series::new(
        "reference 90 000 N/m",
        vec![(0.0, 9.0e4), (t_end, 9.0e4)],
        SeriesStyle::Line,
    ));
    vec![damping, stiffness]
}

/// A panel of seat accelerations: the reference seat and the given optimised runs.
fn signal_panel(title: String, reference: &ReferenceFile, runs: Vec<(String, &RunFile)>) -> Figure {
    let mut fig = Figure::new(title, "time t [s]", "seat acceleration z̈ [m/s²]");
    fig.series.push(signal_series(
        "reference seat",
        &reference.seat_acc,
        reference.step,
    ));
    for (label, run) in runs {
        fig.series
            .push(signal_series(&label, &run.signal_after, reference.step));
    }
    fig
}

/// Paper Figs. 11–13: one panel per variable set, each criterion's optimum beside the reference.
fn seat_acceleration(
    results: &StudyResults,
    bump: &Road,
    reference: &ReferenceFile,
) -> Vec<Figure> {
    let method = results.paper_optimiser();
    let def = &results.definition;
    def.variables
        .iter()
        .map(|&v| {
            let runs = def
                .criteria
                .iter()
                .filter_map(|&c| {
                    results
                        .run(bump, c, v, method)
                        .map(|r| (format!("optimised for {}", c.name()), r))
                })
                .collect();
            signal_panel(
                format!("{} bump, variables {v} ({})", bump.name(), method.name()),
                reference,
                runs,
            )
        })
        .collect()
}

/// Paper Figs. 14–15: one panel per criterion, each variable set's optimum beside the reference.
fn criteria(results: &StudyResults, bump: &Road, reference: &ReferenceFile) -> Vec<Figure> {
    let method = results.paper_optimiser();
    let def = &results.definition;
    def.criteria
        .iter()
        .map(|&c| {
            let runs = def
                .variables
                .iter()
                .filter_map(|&v| results.run(bump, c, v, method).map(|r| (format!("{v}"), r)))
                .collect();
            signal_panel(
                format!(
                    "{} bump, minimising {} ({})",
                    bump.name(),
                    c.name(),
                    method.name()
                ),
                reference,
                runs,
            )
        })
        .collect()
}

fn convergence(results: &StudyResults, bump: &Road, criterion: CriterionKind) -> Vec<Figure> {
    results
        .definition
        .variables
        .iter()
        .map(|&v| {
            let mut fig = Figure::new(
                format!("{} bump, {}, {v}", bump.name(), criterion.name()),
                "CPU time [s]",
                "Ω_ref at the best point so far [–]",
            );
            for &o in &results.definition.optimisers {
                if let Some(run) = results.run(bump, criterion, v, o) {
                    fig.series
                        .push(Series::new(o.label(), trajectory(run), SeriesStyle::Line));
                }
            }
            fig
        })
        .collect()
}

/// (CPU s, Ω_ref at the best point) as a step curve.
fn trajectory(run: &RunFile) -> Vec<(f64, f64)> {
    let mut pts = Vec::new();
    for (h, r) in run.record.history.iter().zip(&run.omega_ref_trajectory) {
        if let Some(&(_, last)) = pts.last() {
            pts.push((h.cpu_seconds, last));
        }
        pts.push((h.cpu_seconds, *r));
    }
    pts
}

fn cabin_spectrum(r: &ReferenceFile) -> Figure {
    let freqs: Vec<f64> = (1..=200).map(|k| k as f64 * 0.1).collect();
    let spectrum = |a: &[f64]| {
        freqs
            .iter()
            .map(|&f| (f, amplitude(a, r.step, f)))
            .collect::<Vec<_>>()
    };
    let cabin = spectrum(&r.cabin_acc);
    let top = cabin.iter().map(|p| p.1).fold(0.0, f64::max) * 1.05;
    let f_ref = 2f64.sqrt() * natural_frequency(r.seat_stiffness, r.seat_mass);
    let f_min = 2f64.sqrt() * natural_frequency(r.stiffness_lower_bound, r.seat_mass);
    Figure::new(
        format!(
            "Acceleration spectra, {} bump, reference seat",
            r.bump.name()
        ),
        "frequency f [Hz]",
        "amplitude |A(f)| [m/s²]",
    )
    .with_series(Series::new(
        "cabin floor under the seat",
        cabin,
        SeriesStyle::Line,
    ))
    .with_series(Series::new(
        "seat (driver)",
        spectrum(&r.seat_acc),
        SeriesStyle::Line,
    ))
    .with_series(Series::new(
        format!("isolation above √2·f_n = {f_ref:.1} Hz (reference)"),
        vec![(f_ref, 0.0), (f_ref, top)],
        SeriesStyle::Line,
    ))
    .with_series(Series::new(
        format!("√2·f_n = {f_min:.1} Hz at the lowest stiffness"),
        vec![(f_min, 0.0), (f_min, top)],
        SeriesStyle::Line,
    ))
}
