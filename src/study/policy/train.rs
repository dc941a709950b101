//! `study train` (docs/policy.md#training): imitation of the MPC by a small tanh network,
//! trained with candle on the CPU (Adam, mini-batches, mean square of the unit commands),
//! validated on the held-out episodes (roads), the best validation epoch kept.
//!
//! Reproducible: the weights are initialised and the batches shuffled by a seeded ChaCha
//! generator, and candle's CPU kernels are deterministic for a given input, so the same data
//! and seed give the same weights bit for bit (tested).

use std::path::PathBuf;
use std::time::Instant;

use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::data::columns;
use crate::control::policy::{
    input_names, unit_command, DenseLayer, PolicyFile, PolicyProvenance, FORMAT, INPUTS,
};
use crate::simulation::controller::SeatCommand;
use crate::study::error::{Result, StudyError};
use crate::study::io::sha256_hex;

/// Training settings (defaults in brackets).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainSettings {
    /// Hidden layer widths \[64, 64\].
    pub hidden: Vec<usize>,
    /// Epochs \[60\].
    pub epochs: usize,
    /// Mini-batch size \[256\].
    pub batch: usize,
    /// Adam's learning rate \[2e-3\], halved at 50 % and 75 % of the epochs.
    pub learning_rate: f64,
    /// Seed of the initialisation and the batches \[1\].
    pub seed: u64,
    /// Weight of the bump passages: each example's squared error counts 1 + k·x̂², x̂ the
    /// normalised floor acceleration, so the periods where the floor moves weigh more than
    /// the flat road between bumps [0: unweighted].
    pub floor_weight: f64,
    /// Weight of the seat's own peaks: each example's squared error counts a further
    /// k·ŝ², ŝ the normalised seat acceleration, so the periods around the lobes that Ω1
    /// sums weigh more [0: unweighted].
    pub seat_weight: f64,
}

impl Default for TrainSettings {
    fn default() -> Self {
        TrainSettings {
            hidden: vec![64, 64],
            epochs: 60,
            batch: 256,
            learning_rate: 2e-3,
            seed: 1,
            floor_weight: 0.0,
            seat_weight: 0.0,
        }
    }
}

/// The examples of a dataset: features, unit targets and the split.
#[derive(Clone, Debug, Default)]
pub struct Examples {
    /// Features, row-major, [`INPUTS`] per example.
    pub x: Vec<f64>,
    /// Unit targets, 2 per example.
    pub y: Vec<f64>,
    /// Whether each example belongs to a validation episode.
    pub validation: Vec<bool>,
    /// SHA-256 over the files read, in order.
    pub checksum: String,
    /// Files read.
    pub files: Vec<PathBuf>,
}

impl Examples {
    /// Number of examples.
    pub fn len(&self) -> usize {
        self.validation.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.validation.is_empty()
    }
}

/// Reads every `policy-shard-*.csv` of each folder in `dirs` (folders in the given order,
/// files in name order); targets within the bounds.
pub fn read_examples(
    dirs: &[PathBuf],
    stiffness: (f64, f64),
    damping: (f64, f64),
) -> Result<Examples> {
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in dirs {
        let io = |e: std::io::Error| StudyError::Design(format!("{}: {e}", dir.display()));
        let mut here: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("policy-shard-") && n.ends_with(".csv"))
            })
            .collect();
        if here.is_empty() {
            return Err(StudyError::Design(format!(
                "{}: no policy-shard-*.csv (run `study dataset --source mpc` first)",
                dir.display()
            )));
        }
        here.sort();
        files.extend(here);
    }
    let mut out = Examples::default();
    let mut all = Vec::new();
    for f in &files {
        let bytes =
            std::fs::read(f).map_err(|e| StudyError::Design(format!("{}: {e}", f.display())))?;
        all.extend_from_slice(&bytes);
        let mut reader = csv::Reader::from_reader(bytes.as_slice());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| StudyError::Design(format!("{}: {e}", f.display())))?
            .iter()
            .map(String::from)
            .collect();
        if header != columns() {
            return Err(StudyError::Design(format!(
                "{}: the columns are not those of this program's dataset ({} inputs)",
                f.display(),
                INPUTS
            )));
        }
        for (line, rec) in reader.records().enumerate() {
            let rec = rec.map_err(|e| StudyError::Design(format!("{}: {e}", f.display())))?;
            let num = |i: usize| -> Result<f64> {
                rec[i].parse::<f64>().map_err(|_| {
                    StudyError::Design(format!(
                        "{}: row {}: column '{}': '{}' is not a number",
                        f.display(),
                        line + 2,
                        header[i],
                        &rec[i]
                    ))
                })
            };
            out.validation.push(&rec[1] == "1");
            for i in 0..INPUTS {
                out.x.push(num(4 + i)?);
            }
            let c = SeatCommand {
                stiffness: num(4 + INPUTS)?,
                damping: num(5 + INPUTS)?,
            };
            out.y.extend(unit_command(c, stiffness, damping));
        }
    }
    out.checksum = sha256_hex(&all);
    out.files = files;
    Ok(out)
}

/// One training run's curve and result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainOutcome {
    /// (epoch, training loss, validation loss).
    pub curve: Vec<(usize, f64, f64)>,
    /// The epoch whose weights were kept (lowest validation loss).
    pub best_epoch: usize,
    /// The policy.
    pub policy: PolicyFile,
    /// Wall seconds of the training.
    pub wall_seconds: f64,
}

fn candle_err(e: candle_core::Error) -> StudyError {
    StudyError::Design(format!("training: {e}"))
}

/// Trains a policy on `data` with `settings`; `provenance` is completed with the checksum,
/// the seed, the split sizes and the validation loss.
pub fn train(
    data: &Examples,
    settings: &TrainSettings,
    bounds: ((f64, f64), (f64, f64)),
    mut provenance: PolicyProvenance,
) -> Result<TrainOutcome> {
    let wall = Instant::now();
    let train_rows: Vec<usize> = (0..data.len()).filter(|&i| !data.validation[i]).collect();
    let valid_rows: Vec<usize> = (0..data.len()).filter(|&i| data.validation[i]).collect();
    if train_rows.is_empty() || valid_rows.is_empty() {
        return Err(StudyError::Design(format!(
            "training needs examples in both splits (training {}, validation {})",
            train_rows.len(),
            valid_rows.len()
        )));
    }
    // Normalisation from the training split (a feature constant there gets scale 1).
    let mut mean = vec![0.0; INPUTS];
    let mut scale = vec![0.0; INPUTS];
    for &r in &train_rows {
        for (m, x) in mean.iter_mut().zip(&data.x[r * INPUTS..(r + 1) * INPUTS]) {
            *m += x;
        }
    }
    mean.iter_mut().for_each(|m| *m /= train_rows.len() as f64);
    for &r in &train_rows {
        for i in 0..INPUTS {
            scale[i] += (data.x[r * INPUTS + i] - mean[i]).powi(2);
        }
    }
    for s in &mut scale {
        let sd = (*s / train_rows.len() as f64).sqrt();
        *s = if sd > 1e-12 { sd } else { 1.0 };
    }
    let dev = Device::Cpu;
    // The floor and seat accelerations' inputs (the weights of `floor_weight`,
    // `seat_weight`).
    let (floor, seat) = (5, 4);
    let matrix = |rows: &[usize]| -> Result<(Tensor, Tensor, Tensor)> {
        let mut x = Vec::with_capacity(rows.len() * INPUTS);
        let mut y = Vec::with_capacity(rows.len() * 2);
        let mut w = Vec::with_capacity(rows.len());
        for &r in rows {
            for i in 0..INPUTS {
                x.push((data.x[r * INPUTS + i] - mean[i]) / scale[i]);
            }
            y.extend_from_slice(&data.y[2 * r..2 * r + 2]);
            let f = (data.x[r * INPUTS + floor] - mean[floor]) / scale[floor];
            let a = (data.x[r * INPUTS + seat] - mean[seat]) / scale[seat];
            w.push(1.0 + settings.floor_weight * f * f + settings.seat_weight * a * a);
        }
        Ok((
            Tensor::from_vec(x, (rows.len(), INPUTS), &dev).map_err(candle_err)?,
            Tensor::from_vec(y, (rows.len(), 2), &dev).map_err(candle_err)?,
            Tensor::from_vec(w, (rows.len(), 1), &dev).map_err(candle_err)?,
        ))
    };
    let (x_train, y_train, w_train) = matrix(&train_rows)?;
    let (x_valid, y_valid, w_valid) = matrix(&valid_rows)?;
    // Glorot-uniform weights, zero biases, from the seed.
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut widths = vec![INPUTS];
    widths.extend(&settings.hidden);
    widths.push(2);
    let mut vars = Vec::new();
    for w in widths.windows(2) {
        let (n_in, n_out) = (w[0], w[1]);
        let a = (6.0 / (n_in + n_out) as f64).sqrt();
        let weights: Vec<f64> = (0..n_in * n_out).map(|_| rng.gen_range(-a..a)).collect();
        let wt = Tensor::from_vec(weights, (n_out, n_in), &dev).map_err(candle_err)?;
        let bt = Tensor::zeros(n_out, DType::F64, &dev).map_err(candle_err)?;
        vars.push((
            Var::from_tensor(&wt).map_err(candle_err)?,
            Var::from_tensor(&bt).map_err(candle_err)?,
        ));
    }
    let forward = |x: &Tensor, vars: &[(Var, Var)]| -> candle_core::Result<Tensor> {
        let mut h = x.clone();
        for (k, (w, b)) in vars.iter().enumerate() {
            h = h
                .matmul(&w.as_tensor().t()?)?
                .broadcast_add(b.as_tensor())?;
            if k + 1 < vars.len() {
                h = h.tanh()?;
            }
        }
        candle_nn::ops::sigmoid(&h)
    };
    // Σ w·|u − y|² / (2 Σ w): the mean square of the unit commands when unweighted.
    let loss_of =
        |x: &Tensor, y: &Tensor, w: &Tensor, vars: &[(Var, Var)]| -> candle_core::Result<Tensor> {
            let e = (forward(x, vars)? - y)?.sqr()?;
            if settings.floor_weight == 0.0 && settings.seat_weight == 0.0 {
                // As trained before the weight existed (bit for bit).
                return e.mean_all();
            }
            e.broadcast_mul(w)?.sum_all()? / (2.0 * w.sum_all()?.to_scalar::<f64>()?)
        };
    let all_vars: Vec<Var> = vars
        .iter()
        .flat_map(|(w, b)| [w.clone(), b.clone()])
        .collect();
    let mut opt = AdamW::new(
        all_vars,
        ParamsAdamW {
            lr: settings.learning_rate,
            weight_decay: 0.0,
            ..ParamsAdamW::default()
        },
    )
    .map_err(candle_err)?;
    let snapshot = |vars: &[(Var, Var)]| -> Result<Vec<DenseLayer>> {
        vars.iter()
            .map(|(w, b)| {
                let dims = w.as_tensor().dims2().map_err(candle_err)?;
                Ok(DenseLayer {
                    inputs: dims.1,
                    outputs: dims.0,
                    weights: w
                        .as_tensor()
                        .flatten_all()
                        .and_then(|t| t.to_vec1::<f64>())
                        .map_err(candle_err)?,
                    bias: b.as_tensor().to_vec1::<f64>().map_err(candle_err)?,
                })
            })
            .collect()
    };
    let mut order: Vec<u32> = (0..train_rows.len() as u32).collect();
    let mut curve = Vec::new();
    let mut best = (f64::INFINITY, 0, snapshot(&vars)?);
    for epoch in 1..=settings.epochs {
        if epoch == settings.epochs / 2 + 1 || epoch == (3 * settings.epochs) / 4 + 1 {
            opt.set_learning_rate(opt.learning_rate() / 2.0);
        }
        order.shuffle(&mut rng);
        let (mut sum, mut batches) = (0.0, 0);
        for chunk in order.chunks(settings.batch.max(1)) {
            let idx = Tensor::from_slice(chunk, chunk.len(), &dev).map_err(candle_err)?;
            let xb = x_train.index_select(&idx, 0).map_err(candle_err)?;
            let yb = y_train.index_select(&idx, 0).map_err(candle_err)?;
            let wb = w_train.index_select(&idx, 0).map_err(candle_err)?;
            let loss = loss_of(&xb, &yb, &wb, &vars).map_err(candle_err)?;
            opt.backward_step(&loss).map_err(candle_err)?;
            sum += loss.to_scalar::<f64>().map_err(candle_err)?;
            batches += 1;
        }
        let valid = loss_of(&x_valid, &y_valid, &w_valid, &vars)
            .and_then(|l| l.to_scalar::<f64>())
            .map_err(candle_err)?;
        curve.push((epoch, sum / batches as f64, valid));
        if valid < best.0 {
            best = (valid, epoch, snapshot(&vars)?);
        }
    }
    provenance.data_checksum = data.checksum.clone();
    provenance.seed = settings.seed;
    provenance.examples = (train_rows.len(), valid_rows.len());
    provenance.validation_loss = best.0;
    let policy = PolicyFile {
        format: FORMAT.into(),
        inputs: input_names(),
        input_mean: mean,
        input_scale: scale,
        layers: best.2,
        stiffness_bounds: bounds.0,
        damping_bounds: bounds.1,
        end_stop_guard: None,
        end_stop_filter: None,
        provenance,
        members: Vec::new(),
    };
    policy
        .validate()
        .map_err(|e| StudyError::Design(e.to_string()))?;
    Ok(TrainOutcome {
        curve,
        best_epoch: best.1,
        policy,
        wall_seconds: wall.elapsed().as_secs_f64(),
    })
}
