//! Full-width speed bumps (docs/design.md#4-road-and-contact-point; paper §4): which of the paper's
//! two bumps ([`Bump`]), the smooth sin² and the sharp trapezoid shapes as settings
//! ([`BumpShape`]), and a bump placed on a flat road sampled into a [`HeightProfile`].

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::road::HeightProfile;
use crate::error::{SettingsError, SimulationError};

/// Which of the paper's two speed bumps (docs/design.md#4-road-and-contact-point): the one type
/// that says "which bump", in roads, studies, tables and file names. Written and read as `smooth`
/// or `sharp`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bump {
    /// 0.06 m sin², 0.5 m long ([`BumpShape::smooth`]).
    Smooth,
    /// 0.10 m trapezoid ([`BumpShape::sharp`]).
    Sharp,
}

impl Bump {
    /// Both bumps, smooth first.
    pub const ALL: [Bump; 2] = [Bump::Smooth, Bump::Sharp];

    /// The name in files and tables: `smooth` or `sharp`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Smooth => "smooth",
            Self::Sharp => "sharp",
        }
    }

    /// Its shape.
    pub fn shape(self) -> BumpShape {
        match self {
            Self::Smooth => BumpShape::smooth(),
            Self::Sharp => BumpShape::sharp(),
        }
    }
}

impl FromStr for Bump {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "smooth" => Ok(Self::Smooth),
            "sharp" => Ok(Self::Sharp),
            _ => Err(format!("unknown bump '{s}' (expected smooth or sharp)")),
        }
    }
}

/// Shape of a full-width speed bump, as a function of the distance s from its leading edge.
///
/// Deserialises from e.g. `{ kind = "smooth" }` or `{ kind = "sharp", height = 0.08 }`; omitted
/// fields take the docs/design.md#4-road-and-contact-point defaults.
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
    /// The smooth bump of docs/design.md#4-road-and-contact-point (0.06 m high, 0.5 m long).
    pub fn smooth() -> Self {
        Self::Smooth {
            height: default_smooth_height(),
            length: default_smooth_length(),
        }
    }

    /// The sharp trapezoidal bump of docs/design.md#4-road-and-contact-point (0.10 m; ramps 0.10 m,
    /// top 0.25 m).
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
    /// World x of the leading edge, m (default 1.0: docs/design.md#4-road-and-contact-point puts
    /// the edge 1.0 m ahead of the front contact points at t = 0, so this default assumes a road
    /// frame whose origin is there; shift it to the vehicle's placement).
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
