//! Commanded platform trajectories from CSV (`t,x,y,z,roll,pitch,yaw`; s, m, rad).

use std::io::Read;
use std::path::Path;

use crate::Pose;

/// Column names, in the order a trajectory file must have them.
pub const COLUMNS: [&str; 7] = ["t", "x", "y", "z", "roll", "pitch", "yaw"];

/// Why a trajectory was refused. `Display` names the source, the line and the column.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The file could not be read.
    #[error("{source_name}: {error}")]
    Io {
        /// File name.
        source_name: String,
        /// Underlying error.
        error: std::io::Error,
    },
    /// Malformed CSV or a bad value.
    #[error("{source_name}: {location}{reason}")]
    Invalid {
        /// File name.
        source_name: String,
        /// `line N, column "c": ` or empty.
        location: String,
        /// What is wrong.
        reason: String,
    },
}

/// One commanded sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Commanded pose.
    pub pose: Pose,
}

/// A time-ordered list of commanded poses; at least one sample, strictly increasing times.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The samples; tick k of a simulation uses sample k.
    pub samples: Vec<Sample>,
}

impl Trajectory {
    /// Reads a trajectory file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, TrajectoryError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|error| TrajectoryError::Io {
            source_name: name.clone(),
            error,
        })?;
        Self::from_csv(file, &name)
    }

    /// Parses CSV text; `source_name` prefixes error messages.
    pub fn from_csv(reader: impl Read, source_name: &str) -> Result<Self, TrajectoryError> {
        let fail = |location: String, reason: String| TrajectoryError::Invalid {
            source_name: source_name.to_owned(),
            location,
            reason,
        };
        let mut csv = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(reader);
        let header = csv
            .headers()
            .map_err(|e| fail(String::new(), e.to_string()))?
            .clone();
        if header.iter().ne(COLUMNS) {
            return Err(fail(
                "line 1: ".into(),
                format!(
                    "header must be `{}`, found `{}`",
                    COLUMNS.join(","),
                    header.iter().collect::<Vec<_>>().join(",")
                ),
            ));
        }
        let mut samples: Vec<Sample> = Vec::new();
        for record in csv.records() {
            let record = record.map_err(|e| fail(String::new(), e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line());
            let mut values = [0.0; 7];
            for (k, column) in COLUMNS.iter().enumerate() {
                let text = record.get(k).unwrap_or("");
                let value: f64 = text.parse().map_err(|_| {
                    fail(
                        format!("line {line}, column \"{column}\": "),
                        format!("not a number: {text:?}"),
                    )
                })?;
                if !value.is_finite() || value.abs() > crate::robot::MAX_MAGNITUDE {
                    return Err(fail(
                        format!("line {line}, column \"{column}\": "),
                        format!(
                            "must be finite and within ±{:e}, got {text}",
                            crate::robot::MAX_MAGNITUDE
                        ),
                    ));
                }
                values[k] = value;
            }
            if let Some(last) = samples.last()
                && values[0] <= last.t
            {
                return Err(fail(
                    format!("line {line}, column \"t\": "),
                    format!("time {} does not increase (previous {})", values[0], last.t),
                ));
            }
            samples.push(Sample {
                t: values[0],
                pose: Pose::from_xyz_rpy(
                    [values[1], values[2], values[3]],
                    [values[4], values[5], values[6]],
                ),
            });
        }
        if samples.is_empty() {
            return Err(fail(String::new(), "no samples after the header".into()));
        }
        Ok(Self { samples })
    }

    /// Mean sampling period (s, to the nanosecond); 0 for a single sample.
    pub fn mean_dt(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(first), Some(last)) if self.samples.len() > 1 => {
                crate::round_to_nano((last.t - first.t) / (self.samples.len() - 1) as f64)
            }
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Trajectory, TrajectoryError> {
        Trajectory::from_csv(text.as_bytes(), "test.csv")
    }

    #[test]
    fn reads_the_thesis_circular_run() {
        let t = parse(include_str!("../../../params/trajectories/circular.csv")).unwrap();
        assert_eq!(t.samples.len(), 200);
        assert_eq!(t.samples[0].t, 0.0);
        assert_eq!(
            t.samples[1].pose.position,
            nalgebra::Vector3::new(3.01, 3.599, 4.0)
        );
        assert_eq!(t.mean_dt(), 0.1);
    }

    #[test]
    fn errors_name_line_and_column() {
        let err = parse("t,x,y,z,roll,pitch,yaw\n0,1,2,3,0,0,0\n0.1,1,abc,3,0,0,0\n").unwrap_err();
        assert_eq!(
            err.to_string(),
            "test.csv: line 3, column \"y\": not a number: \"abc\""
        );
        let err = parse("t,x,y,z,roll,pitch,yaw\n0,1,2,3,0,0,0\n0,1,2,3,0,0,0\n").unwrap_err();
        assert_eq!(
            err.to_string(),
            "test.csv: line 3, column \"t\": time 0 does not increase (previous 0)"
        );
        let err = parse("t,x,y,z\n0,1,2,3\n").unwrap_err();
        assert!(
            err.to_string()
                .starts_with("test.csv: line 1: header must be")
        );
        let err = parse("t,x,y,z,roll,pitch,yaw\n0,1,2,NaN,0,0,0\n").unwrap_err();
        assert!(err.to_string().contains("column \"z\": must be finite"));
        assert!(parse("t,x,y,z,roll,pitch,yaw\n").is_err());
        assert!(parse("t,x,y,z,roll,pitch,yaw\n0,1,2,3,0,0\n").is_err());
    }
}
