//! Forecasts of the cabin floor's vertical acceleration under the seat over a controller's
//! horizon, from the measurement and the road preview only ([`FirForecast`]: the identified
//! linear truck of [`super::identify`] driven by the remembered and previewed road), or
//! handed the true floor motion ([`RecordedFloor`], the oracle: an upper bound, not causal).

use std::collections::VecDeque;

use super::identify::FloorModel;
use crate::simulation::controller::Measurement;

/// A forecast of the floor acceleration a_f at t + iΔ, i = 0 … out.len() − 1.
pub trait FloorForecast: Send {
    /// Clears the state before a run.
    fn reset(&mut self);
    /// The grid step Δ, s.
    fn step(&self) -> f64;
    /// Fills `out[i]` with the forecast of a_f(m.time + iΔ), m/s². Allocates nothing.
    fn forecast(&mut self, m: &Measurement<'_>, out: &mut [f64]);
}

/// The road heights seen so far on a distance grid of the preview's spacing: the newest
/// reading of each point kept (the preview overwrites as the truck approaches), a ring
/// buffer long enough for the model's memory behind the front axle and the preview ahead.
/// Beside each height, the wheel path there ([`super::identify::wheel_path`] of a wheel of
/// [`Self::wheel`]'s radius, over the grid's points within it), updated with the heights it
/// depends on.
#[derive(Clone, Debug)]
pub struct RoadHistory {
    heights: Vec<f64>,
    paths: Vec<f64>,
    radius: f64,
    /// √(R² − (iΔx)²) − R for i = 0 … ⌊R/Δx⌋ on the latest grid spacing Δx.
    lift: Vec<f64>,
    /// The heights around the ones just written, contiguous and clamped to the written
    /// range: the path update's working copy (its capacity set with `lift`).
    scratch: Vec<f64>,
    spacing: f64,
    /// Distance travelled by the front axle since the start, m.
    distance: f64,
    /// Lowest and highest absolute grid index written (None before the first preview).
    written: Option<(i64, i64)>,
    last_time: Option<f64>,
}

impl RoadHistory {
    /// A history holding at least `capacity` samples (the next power of two, so that a
    /// grid index finds its slot by a mask).
    pub fn new(capacity: usize) -> RoadHistory {
        let capacity = capacity.max(2).next_power_of_two();
        RoadHistory {
            heights: vec![0.0; capacity],
            paths: vec![0.0; capacity],
            radius: 0.0,
            lift: vec![0.0],
            scratch: Vec::with_capacity(capacity + 2),
            spacing: 0.05,
            distance: 0.0,
            written: None,
            last_time: None,
        }
    }

    /// The same history keeping the path of a wheel of `radius` (m) beside the heights.
    pub fn wheel(mut self, radius: f64) -> RoadHistory {
        self.radius = radius.max(0.0);
        self.set_lift();
        self
    }

    fn set_lift(&mut self) {
        let (r, dx) = (self.radius, self.spacing);
        let n = (r / dx + 1e-9).floor() as usize;
        self.lift.clear();
        self.lift
            .extend((0..=n).map(|i| (r * r - (i as f64 * dx).powi(2)).max(0.0).sqrt() - r));
        let need = self.heights.len() + 2 * self.lift.len();
        self.scratch
            .reserve(need.saturating_sub(self.scratch.len()));
    }

    /// Forgets everything.
    pub fn reset(&mut self) {
        self.heights.fill(0.0);
        self.paths.fill(0.0);
        self.distance = 0.0;
        self.written = None;
        self.last_time = None;
    }

    /// Distance travelled by the front axle, m.
    pub fn distance(&self) -> f64 {
        self.distance
    }

    /// Advances the distance to `m.time` at the measured speed and stores the preview,
    /// interpolated onto the distance grid.
    pub fn update(&mut self, m: &Measurement<'_>) {
        self.update_ahead(m, f64::INFINITY);
    }

    /// [`Self::update`] for a reader of the road (heights or wheel path) no farther than
    /// `ahead` (m) beyond the front axle: the preview beyond that and the wheel's reach is
    /// not stored this call. Every value such a reader gets is the same as after
    /// [`Self::update`]: a point is read only after a call that stored it from its newest
    /// preview, and a path is computed from heights all stored by the same call.
    pub fn update_ahead(&mut self, m: &Measurement<'_>, ahead: f64) {
        if let Some(t0) = self.last_time {
            self.distance += m.speed * (m.time - t0).max(0.0);
        }
        self.last_time = Some(m.time);
        let n = m.preview.len();
        if n == 0 || m.preview_spacing <= 0.0 {
            return;
        }
        if self.spacing != m.preview_spacing {
            // Only a first call (or a sensor of another spacing) gets here: allocates once.
            self.spacing = m.preview_spacing;
            self.set_lift();
        }
        let cap = self.heights.len() as i64;
        let start = self.distance / self.spacing;
        let first = start.ceil() as i64;
        // The wheel's reach twice beyond the farthest point read: the paths read are computed
        // from stored heights only, and a path is last computed (when the axle passes it)
        // while every height it depends on is stored.
        let reach = self.lift.len() as i64 - 1;
        let needed = ((self.distance + ahead) / self.spacing).min(i64::MAX as f64 / 4.0);
        let last = ((start + (n - 1) as f64).floor() as i64)
            .min(first + cap - 1)
            .min(needed.floor() as i64 + 2 + 2 * reach);
        let mask = self.heights.len() - 1; // slot of grid index g: g & mask
        for g in first..=last {
            let p = g as f64 - start;
            let i = (p.floor() as usize).min(n.saturating_sub(2));
            let r = p - i as f64;
            let h = if n == 1 {
                m.preview[0]
            } else {
                m.preview[i] + r * (m.preview[i + 1] - m.preview[i])
            };
            self.heights[(g as usize) & mask] = h;
        }
        self.written = Some(match self.written {
            None => (first, last),
            Some((lo, hi)) => (lo.max(last - cap + 1), hi.max(last)),
        });
        // The paths that depend on a height just written: within the wheel's reach of it,
        // each the largest of h(g ± i) + lift_i, the indices clamped to the written range
        // (read from a contiguous copy of the heights g0 − reach … g1 + reach).
        if let Some((lo, hi)) = self.written {
            let (g0, g1) = ((first - reach).max(lo), last.min(hi));
            if g0 > g1 {
                return;
            }
            let base = g0 - reach;
            self.scratch.clear();
            let heights = &self.heights;
            self.scratch
                .extend((base..=g1 + reach).map(|g| heights[(g.clamp(lo, hi) as usize) & mask]));
            // Four points at a time (max is exact: the same numbers in any order), so that
            // their chains of maxima do not wait on each other.
            let (scratch, lift) = (&self.scratch, &self.lift);
            let path_at = |c: usize| {
                let mut path = f64::NEG_INFINITY;
                for (i, lift) in lift.iter().enumerate() {
                    path = path.max(scratch[c - i].max(scratch[c + i]) + lift);
                }
                path
            };
            let mut g = g0;
            while g <= g1 {
                let c = (g - base) as usize;
                let mut four = [f64::NEG_INFINITY; 4];
                let n = if g + 3 <= g1 {
                    for (i, lift) in lift.iter().enumerate() {
                        for (k, p) in four.iter_mut().enumerate() {
                            *p = p.max(scratch[c + k - i].max(scratch[c + k + i]) + lift);
                        }
                    }
                    4
                } else {
                    four[0] = path_at(c);
                    1
                };
                for (k, p) in four[..n].iter().enumerate() {
                    self.paths[((g + k as i64) as usize) & mask] = *p;
                }
                g += n as i64;
            }
        }
    }

    /// Whether `x` (m) is at or before the oldest point stored (or nothing is stored):
    /// there and at every distance before it, the heights and the path read the same.
    pub fn holds_before(&self, x: f64) -> bool {
        self.written
            .is_none_or(|(lo, _)| x / self.spacing <= lo as f64)
    }

    /// The distance (m) below which the wheel path is final while the axle does not back
    /// up: the next calls store heights from the axle on, and a path changes only with
    /// the heights within the wheel's reach of it (−∞ before any preview).
    pub fn settled(&self) -> f64 {
        if self.written.is_none() {
            return f64::NEG_INFINITY;
        }
        let reach = self.lift.len() as f64 - 1.0;
        ((self.distance / self.spacing).ceil() - reach - 1.0) * self.spacing
    }

    /// The ring's slot of grid index `g` (g mod the power-of-two capacity, negative g too).
    fn slot(&self, g: i64) -> usize {
        (g as usize) & (self.heights.len() - 1)
    }

    /// The road height at distance `x` (m from the front axle's start): linear between grid
    /// points, held at the oldest and newest points beyond them; 0 before any preview.
    pub fn height(&self, x: f64) -> f64 {
        self.interpolate(&self.heights, x)
    }

    /// The wheel path at distance `x`, as [`Self::height`] reads the heights (the heights
    /// themselves for radius 0).
    #[inline]
    pub fn path(&self, x: f64) -> f64 {
        self.interpolate(&self.paths, x)
    }

    #[inline(always)]
    fn interpolate(&self, values: &[f64], x: f64) -> f64 {
        let Some((lo, hi)) = self.written else {
            return 0.0;
        };
        let p = (x / self.spacing).clamp(lo as f64, hi as f64);
        let g = (p.floor() as i64).min(hi - 1).max(lo);
        let slot = self.slot(g);
        if hi == lo {
            return values[slot];
        }
        let next = self.slot(g + 1);
        let r = p - g as f64;
        values[slot] + r * (values[next] - values[slot])
    }
}

/// The causal forecast: a_f(t + iΔ) = Σ_j h_j r(t + (i − j)Δ) with the identified taps h_j
/// and r the front tyre's wheel path ([`super::identify::wheel_path`]) over the road
/// (remembered behind, previewed ahead, held beyond the preview, kept by [`RoadHistory`]),
/// plus the present error a_f,measured − a_f,model decaying as e^{−iΔ/τ_c}.
/// The past road is read where the front axle actually was at each past time (the truck
/// slows on a bump: at 10 km/h over the sharp bump its speed ranges over −17 … +8 %), the
/// future at the present speed.
///
/// A forecast may hold a bank of models identified on roads of increasing bump height
/// ([`Self::with_band`]): each call uses the first whose identification height, with 5 %
/// to spare, covers the largest |r| in the call's window (the model's memory behind, the
/// horizon ahead). The truck is not linear in the road: a model identified on the bumps up
/// to 16 cm over-predicts a 10 cm bump's response, one identified up to 10 cm under-predicts
/// a 13 cm bump's (docs/control.md#the-floor-forecast-and-its-error).
#[derive(Clone, Debug)]
pub struct FirForecast {
    /// The models by increasing `max_height`, the first the one [`Self::new`] was given.
    models: Vec<FloorModel>,
    road: RoadHistory,
    correction_time: f64,
    samples: Vec<f64>,
    /// (time, front-axle distance) of the latest calls, oldest first (its capacity fixed
    /// at construction: the oldest entry goes when it is full).
    track: VecDeque<(f64, f64)>,
    /// The past road samples of the last two calls, reused where a call's past grid
    /// t − jΔ falls on an earlier call's (every other call at T_c = Δ/2).
    past: [PastSamples; 2],
    /// Where the next call writes its past samples (0 or 1).
    next_past: usize,
    /// Scratch for a call's past distances (swapped into `past`).
    past_x: Vec<f64>,
    /// Whether [`Self::forecast_at`] reuses `past` ([`Self::reusing_past`]).
    reuse_past: bool,
}

/// One call's past road samples: r(t − jΔ) and the axle's distance there, j = 1 … M − 1.
#[derive(Clone, Debug)]
struct PastSamples {
    /// The call's time, s (NaN: empty).
    time: f64,
    /// The road's settled distance at that call ([`RoadHistory::settled`]), m.
    settled: f64,
    /// `x[j − 1]`: the axle's distance at t − jΔ, m (+∞ where it was extrapolated at the
    /// call's speed, before the oldest recorded call: never reused).
    x: Vec<f64>,
    /// `r[j − 1]` = r(t − jΔ), m.
    r: Vec<f64>,
}

impl PastSamples {
    fn empty(len: usize) -> PastSamples {
        PastSamples {
            time: f64::NAN,
            settled: f64::NEG_INFINITY,
            x: vec![f64::INFINITY; len],
            r: vec![0.0; len],
        }
    }

    /// The whole number of steps `dt` from this call to `time` if `time` is on this
    /// call's grid (within 10⁻⁶ of a step) and later, else 0.
    fn lag(&self, time: f64, dt: f64) -> usize {
        let steps = (time - self.time) / dt;
        let s = steps.round();
        if s >= 1.0 && (steps - s).abs() < 1e-6 {
            s as usize
        } else {
            0
        }
    }
}

impl FirForecast {
    /// A forecast from the identified `model` for horizons up to `max_len` points,
    /// correcting with time constant `correction_time` (s; 0: no correction).
    pub fn new(model: FloorModel, max_len: usize, correction_time: f64) -> FirForecast {
        let taps = model.taps.len();
        let reach =
            model.speed * model.step * (taps + max_len) as f64 + 2.0 * model.wheel_radius + 10.0;
        let capacity = (reach / 0.01).ceil() as usize;
        // Calls at least every Δ/4 cover the model's memory (else the oldest past is read
        // at the present speed, as ahead).
        let track = VecDeque::with_capacity(4 * (taps + 2));
        let past = taps.saturating_sub(1);
        FirForecast {
            past: [PastSamples::empty(past), PastSamples::empty(past)],
            next_past: 0,
            past_x: vec![0.0; past],
            reuse_past: false,
            samples: vec![0.0; taps + max_len],
            road: RoadHistory::new(capacity).wheel(model.wheel_radius),
            models: vec![model],
            correction_time,
            track,
        }
    }

    /// Records the front axle's distance at time `t`. An axle that backs up may change
    /// the wheel path behind it: the kept past samples are forgotten.
    fn record(&mut self, t: f64, distance: f64) {
        if self.track.back().is_some_and(|&(_, x)| distance < x) {
            self.forget_past();
        }
        if self.track.len() == self.track.capacity() {
            self.track.pop_front();
        }
        self.track.push_back((t, distance));
    }

    /// Empties the kept past samples.
    fn forget_past(&mut self) {
        for p in &mut self.past {
            p.time = f64::NAN;
        }
    }

    /// Adds `model`, identified on taller bumps than the models so far, for the roads they
    /// do not cover. Errors when its speed, step, wheel radius or number of taps differ from
    /// the first model's, or its `max_height` is not above the last one's.
    pub fn with_band(mut self, model: FloorModel) -> Result<FirForecast, String> {
        let (first, last) = (&self.models[0], &self.models[self.models.len() - 1]);
        if model.speed != first.speed
            || model.step != first.step
            || model.wheel_radius != first.wheel_radius
            || model.taps.len() != first.taps.len()
        {
            return Err(format!(
                "a floor model for bumps up to {} m differs from the first in speed, step, \
                 wheel radius or taps",
                model.max_height
            ));
        }
        if model.max_height.partial_cmp(&last.max_height) != Some(std::cmp::Ordering::Greater) {
            return Err(format!(
                "floor model bands must grow: {} m after {} m",
                model.max_height, last.max_height
            ));
        }
        self.models.push(model);
        Ok(self)
    }

    /// The first identified model.
    pub fn model(&self) -> &FloorModel {
        &self.models[0]
    }

    /// The most points one forecast fills (the present included; at least the `max_len` it
    /// was built for).
    pub fn horizon_points(&self) -> usize {
        self.samples.len() - self.models[0].taps.len() + 1
    }

    /// The same forecast with [`Self::forecast_at`] reusing the past road samples of an
    /// earlier call where this call's grid t − jΔ meets its grid and the wheel path there
    /// had settled (every other call at T_c = Δ/2; the samples of the axle's last few
    /// decimetres are read anew). About a third less work per call at the policy's points;
    /// the numbers differ from reading every sample anew in the last digits only (the past
    /// times t − jΔ against t' − (j − 1)Δ). Off by default: the learned policy's dataset
    /// reads every sample anew, so that its pipeline reproduces bit for bit
    /// (docs/policy.md#real-time).
    pub fn reusing_past(mut self) -> FirForecast {
        self.reuse_past = true;
        self
    }

    /// The forecast at chosen points only: `out[k]` = a_f(m.time + `points[k]`·Δ), m/s² (the
    /// same numbers as [`FloorForecast::forecast`]'s at those points, up to the rounding of
    /// the correction's weight, and of the past sample times where [`Self::reusing_past`];
    /// a point beyond the horizon the forecast was built for reads its last). For callers
    /// that need a few points of a long horizon (the learned policy's inputs): the cost is
    /// one convolution per point, not per horizon step. [`FloorForecast::forecast`] (the
    /// MPC's) reads every sample anew. Allocates nothing. Panics if `points` and `out`
    /// differ in length.
    pub fn forecast_at(&mut self, m: &Measurement<'_>, points: &[usize], out: &mut [f64]) {
        assert_eq!(points.len(), out.len(), "one output per forecast point");
        let longest = points.iter().copied().max().unwrap_or(0) + 1;
        let n = longest.min(self.horizon_points());
        let model = self.prepare(m, n, self.reuse_past);
        // The present (for the correction) first, then the points: all in groups of four.
        let at = |k: usize| if k == 0 { 0 } else { points[k - 1].min(n - 1) };
        let total = points.len() + 1;
        let mut now = 0.0;
        let mut put = |k: usize, value: f64| {
            if k == 0 {
                now = value;
            } else {
                out[k - 1] = value;
            }
        };
        let quads = total / 4;
        for q in 0..quads {
            let k = 4 * q;
            let sums = self.convolve4(model, [at(k), at(k + 1), at(k + 2), at(k + 3)]);
            for (j, s) in sums.into_iter().enumerate() {
                put(k + j, s);
            }
        }
        for k in 4 * quads..total {
            put(k, self.convolve(model, at(k)));
        }
        let (error, decay) = self.correction(m, now);
        let at = |k: usize| points[k].min(n - 1);
        for (k, o) in out.iter_mut().enumerate() {
            *o += decay.powi(at(k) as i32) * error;
        }
    }

    /// Updates the road and the track with `m` and fills the samples of the road under the
    /// axle for `n` points ahead; returns the index of the model whose band covers them.
    fn prepare(&mut self, m: &Measurement<'_>, n: usize, reuse_past: bool) -> usize {
        let dt = self.models[0].step;
        let m_len = self.models[0].taps.len();
        self.road.update_ahead(m, m.speed.max(0.0) * dt * n as f64);
        self.record(m.time, self.road.distance());
        // samples[q] = r(t + (q − (M − 1))Δ), q = 0 … M + n − 2.
        let x0 = self.road.distance();
        let ds = m.speed * dt;
        for (q, s) in self.samples[m_len - 1..m_len + n - 1]
            .iter_mut()
            .enumerate()
        {
            *s = self.road.path(x0 + q as f64 * ds);
        }
        // The past, newest first: the axle's distance at t − jΔ interpolated between the
        // recorded calls (a cursor walking back through the track); before the oldest call,
        // extrapolated at the present speed. A sample on an earlier call's grid whose wheel
        // path had settled then is that call's (the same track entries, the same path; the
        // time t − jΔ up to rounding).
        let reuse = self
            .past
            .iter()
            .position(|p| p.lag(m.time, dt) > 0)
            .filter(|_| reuse_past);
        let lag = reuse.map_or(0, |k| self.past[k].lag(m.time, dt));
        let len = self.track.len();
        let back = |k: usize| self.track[len - 1 - k];
        let mut cursor = 0; // entries back from the newest
        for j in 1..m_len {
            if let Some(k) = reuse.filter(|_| j > lag) {
                let old = &self.past[k];
                let x = old.x[j - lag - 1];
                if x < old.settled {
                    self.past_x[j - 1] = x;
                    self.samples[m_len - 1 - j] = old.r[j - lag - 1];
                    continue;
                }
            }
            let t = m.time - j as f64 * dt;
            while cursor + 1 < len && back(cursor + 1).0 > t {
                cursor += 1;
            }
            let newer = back(cursor);
            let (x, interpolated) = if cursor + 1 < len {
                let older = back(cursor + 1);
                let span = newer.0 - older.0;
                let x = if span > 0.0 {
                    older.1 + (newer.1 - older.1) * (t - older.0) / span
                } else {
                    newer.1
                };
                (x, true)
            } else {
                (newer.1 - m.speed * (newer.0 - t), false)
            };
            self.past_x[j - 1] = if interpolated { x } else { f64::INFINITY };
            self.samples[m_len - 1 - j] = self.road.path(x);
            if !interpolated && m.speed >= 0.0 && self.road.holds_before(x) {
                // Before the oldest stored point (and farther back for the older samples):
                // the path held there.
                let held = self.samples[m_len - 1 - j];
                self.samples[..m_len - 1 - j].fill(held);
                self.past_x[j..].fill(f64::INFINITY);
                break;
            }
        }
        // This call's samples replace the older of the two kept (only where they are
        // reused: the MPC's forecast and the dataset's keep none).
        if reuse_past {
            let slot = &mut self.past[self.next_past];
            std::mem::swap(&mut slot.x, &mut self.past_x);
            for (j, r) in slot.r.iter_mut().enumerate() {
                *r = self.samples[m_len - 2 - j];
            }
            slot.time = m.time;
            slot.settled = self.road.settled();
            self.next_past = 1 - self.next_past;
        }
        // The largest |r| (max is exact in any order: eight running maxima, so that the
        // chain does not wait on itself).
        let used = &self.samples[..m_len + n - 1];
        let mut eight = [0.0_f64; 8];
        let chunks = used.chunks_exact(8);
        let rest = chunks
            .remainder()
            .iter()
            .fold(0.0_f64, |a, r| a.max(r.abs()));
        for chunk in chunks {
            for (a, r) in eight.iter_mut().zip(chunk) {
                *a = a.max(r.abs());
            }
        }
        let amplitude = eight.iter().fold(rest, |a, &b| a.max(b));
        self.models
            .iter()
            .position(|model| amplitude <= 1.05 * model.max_height)
            .unwrap_or(self.models.len() - 1)
    }

    /// [`Self::convolve`] at four points at once: each point's sum in the same order (the
    /// same numbers), the four interleaved so that they do not wait on each other.
    fn convolve4(&self, model: usize, points: [usize; 4]) -> [f64; 4] {
        let taps = &self.models[model].taps;
        let m_len = taps.len();
        let w = points.map(|i| &self.samples[i..i + m_len]);
        let mut sums = [0.0; 4];
        for (j, h) in taps.iter().enumerate() {
            let k = m_len - 1 - j;
            for (s, w) in sums.iter_mut().zip(&w) {
                *s += h * w[k];
            }
        }
        sums
    }

    /// The uncorrected forecast at point `i` of the prepared samples with model `model`.
    fn convolve(&self, model: usize, i: usize) -> f64 {
        let taps = &self.models[model].taps;
        // r at i − j ↔ samples[i − j + M − 1].
        let window = &self.samples[i..i + taps.len()];
        taps.iter()
            .zip(window.iter().rev())
            .map(|(h, r)| h * r)
            .sum()
    }

    /// The measured error of the uncorrected forecast `now` of the present sample and the
    /// correction's decay per step.
    fn correction(&self, m: &Measurement<'_>, now: f64) -> (f64, f64) {
        let decay = if self.correction_time > 0.0 {
            (-self.models[0].step / self.correction_time).exp()
        } else {
            0.0
        };
        (m.floor_acceleration - now, decay)
    }
}

impl FloorForecast for FirForecast {
    fn reset(&mut self) {
        self.road.reset();
        self.track.clear();
        self.forget_past();
    }

    fn step(&self) -> f64 {
        self.models[0].step
    }

    fn forecast(&mut self, m: &Measurement<'_>, out: &mut [f64]) {
        let n = out.len().min(self.horizon_points());
        let model = self.prepare(m, n, false);
        let quads = n / 4;
        for q in 0..quads {
            let i = 4 * q;
            out[i..i + 4].copy_from_slice(&self.convolve4(model, [i, i + 1, i + 2, i + 3]));
        }
        for (i, o) in out[..n].iter_mut().enumerate().skip(4 * quads) {
            *o = self.convolve(model, i);
        }
        let (error, decay) = self.correction(m, out[0]);
        let mut weight = 1.0;
        for o in out[..n].iter_mut() {
            *o += weight * error;
            weight *= decay;
        }
        let last = out[n - 1];
        out[n..].fill(last);
    }
}

/// The oracle: the true floor acceleration, recorded on a uniform grid from t = 0 (e.g. a
/// full run of the same scenario), read ahead. Not causal: an upper bound for the forecast.
#[derive(Clone, Debug)]
pub struct RecordedFloor {
    /// Step of the record, s.
    pub record_step: f64,
    /// a_f at t = k · record_step, m/s².
    pub values: Vec<f64>,
    /// Step Δ of the forecast, s.
    pub step: f64,
}

impl RecordedFloor {
    /// a_f(t) by linear interpolation, held beyond the record.
    pub fn at(&self, t: f64) -> f64 {
        let n = self.values.len();
        let p = (t / self.record_step).clamp(0.0, (n - 1) as f64);
        let k = (p.floor() as usize).min(n.saturating_sub(2));
        if n < 2 {
            return self.values.first().copied().unwrap_or(0.0);
        }
        let r = p - k as f64;
        self.values[k] + r * (self.values[k + 1] - self.values[k])
    }
}

impl FloorForecast for RecordedFloor {
    fn reset(&mut self) {}

    fn step(&self) -> f64 {
        self.step
    }

    fn forecast(&mut self, m: &Measurement<'_>, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.at(m.time + i as f64 * self.step);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measurement<'a>(t: f64, speed: f64, preview: &'a [f64], af: f64) -> Measurement<'a> {
        Measurement {
            time: t,
            speed,
            travel: 0.0,
            relative_velocity: 0.0,
            seat_velocity: 0.0,
            seat_acceleration: 0.0,
            floor_acceleration: af,
            preview,
            preview_spacing: 0.05,
        }
    }

    /// A ramp road h(x) = 0.1 x read through a moving preview is remembered exactly
    /// behind the axle and seen exactly ahead, and held beyond the preview's range.
    #[test]
    fn road_history_remembers_a_ramp() {
        let mut road = RoadHistory::new(2000);
        let speed = 2.0;
        let mut preview = vec![0.0; 41];
        for k in 0..100 {
            let t = k as f64 * 0.005;
            let x = speed * t;
            for (i, p) in preview.iter_mut().enumerate() {
                *p = 0.1 * (x + i as f64 * 0.05);
            }
            road.update(&measurement(t, speed, &preview, 0.0));
        }
        let x = road.distance();
        for dx in [-0.9, -0.5, 0.0, 0.3, 1.9] {
            assert!((road.height(x + dx) - 0.1 * (x + dx)).abs() < 1e-12, "{dx}");
        }
        // Beyond the preview's 2 m: held at its last value.
        let end = 0.1 * (x + 2.0);
        assert!((road.height(x + 3.0) - end).abs() < 0.1 * 0.05 + 1e-12);
    }

    /// The kept wheel path over a 10 cm step at 1 m, read through a moving preview: on the
    /// grid (behind the axle, at it and ahead) the hand-derived path of a 0.5 m wheel,
    /// h + √(R² − (1 − x)²) − R where that is above the road ahead of the step, h on it.
    #[test]
    fn road_history_keeps_the_wheel_path() {
        let (r, h) = (0.5_f64, 0.1);
        let mut road = RoadHistory::new(2000).wheel(r);
        let mut preview = vec![0.0; 41];
        // 10 m/s: one grid spacing per call, so the preview's samples are grid points.
        for k in 0..20 {
            let t = k as f64 * 0.005;
            let x = 10.0 * t;
            for (i, p) in preview.iter_mut().enumerate() {
                *p = if x + i as f64 * 0.05 >= 1.0 - 1e-9 {
                    h
                } else {
                    0.0
                };
            }
            road.update(&measurement(t, 10.0, &preview, 0.0));
        }
        for g in 10..30 {
            let x = g as f64 * 0.05;
            let want = if x >= 1.0 - 1e-9 {
                h
            } else {
                (h + (r * r - (1.0 - x).powi(2)).max(0.0).sqrt() - r).max(0.0)
            };
            assert!((road.path(x) - want).abs() < 1e-12, "{x}: {}", road.path(x));
        }
    }

    /// A one-tap model a_f = h₀ r(t) forecasts the previewed road scaled by h₀, plus the
    /// measured error decaying with the correction's time constant.
    #[test]
    fn fir_forecast_reads_the_preview_and_decays_the_error() {
        let model = FloorModel {
            speed: 1.0,
            step: 0.01,
            wheel_radius: 0.0,
            max_height: 1.0,
            taps: vec![2.0],
        };
        let mut f = FirForecast::new(model, 10, 0.02);
        let preview: Vec<f64> = (0..21).map(|i| 0.01 * i as f64 * 0.05).collect();
        let mut out = [0.0; 10];
        // Measured floor acceleration 1 where the model says 0 (road height 0 at x = 0).
        f.forecast(&measurement(0.0, 1.0, &preview, 1.0), &mut out);
        for (i, o) in out.iter().enumerate() {
            let road = 0.01 * (i as f64 * 0.01);
            let want = 2.0 * road + (-(i as f64) * 0.01 / 0.02).exp();
            assert!((o - want).abs() < 1e-12, "{i}: {o} vs {want}");
        }
    }

    #[test]
    fn forecast_at_points_matches_the_full_forecast() {
        // Two bands and a memory of several taps, on a sin² bump in the preview; the truck
        // driven for a while so that the past matters too.
        let model = |max_height: f64, gain: f64| FloorModel {
            speed: 2.0,
            step: 0.01,
            wheel_radius: 0.3,
            max_height,
            taps: (0..40).map(|j| gain * (j as f64 * 0.3).sin()).collect(),
        };
        let build = || {
            FirForecast::new(model(0.05, 1.0), 60, 0.03)
                .with_band(model(0.2, 0.7))
                .unwrap()
        };
        let (mut full, mut sparse) = (build(), build());
        let bump = crate::simulation::road::BumpShape::smooth();
        let points = [1, 2, 5, 17, 59, 80];
        // Built for 60 points, it holds 61; the point at 80 reads the 61st.
        let mut out = [0.0; 61];
        let mut at = [0.0; 6];
        let mut preview = vec![0.0; 81];
        for k in 0..120 {
            let t = k as f64 * 0.005;
            for (i, p) in preview.iter_mut().enumerate() {
                *p = bump.height_at(2.0 * t + i as f64 * 0.05 - 1.0);
            }
            let m = measurement(t, 2.0, &preview, 0.3 * (t * 7.0).sin());
            full.forecast(&m, &mut out);
            sparse.forecast_at(&m, &points, &mut at);
            for (o, &p) in at.iter().zip(&points) {
                let want = out[p.min(60)];
                assert!(
                    (o - want).abs() < 1e-12 * (1.0 + want.abs()),
                    "{t} s, {p}: {o} vs {want}"
                );
            }
        }
        assert!(
            out.iter().any(|o| o.abs() > 0.01),
            "the bump reached the forecast"
        );
    }

    /// The kept past samples are reused only where nothing has changed them: a preview
    /// with new noise at every call (the wheel path near the axle moves with it), a truck
    /// slowing from 2 to 1 m/s, calls every Δ/2 (reuse) and then every Δ/4 (none), and
    /// forecasts at chosen points equal to the full forecast, which reads every sample
    /// anew, to rounding.
    #[test]
    fn forecast_at_reuses_only_the_settled_past() {
        let model = FloorModel {
            speed: 2.0,
            step: 0.01,
            wheel_radius: 0.3,
            max_height: 1.0,
            taps: (0..80).map(|j| (j as f64 * 0.2).cos()).collect(),
        };
        let (mut full, mut exact, mut sparse) = (
            FirForecast::new(model.clone(), 30, 0.0),
            FirForecast::new(model.clone(), 30, 0.0),
            FirForecast::new(model, 30, 0.0).reusing_past(),
        );
        let points = [0, 3, 10, 29];
        let (mut out, mut at, mut at_exact) = ([0.0; 30], [0.0; 4], [0.0; 4]);
        let mut reused = false;
        let mut preview = vec![0.0; 61];
        let mut noise = 12345_u64;
        let (mut t, mut x) = (0.0, 0.0);
        for k in 0..400 {
            let period = if k < 300 { 0.005 } else { 0.0025 };
            let speed = 2.0 - k as f64 / 400.0;
            if k > 0 {
                t += period;
                x += speed * period;
            }
            for (i, p) in preview.iter_mut().enumerate() {
                noise = noise.wrapping_mul(6364136223846793005).wrapping_add(1);
                let e = (noise >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                *p = 0.05 * ((x + i as f64 * 0.05) * 3.0).sin() + 0.01 * e;
            }
            let m = measurement(t, speed, &preview, 0.0);
            full.forecast(&m, &mut out);
            sparse.forecast_at(&m, &points, &mut at);
            exact.forecast_at(&m, &points, &mut at_exact);
            for (o, &p) in at.iter().zip(&points) {
                let want = out[p];
                assert!(
                    (o - want).abs() < 1e-12 * (1.0 + want.abs()),
                    "call {k}, point {p}: {o} vs {want}"
                );
            }
            // Reading every sample anew gives other last digits where samples were reused.
            reused |= at != at_exact;
        }
        assert!(reused, "some past samples were reused");
    }

    /// A history that stores the preview only as far as its reader reads gives that reader
    /// the same numbers, to the last digit, as one that stores all of it: a preview with new
    /// noise at every call (the newest reading of a point wins), a wheel of 0.3 m, a truck
    /// slowing from 2 to 1 m/s, read from 3 m behind the axle to 1 m ahead of it.
    #[test]
    fn storing_only_what_is_read_changes_nothing_read() {
        let (mut all, mut ahead) = (
            RoadHistory::new(4000).wheel(0.3),
            RoadHistory::new(4000).wheel(0.3),
        );
        let mut preview = vec![0.0; 81];
        let mut noise = 12345_u64;
        let (mut t, mut x) = (0.0, 0.0);
        for k in 0..400 {
            let speed = 2.0 - k as f64 / 400.0;
            if k > 0 {
                t += 0.005;
                x += speed * 0.005;
            }
            for (i, p) in preview.iter_mut().enumerate() {
                noise = noise.wrapping_mul(6364136223846793005).wrapping_add(1);
                let e = (noise >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                *p = 0.05 * ((x + i as f64 * 0.05) * 3.0).sin() + 0.01 * e;
            }
            let m = measurement(t, speed, &preview, 0.0);
            all.update(&m);
            ahead.update_ahead(&m, 1.0);
            for q in 0..400 {
                let at = all.distance() - 3.0 + q as f64 * 0.01;
                assert_eq!(all.path(at), ahead.path(at), "call {k}, {at} m");
                assert_eq!(all.height(at), ahead.height(at), "call {k}, {at} m");
            }
            assert!(!ahead.holds_before(all.distance()) || k == 0);
        }
    }

    /// The past road is read where the axle was, not at the present speed: a truck braking
    /// from 3 to 1.5 m/s over a ramp h(x) = 0.1 x, a model a_f(t) = r(t − 20Δ), so
    /// out[1] = r(t − 19Δ) = 0.1 x(t − 0.19 s), with x from the speeds of the calls since;
    /// reading it at the present speed (x(t) − 0.19 v(t)) would be 6.7 cm off.
    #[test]
    fn fir_forecast_reads_the_past_where_the_axle_was() {
        let mut taps = vec![0.0; 21];
        taps[20] = 1.0;
        let model = FloorModel {
            speed: 2.0,
            step: 0.01,
            wheel_radius: 0.0,
            max_height: 1.0,
            taps,
        };
        let mut f = FirForecast::new(model, 4, 0.0);
        let mut preview = vec![0.0; 41];
        let mut out = [0.0; 4];
        let (period, mut x) = (0.005, 0.0);
        let speed_at = |t: f64| 3.0 - 1.5 * t / 0.4;
        let mut distances = Vec::new();
        for k in 0..80 {
            let t = k as f64 * period;
            if k > 0 {
                x += speed_at(t) * period; // as RoadHistory advances: the new call's speed
            }
            distances.push(x);
            for (i, p) in preview.iter_mut().enumerate() {
                *p = 0.1 * (x + i as f64 * 0.05);
            }
            f.forecast(&measurement(t, speed_at(t), &preview, 0.0), &mut out);
        }
        // 19Δ = 38 control periods back.
        let want = 0.1 * distances[distances.len() - 1 - 38];
        assert!((out[1] - want).abs() < 1e-12, "{} vs {want}", out[1]);
        let constant_speed = 0.1 * (x - speed_at(79.0 * period) * 0.19);
        assert!(
            (constant_speed - want).abs() > 5e-3,
            "{constant_speed} vs {want}"
        );
    }

    /// A bank of two one-tap models (gain 2 up to 5 cm, gain 3 up to 20 cm) forecasts a
    /// 4 cm step with the first and a 10 cm step with the second; a band that does not grow,
    /// or whose taps differ, is refused.
    #[test]
    fn fir_forecast_picks_the_band_that_covers_the_road() {
        let one_tap = |gain: f64, max_height: f64| FloorModel {
            speed: 1.0,
            step: 0.01,
            wheel_radius: 0.0,
            max_height,
            taps: vec![gain],
        };
        let bank = FirForecast::new(one_tap(2.0, 0.05), 10, 0.0)
            .with_band(one_tap(3.0, 0.20))
            .unwrap();
        for (height, gain) in [(0.04, 2.0), (0.10, 3.0)] {
            let mut f = bank.clone();
            let preview = vec![height; 21];
            let mut out = [0.0; 10];
            f.forecast(&measurement(0.0, 1.0, &preview, 0.0), &mut out);
            // out[0] is the measured floor (the correction); the rest the model's.
            for o in &out[1..] {
                assert!((o - gain * height).abs() < 1e-12, "{height}: {o}");
            }
        }
        assert!(FirForecast::new(one_tap(2.0, 0.05), 10, 0.0)
            .with_band(one_tap(3.0, 0.05))
            .is_err());
        let mut two_taps = one_tap(3.0, 0.2);
        two_taps.taps.push(0.0);
        assert!(FirForecast::new(one_tap(2.0, 0.05), 10, 0.0)
            .with_band(two_taps)
            .is_err());
    }

    #[test]
    fn recorded_floor_interpolates_and_holds() {
        let r = RecordedFloor {
            record_step: 0.1,
            values: vec![0.0, 1.0, 3.0],
            step: 0.05,
        };
        assert!((r.at(0.05) - 0.5).abs() < 1e-12);
        assert!((r.at(0.15) - 2.0).abs() < 1e-12);
        assert_eq!(r.at(5.0), 3.0);
        assert_eq!(r.at(-1.0), 0.0);
    }
}
