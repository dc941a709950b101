//! Drawing figures with plotters' SVG backend: panels, mesh, series and legend.

use std::path::Path;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axes::{check_range, clip_polyline, plottable, ranges, tick_label};
use super::{Figure, FigureError, LegendCorner, Series, SeriesStyle};

/// Tableau-10 palette and two dark colours after it: distinct colours in series order
/// (repeating after 12; the control study's figure has 11 controllers).
const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 40, 100),
    RGBColor(0, 0, 0),
];

/// Font family of every text (the SVG viewer picks the actual font).
const FONT: &str = "sans-serif";

/// Line width of series, px.
const LINE_WIDTH: u32 = 2;

/// Marker radius, px.
const MARKER_RADIUS: i32 = 3;

/// Colour of the `index`-th series.
pub(crate) fn series_colour(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Checks a figure's fixed ranges before drawing.
pub(crate) fn validate(fig: &Figure, path: &Path) -> Result<(), FigureError> {
    let bad = |axis: &str, r: (f64, f64)| FigureError::Invalid {
        path: path.to_path_buf(),
        title: fig.title.clone(),
        message: format!(
            "{axis}_range = ({}, {}) must be finite and increasing{}",
            r.0,
            r.1,
            if (axis == "x" && fig.log_x) || (axis == "y" && fig.log_y) {
                ", > 0 on a log axis"
            } else {
                ""
            }
        ),
    };
    if let Some(r) = fig.x_range.filter(|&r| !check_range(r, fig.log_x)) {
        return Err(bad("x", r));
    }
    if let Some(r) = fig.y_range.filter(|&r| !check_range(r, fig.log_y)) {
        return Err(bad("y", r));
    }
    Ok(())
}

/// Renders `figs` into panels of `columns` per row, each `panel` pixels, as SVG text.
pub(crate) fn render(
    figs: &[&Figure],
    columns: usize,
    panel: (u32, u32),
    path: &Path,
) -> Result<String, FigureError> {
    let rows = figs.len().div_ceil(columns);
    let size = (panel.0 * columns as u32, panel.1 * rows as u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let failed = |e: String| FigureError::Draw {
            path: path.to_path_buf(),
            message: e,
        };
        root.fill(&WHITE).map_err(|e| failed(e.to_string()))?;
        for (area, fig) in root.split_evenly((rows, columns)).iter().zip(figs) {
            draw_figure(area, fig).map_err(failed)?;
        }
        root.present().map_err(|e| failed(e.to_string()))?;
    }
    Ok(svg)
}

/// Draws one figure into `area`.
fn draw_figure(area: &Area, fig: &Figure) -> Result<(), String> {
    let (x, y) = ranges(fig);
    let r = (x, y);
    match (fig.log_x, fig.log_y) {
        (false, false) => draw_chart(area, fig, (x.0..x.1, y.0..y.1), r),
        (true, false) => draw_chart(area, fig, ((x.0..x.1).log_scale(), y.0..y.1), r),
        (false, true) => draw_chart(area, fig, (x.0..x.1, (y.0..y.1).log_scale()), r),
        (true, true) => draw_chart(
            area,
            fig,
            ((x.0..x.1).log_scale(), (y.0..y.1).log_scale()),
            r,
        ),
    }
}

/// Draws the chart with the coordinates `(x_spec, y_spec)` (linear or log) over the ranges
/// `(xr, yr)`.
fn draw_chart<X, Y>(
    area: &Area,
    fig: &Figure,
    (x_spec, y_spec): (X, Y),
    (xr, yr): ((f64, f64), (f64, f64)),
) -> Result<(), String>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .caption(&fig.title, (FONT, 22))
        .margin(14)
        .x_label_area_size(52)
        .y_label_area_size(76)
        .build_cartesian_2d(x_spec, y_spec)
        .map_err(|e| e.to_string())?;
    let x_span = xr.1 - xr.0;
    let x_format = |v: &f64| match fig.log_x {
        true => tick_label(*v, 1e-6 * v.abs()),
        false => tick_label(*v, 1e-6 * x_span),
    };
    let y_format = |v: &f64| match fig.log_y {
        true => tick_label(*v, 1e-6 * v.abs()),
        false => tick_label(*v, 1e-6 * (yr.1 - yr.0)),
    };
    chart
        .configure_mesh()
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .axis_desc_style((FONT, 17))
        .label_style((FONT, 14))
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(|e| e.to_string())?;
    for (index, series) in fig.series.iter().enumerate() {
        let colour = series_colour(series.colour.unwrap_or(index));
        draw_series(&mut chart, fig, series, colour, (xr, yr))?;
    }
    let corner = match fig.legend {
        LegendCorner::UpperRight => Some(SeriesLabelPosition::UpperRight),
        LegendCorner::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
        LegendCorner::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
        LegendCorner::Hidden => None,
    };
    if let Some(corner) = corner.filter(|_| fig.series.iter().any(|s| !s.label.is_empty())) {
        chart
            .configure_series_labels()
            .position(corner)
            .margin(10)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    let has_data = fig
        .series
        .iter()
        .any(|s| s.points.iter().any(|&p| plottable(fig, p)));
    if !has_data {
        note_no_data(&chart.plotting_area().strip_coord_spec())?;
    }
    Ok(())
}

/// Writes "no data" in the middle of the plotting area.
fn note_no_data(plot: &Area) -> Result<(), String> {
    let (w, h) = plot.dim_in_pixel();
    let centre = Pos::new(HPos::Center, VPos::Center);
    let style = TextStyle::from((FONT, 20).into_font())
        .color(&RGBColor(120, 120, 120))
        .pos(centre);
    plot.draw_text("no data", &style, (w as i32 / 2, h as i32 / 2))
        .map_err(|e| e.to_string())
}

type Chart<'a, 'b, X, Y> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<X, Y>>;

/// Draws one series (clipped to the plotted box) and registers its legend entry.
fn draw_series<'a, 'b: 'a, X, Y>(
    chart: &mut Chart<'a, 'b, X, Y>,
    fig: &Figure,
    series: &Series,
    colour: RGBColor,
    (xr, yr): ((f64, f64), (f64, f64)),
) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let line = colour.stroke_width(LINE_WIDTH);
    let with_line = series.style != SeriesStyle::Markers;
    let with_markers = series.style != SeriesStyle::Line;
    let mut labelled = false;
    if with_line {
        for run in clip_polyline(&series.points, xr, yr, (fig.log_x, fig.log_y)) {
            let anno = chart
                .draw_series(LineSeries::new(run, line))
                .map_err(|e| e.to_string())?;
            if !labelled {
                legend_entry(anno, series, colour);
                labelled = true;
            }
        }
    }
    if with_markers || !labelled {
        let inside = |&&(x, y): &&(f64, f64)| {
            plottable(fig, (x, y)) && (xr.0..=xr.1).contains(&x) && (yr.0..=yr.1).contains(&y)
        };
        let points: Vec<(f64, f64)> = match with_markers {
            true => series.points.iter().filter(inside).copied().collect(),
            false => Vec::new(),
        };
        let circles = points
            .into_iter()
            .map(|p| Circle::new(p, MARKER_RADIUS, colour.filled()));
        let anno = chart.draw_series(circles).map_err(|e| e.to_string())?;
        if !labelled {
            legend_entry(anno, series, colour);
        }
    }
    Ok(())
}

/// Registers the legend entry of a series: a short bar for a line, a dot for markers, both
/// for a line with markers.
fn legend_entry<'a, 'b: 'a>(
    anno: &mut plotters::chart::SeriesAnno<'a, SVGBackend<'b>>,
    series: &Series,
    colour: RGBColor,
) {
    if series.label.is_empty() {
        return;
    }
    let style = series.style;
    anno.label(series.label.as_str()).legend(move |(x, y)| {
        let bar = match style {
            SeriesStyle::Markers => TRANSPARENT.filled(),
            _ => colour.filled(),
        };
        let dot = match style {
            SeriesStyle::Line => TRANSPARENT.filled(),
            _ => colour.filled(),
        };
        EmptyElement::at((x, y))
            + Rectangle::new([(0, -2), (18, 2)], bar)
            + Circle::new((9, 0), MARKER_RADIUS + 1, dot)
    });
}
