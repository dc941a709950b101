//! Tests of the SVG figures on synthetic curves.

use std::path::Path;

use super::draw::series_colour;
use super::*;

fn sine(n: usize, phase: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let t = 3.0 * i as f64 / (n - 1) as f64;
            (t, (2.0 * t + phase).sin())
        })
        .collect()
}

fn demo_figure() -> Figure {
    Figure::new("Seat acceleration", "time t [s]", "acceleration a [m/s²]")
        .with_series(Series::new("before", sine(300, 0.0), SeriesStyle::Line))
        .with_series(Series::new(
            "after",
            sine(300, 1.0),
            SeriesStyle::LineWithMarkers,
        ))
        .with_series(Series::new("nodes", sine(7, 2.0), SeriesStyle::Markers))
}

/// Hex colour as plotters writes it.
fn hex(index: usize) -> String {
    let c = series_colour(index);
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Checks that every opened tag is closed in order (self-closing tags aside).
fn assert_balanced_tags(svg: &str) {
    let mut stack: Vec<String> = Vec::new();
    for piece in svg.split('<').skip(1) {
        let tag = &piece[..piece.find('>').expect("unterminated tag")];
        if tag.starts_with('?') || tag.starts_with('!') || tag.ends_with('/') {
            continue;
        }
        let name = tag
            .trim_start_matches('/')
            .split_whitespace()
            .next()
            .unwrap();
        if tag.starts_with('/') {
            assert_eq!(stack.pop().as_deref(), Some(name), "mismatched </{name}>");
        } else {
            stack.push(name.to_string());
        }
    }
    assert!(stack.is_empty(), "unclosed tags {stack:?}");
}

/// The trimmed contents of every `<text>` element.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let body = &t[t.find('>').unwrap() + 1..];
            body[..body.find("</text>").unwrap()].trim().to_string()
        })
        .collect()
}

fn has_text(svg: &str, text: &str) -> bool {
    texts(svg).iter().any(|t| t == text)
}

fn polylines_with_stroke(svg: &str, colour: &str) -> usize {
    svg.matches("<polyline")
        .zip(svg.split("<polyline").skip(1))
        .filter(|(_, rest)| {
            rest[..rest.find("/>").unwrap()].contains(&format!("stroke=\"{colour}\""))
        })
        .count()
}

#[test]
fn figure_has_title_axis_labels_legend_and_one_polyline_per_line_series() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub/fig.svg");
    write_svg(&demo_figure(), &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.trim_start().starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_balanced_tags(&svg);
    for text in [
        "Seat acceleration",
        "time t [s]",
        "acceleration a [m/s²]",
        "before",
        "after",
        "nodes",
    ] {
        assert!(has_text(&svg, text), "missing text {text}");
    }
    assert_eq!(polylines_with_stroke(&svg, &hex(0)), 1);
    assert_eq!(polylines_with_stroke(&svg, &hex(1)), 1);
    assert_eq!(polylines_with_stroke(&svg, &hex(2)), 0);
    let dots = svg.matches("<circle").count();
    assert!(dots >= 300 + 7, "{dots} circles");
    // Only the figure remains in the folder (the temporary file was renamed).
    assert_eq!(
        std::fs::read_dir(path.parent().unwrap()).unwrap().count(),
        1
    );
}

#[test]
fn text_is_escaped_and_non_finite_points_are_skipped() {
    let mut points = sine(50, 0.0);
    points[10].1 = f64::NAN;
    points[20].0 = f64::INFINITY;
    let fig = Figure::new("a < b & c", "x [m]", "y [m]").with_series(Series::new(
        "s",
        points,
        SeriesStyle::Line,
    ));
    let svg = render_svg(&fig, Path::new("mem.svg")).unwrap();
    assert!(svg.contains("a &lt; b &amp; c"));
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
    let line = svg
        .split("<polyline")
        .find(|l| l.contains(&format!("stroke=\"{}\"", hex(0))))
        .unwrap();
    let points_attr = &line[line.find("points=\"").unwrap() + 8..];
    let n = points_attr[..points_attr.find('"').unwrap()]
        .split_whitespace()
        .count();
    assert_eq!(n, 48);
}

#[test]
fn empty_figure_is_a_valid_plot_saying_no_data() {
    let fig = Figure::new("Nothing", "x [m]", "y [m]")
        .with_series(Series::new("empty", Vec::new(), SeriesStyle::Line))
        .with_series(Series::new(
            "nan",
            vec![(f64::NAN, 1.0)],
            SeriesStyle::Markers,
        ));
    let svg = render_svg(&fig, Path::new("mem.svg")).unwrap();
    assert_balanced_tags(&svg);
    assert!(has_text(&svg, "no data") && has_text(&svg, "empty") && has_text(&svg, "nan"));
    assert!(render_svg(&Figure::default(), Path::new("mem.svg")).is_ok());
}

#[test]
fn log_axis_skips_non_positive_x() {
    let points: Vec<(f64, f64)> = (-2..40).map(|i| (1.2f64.powi(i) - 1.0, i as f64)).collect();
    let mut fig = Figure::new(
        "Best criterion vs CPU time",
        "CPU time [s]",
        "criterion [-]",
    )
    .with_series(Series::new(
        "Nelder–Mead",
        points,
        SeriesStyle::LineWithMarkers,
    ));
    fig.log_x = true;
    let svg = render_svg(&fig, Path::new("mem.svg")).unwrap();
    assert_balanced_tags(&svg);
    assert_eq!(polylines_with_stroke(&svg, &hex(0)), 1);
}

#[test]
fn fixed_ranges_clip_and_bad_ranges_are_refused() {
    let mut fig = demo_figure();
    fig.y_range = Some((-0.5, 0.5));
    let svg = render_svg(&fig, Path::new("mem.svg")).unwrap();
    assert!(
        polylines_with_stroke(&svg, &hex(0)) > 1,
        "clipping splits the sine"
    );
    fig.x_range = Some((2.0, 1.0));
    let err = write_svg(&fig, Path::new("/tmp/never.svg"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("/tmp/never.svg") && err.contains("x_range = (2, 1)"),
        "{err}"
    );
    fig.x_range = Some((0.0, 1.0));
    fig.log_x = true;
    assert!(matches!(
        render_svg(&fig, Path::new("m")),
        Err(FigureError::Invalid { .. })
    ));
}

#[test]
fn grid_places_panels_side_by_side() {
    let figs: Vec<Figure> =
        (0..3)
            .map(|i| {
                Figure::new(format!("panel {i}"), "time t [s]", "force F [N]").with_series(
                    Series::new(format!("curve {i}"), sine(100, i as f64), SeriesStyle::Line),
                )
            })
            .collect();
    let svg = render_svg_grid(&figs, 3, Path::new("mem.svg")).unwrap();
    assert!(svg.contains(&format!("width=\"{}\"", 3 * PANEL_SIZE.0)));
    assert!(svg.contains(&format!("height=\"{}\"", PANEL_SIZE.1)));
    for i in 0..3 {
        assert!(has_text(&svg, &format!("panel {i}")) && has_text(&svg, &format!("curve {i}")));
    }
    assert!(render_svg_grid(&figs, 0, Path::new("m")).is_err());
    assert!(render_svg_grid(&[], 2, Path::new("m")).is_err());
}

#[test]
fn unwritable_path_names_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    let path = blocker.join("fig.svg");
    let err = write_svg(&demo_figure(), &path).unwrap_err();
    assert!(matches!(err, FigureError::Io { .. }));
    assert!(err.to_string().contains(&path.display().to_string()));
}

/// Writes a single and a 3-panel grid figure (log axis, empty panel) end to end; set
/// SEATOPT_FIGURE_DEMO=DIR to keep them for looking at.
#[test]
fn demo_figures_for_visual_check() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("SEATOPT_FIGURE_DEMO")
        .map_or(tmp.path().to_path_buf(), std::path::PathBuf::from);
    write_svg(&demo_figure(), &dir.join("single.svg")).unwrap();
    let mut log = Figure::new(
        "Best criterion vs CPU time",
        "CPU time [s]",
        "criterion Ω1 [m/s²]",
    );
    log.log_x = true;
    for (i, name) in ["Nelder–Mead", "Hooke–Jeeves", "random search"]
        .iter()
        .enumerate()
    {
        let pts = (1..30)
            .map(|k| {
                (
                    0.01 * 1.3f64.powi(k),
                    1.0 / (1.0 + k as f64 * (i + 1) as f64),
                )
            })
            .collect();
        log.series
            .push(Series::new(*name, pts, SeriesStyle::LineWithMarkers));
    }
    let empty = Figure::new("Empty", "x [m]", "y [m]");
    write_svg_grid(&[demo_figure(), log, empty], 3, &dir.join("grid.svg")).unwrap();
    for name in ["single.svg", "grid.svg"] {
        assert!(std::fs::read_to_string(dir.join(name))
            .unwrap()
            .contains("</svg>"));
    }
}

#[test]
fn legend_room_is_a_share_of_the_span_per_series_above_the_data() {
    // Data in [2, 8] (0 is kept in the range): span 8, margins 0.4, room 0.1 · 8 · 2 = 1.6.
    let mut fig = Figure::new("t", "x", "y")
        .with_series(Series::new(
            "a",
            vec![(0.0, 2.0), (1.0, 8.0)],
            SeriesStyle::Line,
        ))
        .with_series(Series::new("b", vec![(0.0, 4.0)], SeriesStyle::Line));
    fig.leave_room_for_legend(0.1, 0.0);
    let (lo, hi) = fig.y_range.unwrap();
    assert!(
        (lo + 0.4).abs() < 1e-12 && (hi - 10.0).abs() < 1e-12,
        "{lo}, {hi}"
    );
    // Flat data: the span is taken at least min_span.
    let mut flat = Figure::new("t", "x", "y").with_series(Series::new(
        "a",
        vec![(0.0, 0.0)],
        SeriesStyle::Line,
    ));
    flat.leave_room_for_legend(0.1, 1.0);
    assert_eq!(flat.y_range, Some((-0.05, 0.05 + 0.1)));
}

#[test]
fn legend_room_goes_below_for_a_lower_left_legend_and_keeps_a_fixed_range() {
    // A fixed (clipped) range [−1, 1]: span 2, margins 0.1, room 0.1 · 2 · 2 = 0.4 below.
    let mut fig = Figure::new("t", "x", "y")
        .with_series(Series::new(
            "a",
            vec![(0.0, -14.0), (1.0, 0.9)],
            SeriesStyle::Line,
        ))
        .with_series(Series::new("b", vec![(0.0, 0.5)], SeriesStyle::Line));
    fig.y_range = Some((-1.0, 1.0));
    fig.legend = LegendCorner::LowerLeft;
    fig.leave_room_for_legend(0.1, 0.0);
    let (lo, hi) = fig.y_range.unwrap();
    assert!(
        (lo + 1.5).abs() < 1e-12 && (hi - 1.1).abs() < 1e-12,
        "{lo}, {hi}"
    );
    // Hidden: margins only.
    fig.y_range = Some((-1.0, 1.0));
    fig.legend = LegendCorner::Hidden;
    fig.leave_room_for_legend(0.1, 0.0);
    assert_eq!(fig.y_range, Some((-1.1, 1.1)));
}
