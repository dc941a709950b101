//! The policy's network and its file (docs/policy.md#the-policy-file): dense layers, the
//! input normalisation and output bounds, validated when read, evaluated into preallocated
//! buffers.

use serde::{Deserialize, Serialize};

use super::{input_names, EndStopFilter, ENSEMBLE_FORMAT, FORMAT, INPUTS};
use crate::error::SimulationError;
use crate::simulation::controller::SeatCommand;

/// One dense layer: `outputs × inputs` weights, row-major, and a bias per output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DenseLayer {
    /// Inputs of the layer.
    pub inputs: usize,
    /// Outputs of the layer.
    pub outputs: usize,
    /// Weights `W[o][i]` at `o · inputs + i`.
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

/// A further network of an ensemble: its layers (the same input normalisation and output
/// bounds as the file's first network) and where it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyMember {
    /// The layers, first to last; the last has 2 outputs.
    pub layers: Vec<DenseLayer>,
    /// Where it came from (its own seed and validation loss).
    pub provenance: PolicyProvenance,
}

/// A policy file: the network, its input normalisation and output bounds (docs/policy.md,
/// "The policy file"). Hidden layers use tanh; the output layer's two values pass through a
/// logistic sigmoid to u ∈ (0, 1)², mapped to c = c_lo + u₀(c_hi − c_lo), d likewise. With
/// `members`, u is the mean of every network's (the first's and the members').
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// [`FORMAT`], or [`ENSEMBLE_FORMAT`] with `members`.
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
    /// Predictive end-stop protection after the guard, if any (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_stop_filter: Option<EndStopFilter>,
    /// Where it came from (the first network's provenance).
    pub provenance: PolicyProvenance,
    /// Further networks averaged with the first (an ensemble; absent: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub members: Vec<PolicyMember>,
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
        let format = if self.members.is_empty() {
            FORMAT
        } else {
            ENSEMBLE_FORMAT
        };
        if self.format != format {
            return Err(bad(
                "format",
                format!(
                    "'{}', expected '{format}' for a file with {} network(s)",
                    self.format,
                    1 + self.members.len()
                ),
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
        let networks = std::iter::once(("layers".to_string(), &self.layers)).chain(
            self.members
                .iter()
                .enumerate()
                .map(|(k, m)| (format!("members[{k}].layers"), &m.layers)),
        );
        for (field, layers) in networks {
            let mut width = INPUTS;
            for (i, l) in layers.iter().enumerate() {
                if l.inputs != width
                    || l.weights.len() != l.inputs * l.outputs
                    || l.bias.len() != l.outputs
                {
                    return Err(bad(
                        &format!("{field}[{i}]"),
                        format!(
                            "shape {}×{} does not chain from {width}",
                            l.outputs, l.inputs
                        ),
                    ));
                }
                if l.weights.iter().chain(&l.bias).any(|v| !v.is_finite()) {
                    return Err(bad(&format!("{field}[{i}]"), "non-finite weight".into()));
                }
                width = l.outputs;
            }
            if layers.is_empty() || width != 2 {
                return Err(bad(&field, "the last layer must have 2 outputs".into()));
            }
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
        if let Some(f) = self.end_stop_filter {
            f.validate().map_err(|e| bad("end_stop_filter", e))?;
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

    /// The widest layer of any network (the size of the evaluation buffers).
    fn width(&self) -> usize {
        self.networks()
            .flatten()
            .map(|l| l.outputs)
            .max()
            .unwrap_or(0)
            .max(INPUTS)
    }

    /// Every network's layers: the first's, then the members'.
    pub fn networks(&self) -> impl Iterator<Item = &Vec<DenseLayer>> {
        std::iter::once(&self.layers).chain(self.members.iter().map(|m| &m.layers))
    }

    /// The ensemble of `files` (path, file; at least one): the first's network,
    /// normalisation, bounds, guard and provenance, the others' networks as `members`.
    /// Errors, naming the file and the field, where a file's inputs, normalisation, bounds
    /// or guard differ from the first's (the networks must read the same numbers and give
    /// commands in the same bounds), or where a file is itself an ensemble.
    pub fn ensemble(files: &[(std::path::PathBuf, PolicyFile)]) -> Result<Self, SimulationError> {
        let Some(((_, first), rest)) = files.split_first() else {
            return Err(SimulationError::Input(
                "an ensemble needs at least one policy file".into(),
            ));
        };
        let mut out = first.clone();
        for (path, f) in files {
            let differs = |field: &str| {
                SimulationError::Input(format!(
                    "{}: field '{field}' differs from the first policy file's",
                    path.display()
                ))
            };
            if !f.members.is_empty() {
                return Err(SimulationError::Input(format!(
                    "{}: field 'members': already an ensemble",
                    path.display()
                )));
            }
            let same = [
                ("inputs", f.inputs == first.inputs),
                ("input_mean", f.input_mean == first.input_mean),
                ("input_scale", f.input_scale == first.input_scale),
                (
                    "stiffness_bounds",
                    f.stiffness_bounds == first.stiffness_bounds,
                ),
                ("damping_bounds", f.damping_bounds == first.damping_bounds),
                ("end_stop_guard", f.end_stop_guard == first.end_stop_guard),
                (
                    "end_stop_filter",
                    f.end_stop_filter == first.end_stop_filter,
                ),
            ];
            if let Some((field, _)) = same.iter().find(|(_, same)| !same) {
                return Err(differs(field));
            }
        }
        out.members = rest
            .iter()
            .map(|(_, f)| PolicyMember {
                layers: f.layers.clone(),
                provenance: f.provenance.clone(),
            })
            .collect();
        if !out.members.is_empty() {
            out.format = ENSEMBLE_FORMAT.into();
        }
        out.validate()?;
        Ok(out)
    }
}

/// The network evaluated into preallocated buffers.
#[derive(Clone, Debug)]
pub struct PolicyNetwork {
    file: PolicyFile,
    /// Each network's layers (the file's first, then its members), the weights stored
    /// input-major for the evaluation.
    members: Vec<Vec<InputMajor>>,
    x: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

/// A dense layer's weights stored input by input (`w[i · outputs + o]` = W[o][i]), so that
/// one input's products with every output are contiguous; each output is still summed in
/// input order, the same numbers as row by row.
#[derive(Clone, Debug)]
struct InputMajor {
    inputs: usize,
    outputs: usize,
    w: Vec<f64>,
    bias: Vec<f64>,
}

impl InputMajor {
    fn of(l: &DenseLayer) -> InputMajor {
        let mut w = vec![0.0; l.weights.len()];
        for o in 0..l.outputs {
            for i in 0..l.inputs {
                w[i * l.outputs + o] = l.weights[o * l.inputs + i];
            }
        }
        InputMajor {
            inputs: l.inputs,
            outputs: l.outputs,
            w,
            bias: l.bias.clone(),
        }
    }
}

impl PolicyNetwork {
    /// The network of a validated file.
    pub fn new(file: PolicyFile) -> Result<Self, SimulationError> {
        file.validate()?;
        let w = file.width();
        let members = file
            .networks()
            .map(|layers| layers.iter().map(InputMajor::of).collect())
            .collect();
        Ok(PolicyNetwork {
            file,
            members,
            x: vec![0.0; w],
            a: vec![0.0; w],
            b: vec![0.0; w],
        })
    }

    /// Its file.
    pub fn file(&self) -> &PolicyFile {
        &self.file
    }

    /// u ∈ (0, 1)² for raw features `x`, the mean of every network's (allocates nothing).
    pub fn unit_output(&mut self, x: &[f64; INPUTS]) -> [f64; 2] {
        let f = &self.file;
        for (a, ((x, m), s)) in self
            .x
            .iter_mut()
            .zip(x.iter().zip(&f.input_mean).zip(&f.input_scale))
        {
            *a = (x - m) / s;
        }
        let mut u = [0.0; 2];
        for layers in &self.members {
            let v = forward(layers, &self.x, &mut self.a, &mut self.b);
            u[0] += v[0];
            u[1] += v[1];
        }
        let n = self.members.len() as f64;
        [u[0] / n, u[1] / n]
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

/// One network's u ∈ (0, 1)² for the normalised inputs `x`, through the buffers `a`, `b`.
fn forward(layers: &[InputMajor], x: &[f64], a: &mut Vec<f64>, b: &mut Vec<f64>) -> [f64; 2] {
    a[..x.len()].copy_from_slice(x);
    let last = layers.len() - 1;
    for (k, l) in layers.iter().enumerate() {
        let sums = &mut b[..l.outputs];
        sums.fill(0.0);
        for (v, column) in a[..l.inputs].iter().zip(l.w.chunks_exact(l.outputs)) {
            for (s, w) in sums.iter_mut().zip(column) {
                *s += w * v;
            }
        }
        for (s, bias) in sums.iter_mut().zip(&l.bias) {
            *s += bias;
            if k != last {
                *s = s.tanh();
            }
        }
        std::mem::swap(a, b);
    }
    [sigmoid(a[0]), sigmoid(a[1])]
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
            end_stop_filter: None,
            provenance: PolicyProvenance::default(),
            members: Vec::new(),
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
    fn the_input_major_evaluation_matches_a_plain_one_to_the_last_digit() {
        // Hidden widths 6 and 5; each output summed in input order, as row by row.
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
        // The filter likewise: refused with its field named, absent when none, read back.
        let filter = EndStopFilter {
            limit_m: 0.072,
            horizon_s: 0.2,
        };
        f.end_stop_filter = Some(EndStopFilter {
            horizon_s: 3.0,
            ..filter
        });
        let e = f.validate().unwrap_err().to_string();
        assert!(
            e.contains("end_stop_filter") && e.contains("horizon_s"),
            "{e}"
        );
        f.end_stop_filter = None;
        assert!(!serde_json::to_string(&f)
            .unwrap()
            .contains("end_stop_filter"));
        f.end_stop_filter = Some(filter);
        let back: PolicyFile = serde_json::from_str(&serde_json::to_string(&f).unwrap()).unwrap();
        assert_eq!(back.end_stop_filter, Some(filter));
    }

    #[test]
    fn an_ensemble_averages_its_networks_unit_outputs() {
        let one = tiny();
        let mut two = tiny();
        two.layers[0].weights[0] = -0.7;
        two.layers[1].bias = vec![0.4, 0.2];
        two.provenance.seed = 2;
        let path = |s: &str| std::path::PathBuf::from(s);
        let both =
            PolicyFile::ensemble(&[(path("a.json"), one.clone()), (path("b.json"), two.clone())])
                .unwrap();
        assert_eq!(both.format, ENSEMBLE_FORMAT);
        assert_eq!(both.members.len(), 1);
        assert_eq!(both.members[0].provenance.seed, 2);
        let mut x = [0.0; INPUTS];
        x[0] = 0.3;
        x[1] = -0.2;
        let u1 = PolicyNetwork::new(one.clone()).unwrap().unit_output(&x);
        let u2 = PolicyNetwork::new(two).unwrap().unit_output(&x);
        assert_ne!(u1, u2);
        let text = serde_json::to_string(&both).unwrap();
        let back: PolicyFile = serde_json::from_str(&text).unwrap();
        let u = PolicyNetwork::new(back).unwrap().unit_output(&x);
        assert_eq!(u, [(u1[0] + u2[0]) / 2.0, (u1[1] + u2[1]) / 2.0]);
        // An ensemble of one file is that file.
        let alone = PolicyFile::ensemble(&[(path("a.json"), one.clone())]).unwrap();
        assert_eq!(alone, one);
        assert!(!serde_json::to_string(&alone).unwrap().contains("members"));
    }

    #[test]
    fn an_ensemble_refuses_networks_that_read_other_numbers() {
        let path = |s: &str| std::path::PathBuf::from(s);
        let mut other = tiny();
        other.input_mean[3] = 0.5;
        let e = PolicyFile::ensemble(&[(path("a.json"), tiny()), (path("b.json"), other)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.json") && e.contains("input_mean"), "{e}");
        let mut guarded = tiny();
        guarded.end_stop_guard = Some(EndStopGuard {
            onset_m: 0.065,
            stop_m: 0.075,
        });
        let e = PolicyFile::ensemble(&[(path("a.json"), tiny()), (path("g.json"), guarded)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("g.json") && e.contains("end_stop_guard"), "{e}");
        let both =
            PolicyFile::ensemble(&[(path("a.json"), tiny()), (path("b.json"), tiny())]).unwrap();
        let e = PolicyFile::ensemble(&[(path("e.json"), both.clone())])
            .unwrap_err()
            .to_string();
        assert!(e.contains("e.json") && e.contains("members"), "{e}");
        // The format says whether there are members; a member's layers are checked too.
        let mut f = both.clone();
        f.format = FORMAT.into();
        let e = f.validate().unwrap_err().to_string();
        assert!(e.contains("'format'") && e.contains(ENSEMBLE_FORMAT), "{e}");
        let mut f = both;
        f.members[0].layers[1].inputs = 4;
        let e = f.validate().unwrap_err().to_string();
        assert!(e.contains("members[0].layers[1]"), "{e}");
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
