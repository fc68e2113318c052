//! Parser for DeepMimic's motion files (`data/motions/humanoid3d_*.txt`).
//!
//! The file is JSON: `{"Loop": "wrap" | "none", "Frames": [[dt, root pos 3, root quat 4 (w first),
//! joint blocks …], …]}` with the optional keys `VelFilterCutoff` (Hz) and `RightJoints` /
//! `LeftJoints` (used only by DeepMimic's mirror mode, ignored here). Every error names the file and,
//! where it applies, the frame and column (both counted from 0; column 0 is the frame duration) and
//! what that column holds.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::skeleton::{JointKind, Skeleton};

/// The shortest frame a clip may have (s), every frame but the last: 0.1 ms, 10 kHz, well beyond
/// any capture rate (DeepMimic's clips: 33 ms; BVH import writes at most 1000 Hz). Shorter frames
/// would put millions of frames in each second of the clip, and time would hardly move.
pub const MIN_FRAME_DURATION_S: f64 = 1e-4;

/// The largest magnitude of a pose value (root position in m, rotations' components, joint angles
/// in rad) a clip may hold: 10 km, as BVH import's bound on the hips.
pub const MAX_POSE_VALUE: f64 = 1e4;

/// How a clip continues past its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopMode {
    /// Cyclic: time wraps and the root advances by the cycle offset each cycle.
    Wrap,
    /// One-shot: time is clamped to the clip.
    None,
}

/// A clip file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ClipFileError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid JSON.
    #[error("{path}: not valid JSON: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parse error (with line and column in the text).
        source: serde_json::Error,
    },
    /// A top-level key is missing, unknown, or of the wrong type.
    #[error("{path}: key {key:?}: {message}")]
    Key {
        /// The file.
        path: PathBuf,
        /// The key.
        key: String,
        /// What was expected.
        message: String,
    },
    /// `Loop` is not a mode mimic knows.
    #[error("{path}: key \"Loop\": unknown loop mode {found:?} (expected \"wrap\" or \"none\")")]
    UnknownLoopMode {
        /// The file.
        path: PathBuf,
        /// The value found.
        found: String,
    },
    /// Too few frames to make a clip.
    #[error("{path}: {found} frame(s); a clip needs at least 2")]
    TooFewFrames {
        /// The file.
        path: PathBuf,
        /// How many there were.
        found: usize,
    },
    /// A frame is not an array of the expected width.
    #[error(
        "{path}: frame {frame}: expected an array of {expected} numbers (duration + {pose} pose values), found {found}"
    )]
    FrameWidth {
        /// The file.
        path: PathBuf,
        /// Frame index.
        frame: usize,
        /// Expected width.
        expected: usize,
        /// Pose width.
        pose: usize,
        /// What was found.
        found: String,
    },
    /// A value that is not a finite number.
    #[error("{path}: frame {frame}, column {column} ({meaning}): expected a finite number, found {found}")]
    NotFinite {
        /// The file.
        path: PathBuf,
        /// Frame index.
        frame: usize,
        /// Column index (0 = duration).
        column: usize,
        /// What the column holds.
        meaning: String,
        /// What was found.
        found: String,
    },
    /// A pose value beyond [`MAX_POSE_VALUE`] in magnitude: no motion puts its root 10 km away or
    /// turns a joint by 10,000 rad, and such values overflow the velocities and the physics.
    #[error(
        "{path}: frame {frame}, column {column} ({meaning}): expected a number within ±{MAX_POSE_VALUE} (metres for the root position, radians for angles), found {found:e}"
    )]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// Frame index.
        frame: usize,
        /// Column index (1 = root position x).
        column: usize,
        /// What the column holds.
        meaning: String,
        /// The value.
        found: f64,
    },
    /// A frame duration below [`MIN_FRAME_DURATION_S`] (every frame but the last must move time
    /// forward by at least that), or a negative last one.
    #[error(
        "{path}: frame {frame}, column 0 (frame duration): expected a duration of at least {MIN_FRAME_DURATION_S} s (frames of 10 kHz), found {found}"
    )]
    Duration {
        /// The file.
        path: PathBuf,
        /// Frame index.
        frame: usize,
        /// The value.
        found: f64,
    },
    /// A frame duration that cannot be represented at the clip's time so far: adding it leaves the
    /// time unchanged (below f64 resolution there) or overflows it.
    #[error(
        "{path}: frame {frame}, column 0 (frame duration): {found} s added to the clip's time of {time_s} s {what}; expected a duration that moves the time forward by a representable amount"
    )]
    FrameTime {
        /// The file.
        path: PathBuf,
        /// Frame index.
        frame: usize,
        /// The duration.
        found: f64,
        /// The cumulative time before the frame (s).
        time_s: f64,
        /// What went wrong.
        what: &'static str,
    },
    /// A quaternion whose four numbers are all (nearly) zero, or so large that its norm overflows.
    #[error("{path}: frame {frame}, columns {column}..{} ({meaning}): quaternion has norm {norm}, cannot be normalised", column + 3)]
    ZeroQuaternion {
        /// The file.
        path: PathBuf,
        /// Frame index.
        frame: usize,
        /// First column of the quaternion.
        column: usize,
        /// Whose quaternion.
        meaning: String,
        /// Its norm.
        norm: f64,
    },
}

/// A clip file as read: validated raw numbers, before interpolation tables are built.
#[derive(Clone, Debug)]
pub struct ClipFile {
    /// Where it came from.
    pub path: PathBuf,
    /// `Loop`.
    pub loop_mode: LoopMode,
    /// `VelFilterCutoff` (Hz), if the file gives one.
    pub vel_filter_cutoff_hz: Option<f64>,
    /// The frames as written: `[duration, pose…]`, quaternions **not** normalised.
    pub frames: Vec<Vec<f64>>,
}

/// What column `c` of a frame holds, for error messages (`"right_knee angle"`).
#[must_use]
pub fn column_meaning(skeleton: &Skeleton, column: usize) -> String {
    if column == 0 {
        return "frame duration".into();
    }
    let mut o = 1;
    for j in &skeleton.joints {
        let w = j.kind.pose_width();
        if column < o + w {
            let k = column - o;
            return match j.kind {
                JointKind::Root if k < 3 => format!("root position {}", ["x", "y", "z"][k]),
                JointKind::Root => format!("root rotation {}", ["w", "x", "y", "z"][k - 3]),
                JointKind::Spherical => format!("{} rotation {}", j.name, ["w", "x", "y", "z"][k]),
                JointKind::Revolute => format!("{} angle", j.name),
                JointKind::Fixed => unreachable!("fixed joints have no columns"),
            };
        }
        o += w;
    }
    "beyond the pose".into()
}

/// First columns (in frame numbering) of every quaternion in a frame, with whose it is.
#[must_use]
pub fn quaternion_columns(skeleton: &Skeleton) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut o = 1;
    for j in &skeleton.joints {
        match j.kind {
            JointKind::Root => out.push((o + 3, "root rotation".to_owned())),
            JointKind::Spherical => out.push((o, format!("{} rotation", j.name))),
            _ => {}
        }
        o += j.kind.pose_width();
    }
    out
}

impl ClipFile {
    /// The clip as DeepMimic's JSON text (`Loop`, optional `VelFilterCutoff`, `Frames` one per line),
    /// which [`ClipFile::parse`] reads back to the same numbers.
    #[must_use]
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::from("{\n");
        let mode = match self.loop_mode {
            LoopMode::Wrap => "wrap",
            LoopMode::None => "none",
        };
        let _ = writeln!(s, "\"Loop\": \"{mode}\",");
        if let Some(hz) = self.vel_filter_cutoff_hz {
            let _ = writeln!(s, "\"VelFilterCutoff\": {hz},");
        }
        s.push_str("\"Frames\":\n[\n");
        for (i, frame) in self.frames.iter().enumerate() {
            let cells: Vec<String> = frame.iter().map(|v| format!("{v}")).collect();
            let _ = writeln!(
                s,
                "  [{}]{}",
                cells.join(", "),
                if i + 1 < self.frames.len() { "," } else { "" }
            );
        }
        s.push_str("]\n}\n");
        s
    }

    /// Reads and validates a clip file for `skeleton`.
    pub fn read(path: &Path, skeleton: &Skeleton) -> Result<Self, ClipFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ClipFileError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path, skeleton)
    }

    /// Parses clip JSON; `path` is only used in errors.
    pub fn parse(text: &str, path: &Path, skeleton: &Skeleton) -> Result<Self, ClipFileError> {
        let p = || path.to_owned();
        let root: Value = serde_json::from_str(text).map_err(|source| ClipFileError::Json { path: p(), source })?;
        let Value::Object(map) = root else {
            return Err(ClipFileError::Key {
                path: p(),
                key: String::new(),
                message: "expected a JSON object at the top level".into(),
            });
        };
        for key in map.keys() {
            if !["Loop", "Frames", "VelFilterCutoff", "RightJoints", "LeftJoints"].contains(&key.as_str()) {
                return Err(ClipFileError::Key {
                    path: p(),
                    key: key.clone(),
                    message: "unknown key (expected Loop, Frames, VelFilterCutoff, RightJoints, LeftJoints)".into(),
                });
            }
        }
        let loop_mode = match map.get("Loop") {
            Some(Value::String(s)) if s == "wrap" => LoopMode::Wrap,
            Some(Value::String(s)) if s == "none" => LoopMode::None,
            Some(Value::String(s)) => {
                return Err(ClipFileError::UnknownLoopMode {
                    path: p(),
                    found: s.clone(),
                });
            }
            Some(other) => {
                return Err(ClipFileError::UnknownLoopMode {
                    path: p(),
                    found: other.to_string(),
                });
            }
            None => {
                return Err(ClipFileError::Key {
                    path: p(),
                    key: "Loop".into(),
                    message: "missing (expected \"wrap\" or \"none\")".into(),
                });
            }
        };
        let vel_filter_cutoff_hz = match map.get("VelFilterCutoff") {
            None => None,
            Some(v) => match v.as_f64() {
                Some(hz) if hz.is_finite() && hz > 0.0 => Some(hz),
                _ => {
                    return Err(ClipFileError::Key {
                        path: p(),
                        key: "VelFilterCutoff".into(),
                        message: format!("expected a positive number of Hz, found {v}"),
                    });
                }
            },
        };
        let frames_json = match map.get("Frames") {
            Some(Value::Array(a)) => a,
            Some(other) => {
                return Err(ClipFileError::Key {
                    path: p(),
                    key: "Frames".into(),
                    message: format!("expected an array of frames, found {}", kind_of(other)),
                });
            }
            None => {
                return Err(ClipFileError::Key {
                    path: p(),
                    key: "Frames".into(),
                    message: "missing".into(),
                });
            }
        };
        if frames_json.len() < 2 {
            return Err(ClipFileError::TooFewFrames {
                path: p(),
                found: frames_json.len(),
            });
        }
        let pose = skeleton.pose_width();
        let width = pose + 1;
        let mut frames = Vec::with_capacity(frames_json.len());
        let mut time_s = 0.0_f64;
        for (f, frame) in frames_json.iter().enumerate() {
            let found = match frame {
                Value::Array(a) if a.len() == width => None,
                Value::Array(a) => Some(format!("{} numbers", a.len())),
                other => Some(kind_of(other).to_owned()),
            };
            if let Some(found) = found {
                return Err(ClipFileError::FrameWidth {
                    path: p(),
                    frame: f,
                    expected: width,
                    pose,
                    found,
                });
            }
            let values = frame.as_array().expect("checked above");
            let mut row = Vec::with_capacity(width);
            for (c, v) in values.iter().enumerate() {
                match v.as_f64() {
                    Some(x) if x.is_finite() && c > 0 && x.abs() > MAX_POSE_VALUE => {
                        return Err(ClipFileError::OutOfRange {
                            path: p(),
                            frame: f,
                            column: c,
                            meaning: column_meaning(skeleton, c),
                            found: x,
                        });
                    }
                    Some(x) if x.is_finite() => row.push(x),
                    _ => {
                        return Err(ClipFileError::NotFinite {
                            path: p(),
                            frame: f,
                            column: c,
                            meaning: column_meaning(skeleton, c),
                            found: v.to_string(),
                        });
                    }
                }
            }
            if f + 1 < frames_json.len() && row[0] < MIN_FRAME_DURATION_S {
                return Err(ClipFileError::Duration {
                    path: p(),
                    frame: f,
                    found: row[0],
                });
            }
            if row[0] < 0.0 {
                return Err(ClipFileError::Duration {
                    path: p(),
                    frame: f,
                    found: row[0],
                });
            }
            if f + 1 < frames_json.len() {
                let next_s = time_s + row[0];
                let what = if !next_s.is_finite() {
                    Some("overflows")
                } else if next_s <= time_s {
                    Some("leaves it unchanged (below f64 resolution)")
                } else {
                    None
                };
                if let Some(what) = what {
                    return Err(ClipFileError::FrameTime {
                        path: p(),
                        frame: f,
                        found: row[0],
                        time_s,
                        what,
                    });
                }
                time_s = next_s;
            }
            for (c, meaning) in quaternion_columns(skeleton) {
                let norm = row[c..c + 4].iter().map(|x| x * x).sum::<f64>().sqrt();
                if !(norm >= 1e-6 && norm.is_finite()) {
                    return Err(ClipFileError::ZeroQuaternion {
                        path: p(),
                        frame: f,
                        column: c,
                        meaning,
                        norm,
                    });
                }
            }
            frames.push(row);
        }
        Ok(ClipFile {
            path: path.to_owned(),
            loop_mode,
            vel_filter_cutoff_hz,
            frames,
        })
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}
