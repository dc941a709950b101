//! SVG figures from plain series (knows nothing of vehicles), rendered by plotters without a
//! display (docs/design.md#10-outputs).
//!
//! A [`Figure`] holds labelled [`Series`] of (x, y) points; [`write_svg`] draws one figure and
//! [`write_svg_grid`] several side by side. Series get distinct colours from a fixed
//! 10-colour palette (repeating after 10), a legend box lists every labelled series, axes are
//! described by the figure's labels, ranges are automatic (5 % margins) unless given, and
//! non-finite points (and values ≤ 0 on a log axis) are skipped. A figure without plottable points
//! is drawn as an empty but valid plot with a "no data" note, so that a study never fails at
//! its last step. Files are written atomically: to a temporary file in the target's folder,
//! then renamed over it.

mod axes;
mod draw;
pub mod profiles;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use thiserror::Error;

/// Pixel size of a single figure.
pub const FIGURE_SIZE: (u32, u32) = (800, 560);

/// Pixel size of one panel of a grid.
pub const PANEL_SIZE: (u32, u32) = (640, 480);

/// How a series is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A polyline through the points.
    #[default]
    Line,
    /// A filled circle at each point.
    Markers,
    /// A polyline with a circle at each point.
    LineWithMarkers,
}

/// One labelled curve or point set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend text (an empty label leaves the series out of the legend).
    pub label: String,
    /// The (x, y) points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Line, markers or both.
    pub style: SeriesStyle,
    /// Palette entry to draw with; `None` takes the series' own index (so several series
    /// can share one colour, e.g. every start of one optimiser).
    pub colour: Option<usize>,
}

impl Series {
    /// A series from a label, points and style.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: SeriesStyle) -> Self {
        Self {
            label: label.into(),
            points,
            style,
            colour: None,
        }
    }

    /// The same series drawn in palette entry `index`.
    pub fn with_colour(mut self, index: usize) -> Self {
        self.colour = Some(index);
        self
    }
}

/// One plot: title, axis descriptions, series and optional fixed ranges.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Figure {
    /// Title above the plot.
    pub title: String,
    /// Description of the x axis: quantity and unit, e.g. `time t [s]`.
    pub x_label: String,
    /// Description of the y axis: quantity and unit.
    pub y_label: String,
    /// The series, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Fixed x range (min, max); automatic when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (min, max); automatic when `None`.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic x axis (points with x ≤ 0 are skipped).
    pub log_x: bool,
    /// Logarithmic y axis (points with y ≤ 0 are skipped).
    pub log_y: bool,
    /// The corner of the legend (default upper right; gap curves, which fall from the upper
    /// left, take the lower left, data profiles, which rise to the upper right, the upper
    /// left).
    pub legend: LegendCorner,
}

/// Where a figure's legend goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegendCorner {
    /// Upper right (the default).
    #[default]
    UpperRight,
    /// Upper left.
    UpperLeft,
    /// Lower left.
    LowerLeft,
    /// No legend (a grid of panels that share one legend drawn in another panel).
    Hidden,
}

impl Figure {
    /// An empty figure with a title and axis descriptions.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }

    /// Adds a series (builder style).
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Fixes the y range to the data (and 0) with 5 % margins plus room for the legend on its
    /// side (above for an upper corner, below for the lower left, none when hidden):
    /// `share_per_entry` of the span per series, for figures whose every corner holds data.
    /// A y range already fixed (e.g. one clipping outliers) is taken as the data's. The span
    /// is taken at least `min_span` (a guard for flat data).
    pub fn leave_room_for_legend(&mut self, share_per_entry: f64, min_span: f64) {
        let (lo, hi) = self.y_range.unwrap_or_else(|| {
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .fold((0.0_f64, 0.0_f64), |(lo, hi), y| (lo.min(y), hi.max(y)))
        });
        let span = (hi - lo).max(min_span);
        let room = share_per_entry * span * self.series.len() as f64;
        let (below, above) = match self.legend {
            LegendCorner::UpperRight | LegendCorner::UpperLeft => (0.0, room),
            LegendCorner::LowerLeft => (room, 0.0),
            LegendCorner::Hidden => (0.0, 0.0),
        };
        self.y_range = Some((lo - 0.05 * span - below, hi + 0.05 * span + above));
    }
}

/// A figure that could not be drawn or written.
#[derive(Debug, Error)]
pub enum FigureError {
    /// The file (or its temporary twin, or its folder) could not be written.
    #[error("{path}: cannot write figure")]
    Io {
        /// The target path.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The figure's settings are unusable (e.g. a reversed or non-finite fixed range).
    #[error("{path}: figure '{title}': {message}")]
    Invalid {
        /// The target path.
        path: PathBuf,
        /// The figure's title.
        title: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// plotters failed while drawing.
    #[error("{path}: drawing failed: {message}")]
    Draw {
        /// The target path.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
}

/// Draws `fig` as an SVG file at `path` (folders are created; the file is replaced atomically).
pub fn write_svg(fig: &Figure, path: &Path) -> Result<(), FigureError> {
    let svg = render_svg(fig, path)?;
    write_atomically(path, &svg)
}

/// Draws `figs` as panels of one SVG file, `columns` per row (rows as needed), e.g. three
/// panels side by side with `columns = 3`.
pub fn write_svg_grid(figs: &[Figure], columns: usize, path: &Path) -> Result<(), FigureError> {
    let svg = render_svg_grid(figs, columns, path)?;
    write_atomically(path, &svg)
}

/// The SVG text of one figure (`path` only names the target in errors).
pub fn render_svg(fig: &Figure, path: &Path) -> Result<String, FigureError> {
    draw::validate(fig, path)?;
    draw::render(&[fig], 1, FIGURE_SIZE, path)
}

/// The SVG text of a grid of figures (`path` only names the target in errors).
pub fn render_svg_grid(
    figs: &[Figure],
    columns: usize,
    path: &Path,
) -> Result<String, FigureError> {
    if figs.is_empty() || columns == 0 {
        return Err(FigureError::Invalid {
            path: path.to_path_buf(),
            title: String::new(),
            message: format!(
                "a grid needs at least one figure and one column, got {} figures and {columns} columns",
                figs.len()
            ),
        });
    }
    for fig in figs {
        draw::validate(fig, path)?;
    }
    let refs: Vec<&Figure> = figs.iter().collect();
    draw::render(&refs, columns.min(figs.len()), PANEL_SIZE, path)
}

/// Makes temporary names unique within the process (parallel writers).
static TMP_COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Writes `text` to a temporary file beside `path`, then renames it over `path`.
fn write_atomically(path: &Path, text: &str) -> Result<(), FigureError> {
    let io = |source| FigureError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path.file_name().ok_or_else(|| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names no file",
        ))
    })?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    let unique = TMP_COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    tmp_name.push(format!(".tmp-{}-{unique}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    std::fs::write(&tmp, text).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}
