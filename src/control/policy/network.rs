//! The policy's network and its file (docs/policy.md#the-policy-file): dense layers, the
//! input normalisation and output bounds, validated when read, evaluated into preallocated
//! buffers.

use serde::{Deserialize, Serialize};

use super::{input_names, FORMAT, INPUTS};
use crate::error::SimulationError;
use crate::simulation::controller::SeatCommand;

/// One dense layer: `outputs × inputs` weights, row-major, and a bias per output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DenseLayer {
    /// Inputs of the layer.
    pub inputs: usize,
    /// Outputs of the layer.
    pub outputs: usize,
    /// Weights W[o][i] at `o · inputs + i`.
    pub weights: Vec<f64>,
    /// Bias per output.
    pub bias: Vec<f64>,
}

/// Where a policy came from.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PolicyProvenance {
    /// The command that trained it.
    pub command: String,
    /// The commit it was trained at.
    pub commit: String,
    /// SHA-256 of the training data (the dataset's CSV files, in order).
    pub data_checksum: String,
    /// Random seed of the initialisation and the batches.
    pub seed: u64,
    /// Examples used for training / validation.
    pub examples: (usize, usize),
    /// Validation loss (mean square of the normalised commands) at the end.
    pub validation_loss: f64,
}

/// A policy file: the network, its input normalisation and output bounds (docs/policy.md,
/// "The policy file"). Hidden layers use tanh; the output layer's two values pass through a
/// logistic sigmoid to u ∈ (0, 1)², mapped to c = c_lo + u₀(c_hi − c_lo), d likewise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// [`FORMAT`].
    pub format: String,
    /// Input names, in order ([`input_names`]).
    pub inputs: Vec<String>,
    /// Per-input mean subtracted before the first layer.
    pub input_mean: Vec<f64>,
    /// Per-input scale the centred input is divided by.
    pub input_scale: Vec<f64>,
    /// The layers, first to last; the last has 2 outputs.
    pub layers: Vec<DenseLayer>,
    /// Stiffness bounds, N/m.
    pub stiffness_bounds: (f64, f64),
    /// Damping bounds, N·s/m.
    pub damping_bounds: (f64, f64),
    /// End-stop protection on top of the network's damping, if any (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_stop_guard: Option<EndStopGuard>,
    /// Where it came from.
    pub provenance: PolicyProvenance,
}

/// End-stop protection, as semi-active seats have it: while the seat travels towards a stop
/// beyond `onset_m` (z·ż > 0, |z| > onset), the damping rises from the network's linearly in
/// |z| to the largest at `stop_m`. Not learned: a rule on top of the network, stated in the
/// policy file so that the file is the whole controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndStopGuard {
    /// Travel where the guard starts, m.
    pub onset_m: f64,
    /// Travel of the end stop, m (the largest damping there and beyond).
    pub stop_m: f64,
}

impl EndStopGuard {
    /// The command `c` with the guard's damping for travel `travel` (m) and relative
    /// velocity `relative_velocity` (m/s); `damping_max` is the largest damping, N·s/m.
    pub fn apply(
        &self,
        c: SeatCommand,
        travel: f64,
        relative_velocity: f64,
        damping_max: f64,
    ) -> SeatCommand {
        if travel * relative_velocity <= 0.0 {
            return c;
        }
        let w = ((travel.abs() - self.onset_m) / (self.stop_m - self.onset_m)).clamp(0.0, 1.0);
        SeatCommand {
            stiffness: c.stiffness,
            damping: c.damping + w * (damping_max - c.damping),
        }
    }
}

impl PolicyFile {
    /// Checks format, names and every layer's shape; the error names the field.
    pub fn validate(&self) -> Result<(), SimulationError> {
        let bad = |field: &str, why: String| {
            SimulationError::Input(format!("policy file: field '{field}': {why}"))
        };
        if self.format != FORMAT {
            return Err(bad(
                "format",
                format!("'{}', expected '{FORMAT}'", self.format),
            ));
        }
        if self.inputs != input_names() {
            return Err(bad(
                "inputs",
                format!("do not match this program's {INPUTS} features"),
            ));
        }
        if self.input_mean.len() != INPUTS || self.input_scale.len() != INPUTS {
            return Err(bad(
                "input_mean / input_scale",
                format!("need {INPUTS} values"),
            ));
        }
        if self
            .input_scale
            .iter()
            .any(|&s| !(s > 0.0 && s.is_finite()))
        {
            return Err(bad("input_scale", "values must be positive".into()));
        }
        let mut width = INPUTS;
        for (i, l) in self.layers.iter().enumerate() {
            if l.inputs != width
                || l.weights.len() != l.inputs * l.outputs
                || l.bias.len() != l.outputs
            {
                return Err(bad(
                    &format!("layers[{i}]"),
                    format!(
                        "shape {}×{} does not chain from {width}",
                        l.outputs, l.inputs
                    ),
                ));
            }
            if l.weights.iter().chain(&l.bias).any(|v| !v.is_finite()) {
                return Err(bad(&format!("layers[{i}]"), "non-finite weight".into()));
            }
            width = l.outputs;
        }
        if self.layers.is_empty() || width != 2 {
            return Err(bad("layers", "the last layer must have 2 outputs".into()));
        }
        for (field, (lo, hi)) in [
            ("stiffness_bounds", self.stiffness_bounds),
            ("damping_bounds", self.damping_bounds),
        ] {
            if !(lo < hi && lo.is_finite() && hi.is_finite()) {
                return Err(bad(field, format!("({lo}, {hi}) is not an interval")));
            }
        }
        if let Some(g) = self.end_stop_guard {
            if !(g.onset_m > 0.0 && g.onset_m < g.stop_m && g.stop_m.is_finite()) {
                return Err(bad(
                    "end_stop_guard",
                    format!(
                        "onset_m {} and stop_m {} need 0 < onset_m < stop_m",
                        g.onset_m, g.stop_m
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Reads and validates a policy file; errors name the file.
    pub fn read(path: &std::path::Path) -> Result<Self, SimulationError> {
        let named = |e: String| SimulationError::Input(format!("{}: {e}", path.display()));
        let text = std::fs::read_to_string(path).map_err(|e| named(e.to_string()))?;
        let file: PolicyFile = serde_json::from_str(&text).map_err(|e| named(e.to_string()))?;
        file.validate().map_err(|e| named(e.to_string()))?;
        Ok(file)
    }

    /// The widest layer (the size of the evaluation buffers).
    fn width(&self) -> usize {
        self.layers
            .iter()
            .map(|l| l.outputs)
            .max()
            .unwrap_or(0)
            .max(INPUTS)
    }
}

/// The network evaluated into preallocated buffers.
#[derive(Clone, Debug)]
pub struct PolicyNetwork {
    file: PolicyFile,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl PolicyNetwork {
    /// The network of a validated file.
    pub fn new(file: PolicyFile) -> Result<Self, SimulationError> {
        file.validate()?;
        let w = file.width();
        Ok(PolicyNetwork {
            file,
            a: vec![0.0; w],
            b: vec![0.0; w],
        })
    }

    /// Its file.
    pub fn file(&self) -> &PolicyFile {
        &self.file
    }

    /// u ∈ (0, 1)² for raw features `x` (allocates nothing).
    pub fn unit_output(&mut self, x: &[f64; INPUTS]) -> [f64; 2] {
        let f = &self.file;
        for (a, ((x, m), s)) in self
            .a
            .iter_mut()
            .zip(x.iter().zip(&f.input_mean).zip(&f.input_scale))
        {
            *a = (x - m) / s;
        }
        let last = f.layers.len() - 1;
        for (k, l) in f.layers.iter().enumerate() {
            let act = |s: f64| if k == last { s } else { s.tanh() };
            let x = &self.a[..l.inputs];
            // Four rows at a time, each summed in input order (as one row alone would be):
            // the four sums do not wait on each other.
            let quads = l.outputs / 4;
            for q in 0..quads {
                let o = 4 * q;
                let rows =
                    [0, 1, 2, 3].map(|r| &l.weights[(o + r) * l.inputs..(o + r + 1) * l.inputs]);
                let mut sums = [0.0; 4];
                for (i, v) in x.iter().enumerate() {
                    for (s, row) in sums.iter_mut().zip(&rows) {
                        *s += row[i] * v;
                    }
                }
                for ((b, bias), s) in self.b[o..o + 4].iter_mut().zip(&l.bias[o..o + 4]).zip(sums) {
                    *b = act(bias + s);
                }
            }
            for o in 4 * quads..l.outputs {
                let row = &l.weights[o * l.inputs..(o + 1) * l.inputs];
                let s: f64 = row.iter().zip(x).map(|(w, v)| w * v).sum();
                self.b[o] = act(l.bias[o] + s);
            }
            std::mem::swap(&mut self.a, &mut self.b);
        }
        [sigmoid(self.a[0]), sigmoid(self.a[1])]
    }

    /// The command for raw features `x`, within the bounds.
    pub fn command(&mut self, x: &[f64; INPUTS]) -> SeatCommand {
        let [u, v] = self.unit_output(x);
        let (c, d) = (self.file.stiffness_bounds, self.file.damping_bounds);
        SeatCommand {
            stiffness: c.0 + u * (c.1 - c.0),
            damping: d.0 + v * (d.1 - d.0),
        }
    }
}

/// The logistic function.
pub fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// (c, d) as the network's unit targets u ∈ [0, 1]² within `file`'s bounds.
pub fn unit_command(c: SeatCommand, stiffness: (f64, f64), damping: (f64, f64)) -> [f64; 2] {
    [
        ((c.stiffness - stiffness.0) / (stiffness.1 - stiffness.0)).clamp(0.0, 1.0),
        ((c.damping - damping.0) / (damping.1 - damping.0)).clamp(0.0, 1.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-hidden-layer network with hand-set weights.
    fn tiny() -> PolicyFile {
        let hidden = 3;
        let mut w1 = vec![0.0; hidden * INPUTS];
        w1[0] = 1.0; // h0 = tanh(speed')
        w1[INPUTS + 1] = 2.0; // h1 = tanh(2 travel')
        PolicyFile {
            format: FORMAT.into(),
            inputs: input_names(),
            input_mean: vec![0.0; INPUTS],
            input_scale: vec![1.0; INPUTS],
            layers: vec![
                DenseLayer {
                    inputs: INPUTS,
                    outputs: hidden,
                    weights: w1,
                    bias: vec![0.0, 0.0, 0.5],
                },
                DenseLayer {
                    inputs: hidden,
                    outputs: 2,
                    weights: vec![1.0, 0.0, 0.0, 0.0, 1.0, 1.0],
                    bias: vec![0.0, -1.0],
                },
            ],
            stiffness_bounds: (10_000.0, 200_000.0),
            damping_bounds: (100.0, 4_000.0),
            end_stop_guard: None,
            provenance: PolicyProvenance::default(),
        }
    }

    #[test]
    fn the_network_matches_a_hand_evaluation_and_stays_in_bounds() {
        let mut net = PolicyNetwork::new(tiny()).unwrap();
        let mut x = [0.0; INPUTS];
        x[0] = 0.3;
        x[1] = -0.2;
        let h = [0.3f64.tanh(), (-0.4f64).tanh(), 0.5f64.tanh()];
        let u = [sigmoid(h[0]), sigmoid(h[1] + h[2] - 1.0)];
        let got = net.unit_output(&x);
        assert!((got[0] - u[0]).abs() < 1e-15 && (got[1] - u[1]).abs() < 1e-15);
        let c = net.command(&x);
        assert!((c.stiffness - (10_000.0 + u[0] * 190_000.0)).abs() < 1e-9);
        x[0] = 1e6;
        let c = net.command(&x);
        assert!(c.stiffness <= 200_000.0 && c.damping >= 100.0);
    }

    #[test]
    fn rows_summed_four_at_a_time_match_a_plain_evaluation() {
        // Hidden widths 6 and 5: a group of four rows and a remainder in each layer.
        let (h1, h2) = (6, 5);
        let w = |n: usize, k: f64| (0..n).map(|i| ((i as f64 + k) * 0.37).sin()).collect();
        let layer = |inputs: usize, outputs: usize, k: f64| DenseLayer {
            inputs,
            outputs,
            weights: w(inputs * outputs, k),
            bias: w(outputs, k + 0.5),
        };
        let f = PolicyFile {
            layers: vec![
                layer(INPUTS, h1, 1.0),
                layer(h1, h2, 2.0),
                layer(h2, 2, 3.0),
            ],
            ..tiny()
        };
        let mut x = [0.0; INPUTS];
        for (i, v) in x.iter_mut().enumerate() {
            *v = (i as f64 * 0.7).cos();
        }
        let mut a: Vec<f64> = x.to_vec();
        for (k, l) in f.layers.iter().enumerate() {
            a = (0..l.outputs)
                .map(|o| {
                    let s = l.bias[o]
                        + (0..l.inputs)
                            .map(|i| l.weights[o * l.inputs + i] * a[i])
                            .sum::<f64>();
                    if k + 1 == f.layers.len() {
                        s
                    } else {
                        s.tanh()
                    }
                })
                .collect();
        }
        let got = PolicyNetwork::new(f).unwrap().unit_output(&x);
        assert_eq!(got, [sigmoid(a[0]), sigmoid(a[1])]);
    }

    #[test]
    fn the_end_stop_guard_raises_the_damping_only_towards_a_near_stop() {
        let g = EndStopGuard {
            onset_m: 0.065,
            stop_m: 0.075,
        };
        let c = SeatCommand {
            stiffness: 3e4,
            damping: 1000.0,
        };
        // 70 mm, moving outward: half way from the network's damping to the largest.
        let out = g.apply(c, -0.070, -0.2, 4000.0);
        assert!((out.damping - 2500.0).abs() < 1e-9, "{}", out.damping);
        assert_eq!(out.stiffness, 3e4);
        assert_eq!(
            g.apply(c, 0.080, 0.1, 4000.0).damping,
            4000.0,
            "beyond the stop"
        );
        assert_eq!(g.apply(c, 0.070, -0.2, 4000.0), c, "moving back");
        assert_eq!(g.apply(c, 0.060, 0.2, 4000.0), c, "before the onset");
        let mut f = tiny();
        f.end_stop_guard = Some(EndStopGuard {
            onset_m: 0.08,
            stop_m: 0.075,
        });
        let e = f.validate().unwrap_err().to_string();
        assert!(e.contains("end_stop_guard"), "{e}");
        // Absent from a file without one, and read back when present.
        f.end_stop_guard = None;
        let text = serde_json::to_string(&f).unwrap();
        assert!(!text.contains("end_stop_guard"));
        f.end_stop_guard = Some(g);
        let back: PolicyFile = serde_json::from_str(&serde_json::to_string(&f).unwrap()).unwrap();
        assert_eq!(back.end_stop_guard, Some(g));
    }

    #[test]
    fn a_bad_file_names_its_field() {
        let mut f = tiny();
        f.layers[1].inputs = 4;
        let e = f.validate().unwrap_err().to_string();
        assert!(e.contains("layers[1]"), "{e}");
        let mut f = tiny();
        f.format = "other".into();
        assert!(f.validate().unwrap_err().to_string().contains("format"));
        let mut f = tiny();
        f.input_scale[3] = 0.0;
        assert!(f
            .validate()
            .unwrap_err()
            .to_string()
            .contains("input_scale"));
    }
}
