//! The road as a discretised surface: a full-width height profile h(x), the speed-bump
//! builders and the [`Road`] a manoeuvre is given (DESIGN §4; paper §4).
//!
//! The profile is a polyline through samples (x_k, h_k), linearly interpolated and held flat
//! (at the end samples' heights) outside its range. The contact search (`super::contact`)
//! walks the vertices of a vertical section through the surface with
//! [`RoadSurface::visit_section`], which allocates nothing; a 2-D grid h(x, y) can implement
//! the same trait later by reporting the points where the section crosses its cells.

use std::path::Path;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

pub use super::roads::Road;
use crate::error::{SettingsError, SimulationError};

/// Default sample spacing of a built profile, m (DESIGN §4).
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
        let (xs, hs) = (&self.xs, &self.hs);
        let k = self.first_above(x);
        if k == 0 {
            return hs[0];
        }
        if k == xs.len() {
            return hs[k - 1];
        }
        let t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
        hs[k - 1] + t * (hs[k] - hs[k - 1])
    }
}

impl HeightProfile {
    /// The index of the first sample with x_k > x (`xs.len()` if none), as
    /// `xs.partition_point(|&xk| xk <= x)` gives it; O(1) on a uniform grid.
    fn first_above(&self, x: f64) -> usize {
        let xs = &self.xs;
        let Some((x0, inv_dx)) = self.uniform else {
            return xs.partition_point(|&xk| xk <= x);
        };
        let guess = ((x - x0) * inv_dx).floor();
        if guess.is_nan() || guess < 0.0 {
            return xs.partition_point(|&xk| xk <= x);
        }
        let mut k = (guess as usize + 1).min(xs.len());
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
        visit(s_min, self.height_at(x_of(s_min)));
        if s_max <= s_min {
            return;
        }
        let ux = direction.x;
        // Interior vertices: samples strictly between the end points' x, in increasing s.
        if ux.abs() > 1e-12 {
            let (xa, xb) = (x_of(s_min), x_of(s_max));
            let (lo, hi) = if xa < xb { (xa, xb) } else { (xb, xa) };
            // Kinks with x ≤ lo, and with x < hi (a kink at hi itself is excluded).
            let k0 = self.kinks_before[self.first_above(lo)];
            let j1 = self.first_above(hi);
            let at_hi = j1 > 0 && self.xs[j1 - 1] == hi;
            let k1 = self.kinks_before[j1 - at_hi as usize];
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
        visit(s_max, self.height_at(x_of(s_max)));
    }
}

/// Shape of a full-width speed bump, as a function of the distance s from its leading edge.
///
/// Deserialises from e.g. `{ kind = "smooth" }` or
/// `{ kind = "sharp", height = 0.08 }`; omitted fields take the DESIGN §4 defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum BumpShape {
    /// h(s) = height · sin²(π s / length) for 0 ≤ s ≤ length, else 0.
    Smooth {
        /// Peak height, m (default 0.06).
        #[serde(default = "default_smooth_height")]
        height: f64,
        /// Length along x, m (default 0.5).
        #[serde(default = "default_smooth_length")]
        length: f64,
    },
    /// Trapezoid: linear up-ramp, flat top, linear down-ramp.
    Sharp {
        /// Height of the top, m (default 0.10).
        #[serde(default = "default_sharp_height")]
        height: f64,
        /// Length of the up-ramp, m (default 0.10).
        #[serde(default = "default_sharp_ramp")]
        up_ramp: f64,
        /// Length of the flat top, m (default 0.25).
        #[serde(default = "default_sharp_top")]
        top: f64,
        /// Length of the down-ramp, m (default 0.10).
        #[serde(default = "default_sharp_ramp")]
        down_ramp: f64,
    },
}

fn default_smooth_height() -> f64 {
    0.06
}
fn default_smooth_length() -> f64 {
    0.5
}
fn default_sharp_height() -> f64 {
    0.10
}
fn default_sharp_ramp() -> f64 {
    0.10
}
fn default_sharp_top() -> f64 {
    0.25
}

impl BumpShape {
    /// The smooth bump of DESIGN §4 (0.06 m high, 0.5 m long).
    pub fn smooth() -> Self {
        Self::Smooth {
            height: default_smooth_height(),
            length: default_smooth_length(),
        }
    }

    /// The sharp trapezoidal bump of DESIGN §4 (0.10 m; ramps 0.10 m, top 0.25 m).
    pub fn sharp() -> Self {
        Self::Sharp {
            height: default_sharp_height(),
            up_ramp: default_sharp_ramp(),
            top: default_sharp_top(),
            down_ramp: default_sharp_ramp(),
        }
    }

    /// Total length along x, m.
    pub fn length(&self) -> f64 {
        match *self {
            Self::Smooth { length, .. } => length,
            Self::Sharp {
                up_ramp,
                top,
                down_ramp,
                ..
            } => up_ramp + top + down_ramp,
        }
    }

    /// Height at distance `s` from the leading edge (0 outside the bump), m.
    pub fn height_at(&self, s: f64) -> f64 {
        if !(0.0..=self.length()).contains(&s) {
            return 0.0;
        }
        match *self {
            Self::Smooth { height, length } => {
                let v = (std::f64::consts::PI * s / length).sin();
                height * v * v
            }
            Self::Sharp {
                height,
                up_ramp,
                top,
                down_ramp,
            } => {
                if s < up_ramp {
                    height * s / up_ramp
                } else if s <= up_ramp + top {
                    height
                } else {
                    height * (up_ramp + top + down_ramp - s) / down_ramp
                }
            }
        }
    }

    /// Distances from the leading edge where the shape has a kink (trapezoid corners).
    fn corners(&self) -> [f64; 4] {
        match *self {
            Self::Smooth { length, .. } => [0.0, length, length, length],
            Self::Sharp {
                up_ramp,
                top,
                down_ramp,
                ..
            } => [0.0, up_ramp, up_ramp + top, up_ramp + top + down_ramp],
        }
    }

    /// Checks that every dimension is finite, the ramps (smooth: the length) > 0 and the
    /// flat top ≥ 0. A negative height (a dip) is allowed.
    pub fn validate(&self) -> Result<(), SimulationError> {
        let require = |name: &str, value: f64, ok: bool, rule: &str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(SettingsError::new(
                    format!("bump shape.{name}"),
                    value,
                    format!("must be finite{rule}"),
                )
                .into())
            }
        };
        match *self {
            Self::Smooth { height, length } => {
                require("height", height, true, "")?;
                require("length", length, length > 0.0, " and > 0")
            }
            Self::Sharp {
                height,
                up_ramp,
                top,
                down_ramp,
            } => {
                require("height", height, true, "")?;
                require("up_ramp", up_ramp, up_ramp > 0.0, " and > 0")?;
                require("top", top, top >= 0.0, " and >= 0")?;
                require("down_ramp", down_ramp, down_ramp > 0.0, " and > 0")
            }
        }
    }
}

/// A full-width speed bump: a shape placed with its leading edge at `leading_edge`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedBump {
    /// World x of the leading edge, m (default 1.0: DESIGN §4 puts the edge 1.0 m ahead of
    /// the front contact points at t = 0, so this default assumes a road frame whose origin
    /// is there; shift it to the vehicle's placement).
    #[serde(default = "default_leading_edge")]
    pub leading_edge: f64,
    /// The bump's shape (default: the smooth bump).
    #[serde(default = "BumpShape::smooth")]
    pub shape: BumpShape,
}

fn default_leading_edge() -> f64 {
    1.0
}

impl Default for SpeedBump {
    fn default() -> Self {
        Self {
            leading_edge: default_leading_edge(),
            shape: BumpShape::smooth(),
        }
    }
}

impl SpeedBump {
    /// Samples the bump into a profile covering at least `[x_start, x_end]` with spacing `dx`.
    ///
    /// The grid is anchored at the leading edge, x_k = leading_edge + k·dx, so the
    /// trapezoid's corners fall on grid points whenever the ramp and top lengths are
    /// multiples of dx (as the defaults are with dx = 0.01 m) — whatever `leading_edge` is.
    /// Corners that miss the grid are inserted as extra samples, so the sharp bump is
    /// represented exactly in any case (the grid is then non-uniform).
    pub fn profile(
        &self,
        x_start: f64,
        x_end: f64,
        dx: f64,
    ) -> Result<HeightProfile, SimulationError> {
        self.shape.validate()?;
        check_grid(self.leading_edge, x_start, x_end, dx)?;
        let le = self.leading_edge;
        let k0 = ((x_start - le) / dx).floor() as i64;
        let k1 = ((x_end - le) / dx).ceil() as i64;
        let mut ss: Vec<f64> = (k0..=k1).map(|k| k as f64 * dx).collect();
        for c in self.shape.corners() {
            let i = ss.partition_point(|&s| s < c);
            let on_grid = [i.wrapping_sub(1), i]
                .iter()
                .any(|&j| ss.get(j).is_some_and(|&s| (s - c).abs() <= 1e-9 * dx));
            if !on_grid && i > 0 && i < ss.len() {
                ss.insert(i, c);
            }
        }
        let hs = ss.iter().map(|&s| self.shape.height_at(s)).collect();
        HeightProfile::new(ss.iter().map(|&s| le + s).collect(), hs)
    }
}

/// Checks the sampling settings of a built profile.
fn check_grid(leading_edge: f64, x_start: f64, x_end: f64, dx: f64) -> Result<(), SimulationError> {
    let finite = leading_edge.is_finite() && x_start.is_finite() && x_end.is_finite();
    if !finite || x_end <= x_start {
        return Err(SimulationError::Input(format!(
            "speed bump: need finite leading_edge and x_start < x_end, got leading_edge = \
             {leading_edge}, x_start = {x_start}, x_end = {x_end}"
        )));
    }
    if !(dx.is_finite() && dx > 0.0) || (x_end - x_start) / dx > 1e8 {
        return Err(SettingsError::new(
            "speed bump.dx",
            dx,
            "the sample spacing must be > 0 and give at most 1e8 samples",
        )
        .into());
    }
    Ok(())
}
