//! The road as a discretised surface: a full-width height profile h(x) and the [`Road`] a manoeuvre
//! is given (docs/design.md#4-road-and-contact-point; paper §4); the speed-bump builders are in
//! `super::bump`.
//!
//! The profile is a polyline through samples (x_k, h_k), linearly interpolated and held flat
//! (at the end samples' heights) outside its range. The contact search (`super::contact`)
//! walks the vertices of a vertical section through the surface with
//! [`RoadSurface::visit_section`], which allocates nothing; a 2-D grid h(x, y) can implement
//! the same trait later by reporting the points where the section crosses its cells.

use std::path::Path;

use nalgebra::Vector2;

pub use super::bump::{Bump, BumpShape, SpeedBump};
pub use super::roads::Road;
use crate::error::SimulationError;

/// Default sample spacing of a built profile, m (docs/design.md#4-road-and-contact-point).
pub const DEFAULT_DX: f64 = 0.01;

/// A road surface z = h(x, y) in the world frame (ISO 8855: x forward, y left, z up).
pub trait RoadSurface: Send + Sync {
    /// Road height at the horizontal position (x, y), m.
    fn height(&self, x: f64, y: f64) -> f64;

    /// Walks the vertical section of the surface along the horizontal line
    /// `origin + s·direction` (`direction` a unit vector) for `s` in `[s_min, s_max]`.
    ///
    /// Calls `visit(s, h)` with strictly increasing `s`: first at `s_min`, then at every
    /// interior point where the section's slope changes, last at `s_max` (if `s_max > s_min`).
    /// Between consecutive calls the section is linear in `s`. Must not allocate.
    fn visit_section(
        &self,
        origin: Vector2<f64>,
        direction: Vector2<f64>,
        s_min: f64,
        s_max: f64,
        visit: &mut dyn FnMut(f64, f64),
    );
}

/// A full-width height profile h(x): samples (x_k, h_k) with strictly increasing x_k.
///
/// The grid may be non-uniform (e.g. as read from a file); lookups on a uniform grid (the
/// built bumps') take O(1), others bisect; both allocate nothing and give the same segment.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightProfile {
    xs: Vec<f64>,
    hs: Vec<f64>,
    /// (x_0, 1/Δx) when the samples are uniform to 1e-9 Δx: the sample below x is then
    /// found from ⌊(x − x_0)/Δx⌋ and a check of its neighbours.
    uniform: Option<(f64, f64)>,
    /// x and h of the interior samples where the slope changes (the polyline's true
    /// vertices): the contact search visits only these, so long straight runs (flat road,
    /// ramps) cost nothing.
    kink_xs: Vec<f64>,
    kink_hs: Vec<f64>,
    /// For each sample index j (and j = len), the number of kinks among samples 0..j: with
    /// [`Self::first_above`] it counts the kinks up to any x in O(1) on a uniform grid.
    kinks_before: Vec<usize>,
}

impl HeightProfile {
    /// A profile through the samples; needs at least 2 points, equal lengths, finite values
    /// and strictly increasing x.
    pub fn new(xs: Vec<f64>, hs: Vec<f64>) -> Result<Self, SimulationError> {
        let bad =
            |message: String| Err(SimulationError::Input(format!("height profile: {message}")));
        if xs.len() != hs.len() || xs.len() < 2 {
            return bad(format!(
                "needs at least 2 points and one height per x, got {} x and {} h",
                xs.len(),
                hs.len()
            ));
        }
        for (k, (&x, &h)) in xs.iter().zip(&hs).enumerate() {
            if !x.is_finite() || !h.is_finite() {
                return bad(format!("point {k} (x = {x}, h = {h}) is not finite"));
            }
            if k > 0 && x <= xs[k - 1] {
                return bad(format!(
                    "point {k}: x = {x} does not increase after {}",
                    xs[k - 1]
                ));
            }
        }
        let (kink_xs, kink_hs) = kinks(&xs, &hs);
        let uniform = uniform_grid(&xs);
        let mut kinks_before = Vec::with_capacity(xs.len() + 1);
        let mut count = 0;
        for &x in &xs {
            kinks_before.push(count);
            count += kink_xs.get(count).is_some_and(|&k| k == x) as usize;
        }
        kinks_before.push(count);
        Ok(Self {
            xs,
            hs,
            uniform,
            kink_xs,
            kink_hs,
            kinks_before,
        })
    }

    /// A flat road at height 0 over `[x_start, x_end]` (flat beyond as well).
    pub fn flat(x_start: f64, x_end: f64) -> Result<Self, SimulationError> {
        Self::new(vec![x_start, x_end], vec![0.0, 0.0])
    }

    /// Reads a profile from a CSV file with a header row naming the columns `x` and `h`
    /// (or `x_m` and `h_m`), both in metres; other columns are ignored, `#` starts a comment
    /// line. The samples are used as given (a non-uniform grid is fine).
    ///
    /// Errors name the file and the 1-based line: unreadable file (line 0), missing column
    /// (line 1), unparsable or non-finite value, non-increasing x, fewer than 2 points.
    pub fn from_csv(path: &Path) -> Result<Self, SimulationError> {
        read_csv_profile(path)
    }

    /// Sample positions x_k, m.
    pub fn xs(&self) -> &[f64] {
        &self.xs
    }

    /// Sample heights h_k, m.
    pub fn hs(&self) -> &[f64] {
        &self.hs
    }

    /// Height at `x`, linearly interpolated; the end samples' heights outside the range.
    pub fn height_at(&self, x: f64) -> f64 {
        self.height_below(self.first_above(x), x)
    }
}

impl HeightProfile {
    /// [`Self::height_at`] with k = [`Self::first_above`]`(x)` already known.
    fn height_below(&self, k: usize, x: f64) -> f64 {
        let (xs, hs) = (&self.xs, &self.hs);
        if k == 0 {
            return hs[0];
        }
        if k == xs.len() {
            return hs[k - 1];
        }
        let t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
        hs[k - 1] + t * (hs[k] - hs[k - 1])
    }

    /// The index of the first sample with x_k > x (`xs.len()` if none), as
    /// `xs.partition_point(|&xk| xk <= x)` gives it; O(1) on a uniform grid.
    fn first_above(&self, x: f64) -> usize {
        let xs = &self.xs;
        let Some((x0, inv_dx)) = self.uniform else {
            return xs.partition_point(|&xk| xk <= x);
        };
        let guess = (x - x0) * inv_dx;
        if guess.is_nan() || guess < 0.0 {
            return xs.partition_point(|&xk| xk <= x);
        }
        // ⌊guess⌋ by truncation (guess ≥ 0; `as` saturates): the baseline x86-64 target
        // has no rounding instruction, and `floor` is a library call on this hot path.
        let mut k = (guess as usize).saturating_add(1).min(xs.len());
        while k > 0 && xs[k - 1] > x {
            k -= 1;
        }
        while k < xs.len() && xs[k] <= x {
            k += 1;
        }
        k
    }
}

/// (x_0, 1/Δx) if the samples are equally spaced to 1e-9 Δx.
fn uniform_grid(xs: &[f64]) -> Option<(f64, f64)> {
    let n = xs.len();
    let dx = (xs[n - 1] - xs[0]) / (n - 1) as f64;
    let uniform = xs
        .iter()
        .enumerate()
        .all(|(k, &x)| (x - (xs[0] + k as f64 * dx)).abs() <= 1e-9 * dx);
    uniform.then(|| (xs[0], 1.0 / dx))
}

/// The samples where the slope changes (relative tolerance 1e-12); the profile is flat
/// beyond its end samples, so those count when their segment is not flat.
fn kinks(xs: &[f64], hs: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = xs.len();
    // Slope of segment j (from sample j − 1 to j); 0 for the flat extensions j = 0 and n.
    let slope = |j: usize| {
        if j == 0 || j == n {
            0.0
        } else {
            (hs[j] - hs[j - 1]) / (xs[j] - xs[j - 1])
        }
    };
    (0..n)
        .filter(|&k| {
            let (a, b) = (slope(k), slope(k + 1));
            (a - b).abs() > 1e-12 * (1.0 + a.abs() + b.abs())
        })
        .map(|k| (xs[k], hs[k]))
        .unzip()
}

/// Reads a CSV height profile; see [`HeightProfile::from_csv`].
fn read_csv_profile(path: &Path) -> Result<HeightProfile, SimulationError> {
    let file = path.display().to_string();
    let err = |line: u64, message: String| road_error(&file, line, message);
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_path(path)
        .map_err(|e| err(0, format!("cannot read: {e}")))?;
    let (ix, ih, mut line) = csv_columns(&mut reader, &file)?;
    let (mut xs, mut hs) = (Vec::new(), Vec::new());
    for record in reader.records() {
        let record = record.map_err(|e| err(csv_line(&e), e.to_string()))?;
        line = record.position().map_or(line + 1, |p| p.line());
        let field = |i: usize, name: &str| -> Result<f64, SimulationError> {
            let text = record.get(i).unwrap_or("");
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(v) => Err(err(line, format!("{name} = {v} is not finite"))),
                Err(_) => Err(err(line, format!("{name} = '{text}' is not a number"))),
            }
        };
        let (x, h) = (field(ix, "x")?, field(ih, "h")?);
        if let Some(&prev) = xs.last().filter(|&&prev| x <= prev) {
            return Err(err(
                line,
                format!("x = {x} does not increase (previous x = {prev})"),
            ));
        }
        xs.push(x);
        hs.push(h);
    }
    if xs.len() < 2 {
        let found = xs.len();
        return Err(err(
            line,
            format!("a height profile needs at least 2 points, found {found}"),
        ));
    }
    HeightProfile::new(xs, hs).map_err(|e| err(line, e.to_string()))
}

/// Indices of the x and h columns and the header's line number.
fn csv_columns(
    reader: &mut csv::Reader<std::fs::File>,
    file: &str,
) -> Result<(usize, usize, u64), SimulationError> {
    let header = reader
        .headers()
        .map_err(|e| road_error(file, csv_line(&e), e.to_string()))?;
    let line = header.position().map_or(1, |p| p.line());
    let column = |names: [&str; 2]| {
        header
            .iter()
            .position(|h| names.contains(&h))
            .ok_or_else(|| {
                let found = header.iter().collect::<Vec<_>>().join(",");
                let message = format!(
                    "missing column '{}' (or '{}'); header is '{found}'",
                    names[0], names[1]
                );
                road_error(file, line, message)
            })
    };
    Ok((column(["x", "x_m"])?, column(["h", "h_m"])?, line))
}

/// A road-file error at a 1-based line (0: the file as a whole).
fn road_error(file: &str, line: u64, message: String) -> SimulationError {
    SimulationError::Road {
        file: file.to_string(),
        line: line as usize,
        message,
    }
}

/// Line number of a CSV error, 0 when unknown.
fn csv_line(e: &csv::Error) -> u64 {
    e.position().map_or(0, |p| p.line())
}

impl RoadSurface for HeightProfile {
    fn height(&self, x: f64, _y: f64) -> f64 {
        self.height_at(x)
    }

    fn visit_section(
        &self,
        origin: Vector2<f64>,
        direction: Vector2<f64>,
        s_min: f64,
        s_max: f64,
        visit: &mut dyn FnMut(f64, f64),
    ) {
        let x_of = |s: f64| origin.x + s * direction.x;
        let (xa, xb) = (x_of(s_min), x_of(s_max));
        // Each end's sample index serves both its height and the kink range.
        let (ka, kb) = (self.first_above(xa), self.first_above(xb));
        visit(s_min, self.height_below(ka, xa));
        if s_max <= s_min {
            return;
        }
        let ux = direction.x;
        // Interior vertices: samples strictly between the end points' x, in increasing s.
        if ux.abs() > 1e-12 {
            let (k_lo, hi, k_hi) = if xa < xb { (ka, xb, kb) } else { (kb, xa, ka) };
            // Kinks with x ≤ lo, and with x < hi (a kink at hi itself is excluded).
            let k0 = self.kinks_before[k_lo];
            let at_hi = k_hi > 0 && self.xs[k_hi - 1] == hi;
            let k1 = self.kinks_before[k_hi - at_hi as usize];
            let mut emit = |k: usize| {
                let s = (self.kink_xs[k] - origin.x) / ux;
                if s > s_min && s < s_max {
                    visit(s, self.kink_hs[k]);
                }
            };
            if ux > 0.0 {
                (k0..k1).for_each(&mut emit);
            } else {
                (k0..k1).rev().for_each(&mut emit);
            }
        }
        visit(s_max, self.height_below(kb, xb));
    }
}
