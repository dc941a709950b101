//! Benchmark figures (docs/design.md#11-certified-optima-and-the-benchmark-protocol): data profiles
//! (Moré & Wild, SIAM J. Optim. 20(1), 2009), the fraction of runs that reached a target against
//! cost, drawn as step functions on a log cost axis; and gap curves, the normalised gap (f −
//! f*)/(f(x₀) − f*) on log y against cost on log x. Built from plain (cost, value) series: nothing
//! here knows of vehicles.

use super::{Figure, LegendCorner, Series, SeriesStyle};

/// One labelled data profile: the corners (cost, fraction) of its step function, sorted by
/// cost, as `study::protocol::data_profile` returns them.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// Legend text (e.g. the optimiser).
    pub label: String,
    /// Corners (cost, fraction reached) in increasing cost.
    pub corners: Vec<(f64, f64)>,
}

/// The polyline of a step function through `corners`, flat from the last corner to `x_end`:
/// (c₁, 0), (c₁, f₁), (c₂, f₁), (c₂, f₂), …, (x_end, f_last).
pub fn steps(corners: &[(f64, f64)], x_end: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * corners.len() + 1);
    let mut level = 0.0;
    for &(c, f) in corners {
        out.push((c, level));
        out.push((c, f));
        level = f;
    }
    if let Some(&(c, _)) = corners.last() {
        if x_end > c {
            out.push((x_end, level));
        }
    }
    out
}

/// A data-profile figure: one step curve per profile over the common cost range, fraction
/// reached on [0, 1], log cost axis described by `cost_label` (quantity and unit).
pub fn data_profile(title: &str, cost_label: &str, profiles: &[Profile]) -> Figure {
    let costs = profiles.iter().flat_map(|p| p.corners.iter().map(|c| c.0));
    let x_end = costs
        .filter(|c| c.is_finite() && *c > 0.0)
        .fold(0.0_f64, f64::max);
    let mut fig = Figure::new(
        title,
        cost_label,
        "fraction of runs that reached the target",
    );
    fig.log_x = true;
    fig.y_range = Some((0.0, 1.05));
    fig.legend = LegendCorner::UpperLeft;
    for p in profiles {
        let points = steps(&p.corners, x_end * 1.2);
        fig.series
            .push(Series::new(p.label.clone(), points, SeriesStyle::Line));
    }
    fig
}

/// One gap curve: (cost, best f so far) after each objective call.
#[derive(Clone, Debug, PartialEq)]
pub struct GapRun {
    /// The group the run belongs to (e.g. its optimiser): one colour and one legend entry
    /// per group, whatever its number of runs (starts).
    pub label: String,
    /// f(x₀) of the run's start.
    pub f_start: f64,
    /// (cost, best criterion so far), in increasing cost.
    pub history: Vec<(f64, f64)>,
}

/// The normalised gap (f − f*)/(f₀ − f*) of each point, floored at `floor` (a run at or
/// below f* would leave a log axis), as a step function (best so far).
pub fn gap_points(
    history: &[(f64, f64)],
    f_star: f64,
    f_start: f64,
    floor: f64,
) -> Vec<(f64, f64)> {
    let scale = f_start - f_star;
    let gap = |f: f64| ((f - f_star) / scale).max(floor);
    let mut out = Vec::with_capacity(2 * history.len());
    for (k, &(c, f)) in history.iter().enumerate() {
        if k > 0 {
            out.push((c, gap(history[k - 1].1)));
        }
        out.push((c, gap(f)));
    }
    out
}

/// A gap figure for one case: one curve per run (normalised by its own start), log gap
/// against log cost, one colour per label (the runs of one optimiser from its several
/// starts), which the legend names once with its number of runs. Gaps below `floor` are
/// drawn at the floor, which the y label says.
pub fn gap_figure(
    title: &str,
    cost_label: &str,
    f_star: f64,
    runs: &[GapRun],
    floor: f64,
) -> Figure {
    let y_label = format!("gap (f − f*)/(f(x₀) − f*) [-], floored at {floor:e}");
    let mut fig = Figure::new(title, cost_label, y_label);
    fig.log_x = true;
    fig.log_y = true;
    fig.legend = LegendCorner::LowerLeft;
    // The groups in first-seen order with their number of runs, and whether the legend
    // has named each yet.
    let mut groups: Vec<(&str, usize)> = Vec::new();
    for r in runs {
        match groups.iter_mut().find(|g| g.0 == r.label) {
            Some(g) => g.1 += 1,
            None => groups.push((&r.label, 1)),
        }
    }
    let mut named = vec![false; groups.len()];
    for r in runs {
        let group = groups.iter().position(|g| g.0 == r.label).unwrap_or(0);
        let legend = match (std::mem::replace(&mut named[group], true), groups[group].1) {
            (true, _) => String::new(),
            (false, 1) => r.label.clone(),
            (false, k) => format!("{} ({k} runs)", r.label),
        };
        let points = gap_points(&r.history, f_star, r.f_start, floor);
        fig.series
            .push(Series::new(legend, points, SeriesStyle::Line).with_colour(group));
    }
    fig
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::render_svg;
    use std::path::Path;

    #[test]
    fn steps_by_hand() {
        let s = steps(&[(1.0, 0.25), (3.0, 0.5), (3.0, 0.75)], 10.0);
        let want = [
            (1.0, 0.0),
            (1.0, 0.25),
            (3.0, 0.25),
            (3.0, 0.5),
            (3.0, 0.5),
            (3.0, 0.75),
            (10.0, 0.75),
        ];
        assert_eq!(s, want);
        assert!(steps(&[], 10.0).is_empty());
    }

    #[test]
    fn gap_points_by_hand() {
        // f* = 2, f0 = 10: gaps 1, 0.5, 0.5, 1e-3 floor for f = 1 (below f*).
        let g = gap_points(&[(1.0, 10.0), (2.0, 6.0), (4.0, 1.0)], 2.0, 10.0, 1e-3);
        assert_eq!(
            g,
            vec![(1.0, 1.0), (2.0, 1.0), (2.0, 0.5), (4.0, 0.5), (4.0, 1e-3)]
        );
    }

    /// The runs of one optimiser share a colour and one legend entry that counts them.
    #[test]
    fn gap_curves_one_colour_and_legend_entry_per_optimiser() {
        let run = |label: &str| GapRun {
            label: label.into(),
            f_start: 10.0,
            history: vec![(0.1, 10.0), (1.0, 3.0)],
        };
        let runs = [run("scp"), run("lbfgs"), run("scp"), run("scp")];
        let fig = gap_figure("c", "CPU time [s]", 2.0, &runs, 1e-6);
        let labels: Vec<&str> = fig.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["scp (3 runs)", "lbfgs", "", ""]);
        let colours: Vec<Option<usize>> = fig.series.iter().map(|s| s.colour).collect();
        assert_eq!(colours, [Some(0), Some(1), Some(0), Some(0)]);
    }

    /// Both figures render with their labels, legends and log axes (tick labels of decades).
    #[test]
    fn figures_render_with_labels_and_legends() {
        let profiles = [
            Profile {
                label: "scp".into(),
                corners: vec![(0.5, 0.25), (2.0, 0.75)],
            },
            Profile {
                label: "hooke-jeeves".into(),
                corners: vec![(4.0, 0.5)],
            },
        ];
        let fig = data_profile("τ = 1e-2", "CPU time [s]", &profiles);
        let svg = render_svg(&fig, Path::new("profile.svg")).unwrap();
        for text in ["scp", "hooke-jeeves", "CPU time [s]", "fraction of runs"] {
            assert!(svg.contains(text), "{text}");
        }
        let runs = [GapRun {
            label: "lbfgs, start 1".into(),
            f_start: 10.0,
            history: vec![(0.1, 10.0), (1.0, 3.0), (10.0, 2.001)],
        }];
        let fig = gap_figure("smooth Ω1 d3", "CPU time [s]", 2.0, &runs, 1e-6);
        assert!(fig.log_y);
        let svg = render_svg(&fig, Path::new("gap.svg")).unwrap();
        assert!(svg.contains("lbfgs, start 1") && svg.contains("gap (f − f*)"));
        let ticks: Vec<&str> = svg
            .split("<text")
            .filter_map(|t| t.split('>').nth(1))
            .map(|t| t.split('<').next().unwrap_or("").trim())
            .collect();
        for decade in ["0.0001", "0.001", "0.01", "0.1", "1", "10"] {
            assert!(ticks.contains(&decade), "tick {decade} in {ticks:?}");
        }
    }
}
