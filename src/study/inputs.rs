//! Command inputs shared by the CLI and the studies (docs/design.md#10-outputs): the vehicle
//! (built-in or a file) and lists of numbers, with errors that name the file, the option and the
//! value. The road is [`crate::simulation::road::Road`] from the command line on.

use std::path::Path;

use super::error::{Result, StudyError};
use crate::error::ModelError;
use crate::model::spec::VehicleSpec;
use crate::model::{Model, DEFAULT_VEHICLE_NAME, DEFAULT_VEHICLE_TOML};

/// Loads the vehicle file, or the built-in fire truck when `path` is `None`.
pub fn load_vehicle(path: Option<&Path>) -> Result<Model> {
    match path {
        None => Ok(Model::default_vehicle()),
        Some(p) => Ok(Model::from_file(p)?),
    }
}

/// [`load_vehicle`] with the drive's set speed replaced by `speed_kmh` (finite, > 0; the
/// error names `--speed` and the value, or the file whose vehicle has no drive).
pub fn load_vehicle_at_speed(path: Option<&Path>, speed_kmh: f64) -> Result<Model> {
    if !(speed_kmh.is_finite() && speed_kmh > 0.0) {
        let refused = format!("--speed = {speed_kmh}: must be a finite speed > 0 km/h");
        return Err(StudyError::Input(refused));
    }
    let (text, file) = match path {
        None => (
            DEFAULT_VEHICLE_TOML.to_string(),
            DEFAULT_VEHICLE_NAME.to_string(),
        ),
        Some(p) => {
            let file = p.display().to_string();
            let text = std::fs::read_to_string(p).map_err(|source| ModelError::Io {
                file: file.clone(),
                source,
            })?;
            (text, file)
        }
    };
    let mut spec: VehicleSpec = toml::from_str(&text).map_err(|e| ModelError::Parse {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let drive = spec
        .drive
        .as_mut()
        .ok_or_else(|| StudyError::Input(format!("--speed: the vehicle of {file} has no drive")))?;
    drive.speed_kmh = speed_kmh;
    Ok(Model::from_spec(&spec, &file)?)
}

/// Parses a comma-separated list of numbers for option `option`, naming the bad token.
pub fn parse_vector(option: &str, text: &str) -> Result<Vec<f64>> {
    parse_tokens(option, text, None)
}

/// Parses one comma-separated number per name in `names` (e.g. the coordinates q); errors
/// name the option, the count expected, and the bad token with its name.
pub fn parse_named_vector(option: &str, text: &str, names: &[String]) -> Result<Vec<f64>> {
    parse_tokens(option, text, Some(names))
}

fn parse_tokens(option: &str, text: &str, names: Option<&[String]>) -> Result<Vec<f64>> {
    let tokens: Vec<&str> = text.split(',').map(str::trim).collect();
    if let Some(names) = names.filter(|n| n.len() != tokens.len()) {
        return Err(StudyError::Input(format!(
            "{option}: expected {} comma-separated values ({}), got {}",
            names.len(),
            names.join(","),
            tokens.len()
        )));
    }
    tokens
        .iter()
        .enumerate()
        .map(|(i, t)| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => match names {
                Some(names) => Err(StudyError::Input(format!(
                    "{option}: value {} ('{}') is '{t}', not a finite number \
                     (expected {} comma-separated numbers)",
                    i + 1,
                    names[i],
                    names.len()
                ))),
                None => Err(StudyError::Input(format!(
                    "{option}: value {} '{t}' is not a finite number",
                    i + 1
                ))),
            },
        })
        .collect()
}

/// Reads a seat schedule from a CSV file with a header row naming the columns `time` (s),
/// `damping` (N·s/m) and `stiffness` (N/m), in any order (other columns are ignored): the
/// nodes of piecewise-linear c(t), d(t), held before the first and after the last.
///
/// Errors name the file, the 1-based row (the header is row 1), the field and the value: a
/// missing column, a value that is not a finite number (negative for damping or stiffness),
/// times that do not increase, no rows.
pub fn read_schedule_csv(path: &Path) -> Result<crate::simulation::seat::SeatSchedule> {
    let file = path.display().to_string();
    let bad = |message: String| StudyError::Input(format!("{file}: {message}"));
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(|e| bad(format!("cannot read: {e}")))?;
    let headers = reader
        .headers()
        .map_err(|e| bad(format!("row 1: {e}")))?
        .clone();
    let column = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            let found: Vec<&str> = headers.iter().collect();
            bad(format!(
                "row 1: no column '{name}' (expected time, damping, stiffness; found {})",
                found.join(", ")
            ))
        })
    };
    let fields = [column("time")?, column("damping")?, column("stiffness")?];
    let (mut times, mut damping, mut stiffness) = (Vec::new(), Vec::new(), Vec::new());
    for (k, record) in reader.records().enumerate() {
        let row = k + 2;
        let record = record.map_err(|e| bad(format!("row {row}: {e}")))?;
        let mut values = [0.0; 3];
        for (v, (&i, name)) in
            values
                .iter_mut()
                .zip(fields.iter().zip(["time", "damping", "stiffness"]))
        {
            let text = record.get(i).unwrap_or("");
            *v = match text.parse::<f64>() {
                Ok(x) if x.is_finite() && (name == "time" || x >= 0.0) => x,
                _ => {
                    let rule = match name {
                        "time" => "a finite number of seconds",
                        _ => "a finite number ≥ 0",
                    };
                    return Err(bad(format!("row {row}: {name} = '{text}' is not {rule}")));
                }
            };
        }
        if let Some(&last) = times.last() {
            if values[0] <= last {
                let v = values[0];
                return Err(bad(format!(
                    "row {row}: time = {v} does not increase after {last}"
                )));
            }
        }
        times.push(values[0]);
        damping.push(values[1]);
        stiffness.push(values[2]);
    }
    if times.is_empty() {
        return Err(bad("no rows after the header".into()));
    }
    crate::simulation::seat::SeatSchedule::from_nodes(times, stiffness, damping).map_err(bad)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule_file(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("schedule.csv");
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    #[test]
    fn a_schedule_csv_gives_its_nodes_in_any_column_order() {
        let (_dir, path) =
            schedule_file("stiffness,time,damping\n90000,0,1500\n# comment\n30000,1.5,500\n");
        let s = read_schedule_csv(&path).unwrap();
        assert_eq!(s.node_times(), [0.0, 1.5]);
        // Linear between the rows, held outside.
        assert_eq!(s.stiffness(0.75), 60000.0);
        assert_eq!(s.damping(0.75), 1000.0);
        assert_eq!((s.stiffness(9.0), s.damping(-1.0)), (30000.0, 1500.0));
    }

    #[test]
    fn bad_schedules_name_the_file_row_field_and_value() {
        let cases = [
            ("time,damping\n0,1\n", "row 1: no column 'stiffness'"),
            ("time,damping,stiffness\n0,1,x\n", "row 2: stiffness = 'x'"),
            ("time,damping,stiffness\n0,-1,5\n", "row 2: damping = '-1'"),
            (
                "time,damping,stiffness\n0,1,5\n0,1,5\n",
                "row 3: time = 0 does not increase",
            ),
            ("time,damping,stiffness\n", "no rows"),
        ];
        for (text, expected) in cases {
            let (_dir, path) = schedule_file(text);
            let e = read_schedule_csv(&path).unwrap_err().to_string();
            assert!(e.contains(expected) && e.contains("schedule.csv"), "{e}");
        }
    }

    #[test]
    fn a_speed_is_set_on_the_drive_and_a_bad_one_refused() {
        let model = load_vehicle_at_speed(None, 30.0).unwrap();
        let speed = model.drive.as_ref().map(|d| d.speed).unwrap();
        assert!((speed - 30.0 / 3.6).abs() < 1e-12);
        let e = load_vehicle_at_speed(None, -1.0).unwrap_err().to_string();
        assert!(e.contains("--speed = -1"), "{e}");
    }
}
