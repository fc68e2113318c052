//! The BVH text format: a `HIERARCHY` of joints (offsets, channels, End Sites) and a `MOTION`
//! section of frames, one line of channel values per frame.
//!
//! Conventions, as in the format's common readers (three.js, Blender, bvh-python):
//! - Rotation channels are degrees, composed in the order listed: `Zrotation Yrotation Xrotation`
//!   gives `R = Rz·Ry·Rx`, and a vector in the joint's frame maps to its parent's as `R·v + t`.
//! - Position channels, on any joint, replace the offset's coordinate on their axis (a joint with no
//!   position channel is translated by its offset alone).
//! - Any channel order, 0–6 channels per joint, each channel at most once; `End Site` blocks are
//!   leaves whose offset is kept (the tip of the last bone).
//!
//! Every error names the file, the line and the token found, and what was expected there.

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};

/// One degree of freedom of a BVH joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Translation along x (file units).
    Xposition,
    /// Translation along y.
    Yposition,
    /// Translation along z.
    Zposition,
    /// Rotation about x (degrees).
    Xrotation,
    /// Rotation about y (degrees).
    Yrotation,
    /// Rotation about z (degrees).
    Zrotation,
}

impl Channel {
    fn parse(token: &str) -> Option<Channel> {
        Some(match token.to_ascii_lowercase().as_str() {
            "xposition" => Channel::Xposition,
            "yposition" => Channel::Yposition,
            "zposition" => Channel::Zposition,
            "xrotation" => Channel::Xrotation,
            "yrotation" => Channel::Yrotation,
            "zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }

    /// The axis index (0 = x, 1 = y, 2 = z).
    #[must_use]
    pub fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }

    /// Whether it is a rotation channel.
    #[must_use]
    pub fn is_rotation(self) -> bool {
        matches!(self, Channel::Xrotation | Channel::Yrotation | Channel::Zrotation)
    }
}

/// A joint of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhJoint {
    /// Name as written after `ROOT` or `JOINT`.
    pub name: String,
    /// Parent joint (index into [`Bvh::joints`]); `None` for the root.
    pub parent: Option<usize>,
    /// Offset from the parent in the parent's frame (file units).
    pub offset: DVec3,
    /// Channels in the order of the file.
    pub channels: Vec<Channel>,
    /// Index of this joint's first channel in a frame's values.
    pub first_channel: usize,
    /// Offset of the End Site, when the joint has one (file units, this joint's frame).
    pub end_site: Option<DVec3>,
    /// Line of the `ROOT` / `JOINT` keyword (from 1).
    pub line: usize,
}

/// A parsed BVH file.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Where it was read from (for messages).
    pub path: PathBuf,
    /// Joints, parents before children, in file order.
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time_s: f64,
    /// Channel values per frame (`num_channels` each).
    pub frames: Vec<Vec<f64>>,
    /// Total channels per frame.
    pub num_channels: usize,
}

/// What went wrong reading a BVH file.
#[derive(Debug, thiserror::Error)]
pub enum BvhError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A token other than the one the grammar expects.
    #[error("{path}: line {line}: expected {expected}, found {found}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Line (from 1).
        line: usize,
        /// What the grammar wanted.
        expected: String,
        /// The token found (quoted), or "the end of the file".
        found: String,
    },
    /// A well-formed file whose content is unusable (duplicate names, no frames, …).
    #[error("{path}: line {line}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Line (from 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Largest magnitude of any number in a file (offsets in file units, angles in degrees): far
/// beyond any real capture, and small enough that products of positions stay finite.
pub const MAX_MAGNITUDE: f64 = 1e7;

/// Most joints a hierarchy may have.
pub const MAX_JOINTS: usize = 1024;

/// Deepest nesting of joints (real skeletons are under 20 deep); deeper files are refused before
/// the parser recurses further.
pub const MAX_DEPTH: usize = 64;

/// A token as an error shows it: quoted, or "the end of the file".
fn found(token: Option<&str>) -> String {
    token.map_or_else(|| "the end of the file".to_owned(), |t| format!("{t:?}"))
}

struct Tokens<'a> {
    path: &'a Path,
    lines: Vec<(usize, Vec<&'a str>)>,
    line: usize,
    word: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str, path: &'a Path) -> Self {
        let lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.split_whitespace().collect::<Vec<_>>()))
            .filter(|(_, w)| !w.is_empty())
            .collect();
        Tokens {
            path,
            lines,
            line: 0,
            word: 0,
        }
    }

    fn peek(&self) -> Option<&'a str> {
        self.lines.get(self.line).map(|(_, w)| w[self.word])
    }

    fn line_no(&self) -> usize {
        self.lines.get(self.line).or(self.lines.last()).map_or(1, |(n, _)| *n)
    }

    fn next(&mut self) -> Option<&'a str> {
        let t = self.peek()?;
        self.word += 1;
        if self.word == self.lines[self.line].1.len() {
            self.line += 1;
            self.word = 0;
        }
        Some(t)
    }

    /// The rest of the current line as one string (a joint name may hold spaces; runs of
    /// whitespace inside it become one space); `None`, consuming nothing, at the start of a line.
    fn rest_of_line(&mut self) -> Option<String> {
        if self.word == 0 {
            return None;
        }
        let (_, words) = self.lines.get(self.line)?;
        let rest = words[self.word..].join(" ");
        self.line += 1;
        self.word = 0;
        Some(rest)
    }

    fn syntax(&self, expected: &str, token: Option<&str>) -> BvhError {
        BvhError::Syntax {
            path: self.path.to_owned(),
            line: self.line_no(),
            expected: expected.to_owned(),
            found: found(token),
        }
    }

    fn expect(&mut self, keyword: &str) -> Result<(), BvhError> {
        let line = self.line_no();
        match self.next() {
            Some(t) if t.eq_ignore_ascii_case(keyword) => Ok(()),
            other => Err(BvhError::Syntax {
                path: self.path.to_owned(),
                line,
                expected: format!("{keyword:?}"),
                found: found(other),
            }),
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let line = self.line_no();
        let t = self.next();
        match t.map(str::parse::<f64>) {
            Some(Ok(v)) if v.is_finite() && v.abs() <= MAX_MAGNITUDE => Ok(v),
            _ => Err(BvhError::Syntax {
                path: self.path.to_owned(),
                line,
                expected: format!("{what} (a finite number of magnitude at most {MAX_MAGNITUDE:e})"),
                found: found(t),
            }),
        }
    }

    fn vec3(&mut self, what: &str) -> Result<DVec3, BvhError> {
        Ok(DVec3::new(
            self.number(&format!("{what} x"))?,
            self.number(&format!("{what} y"))?,
            self.number(&format!("{what} z"))?,
        ))
    }
}

impl Bvh {
    /// Reads and parses `path`.
    pub fn read(path: &Path) -> Result<Bvh, BvhError> {
        let text = std::fs::read_to_string(path).map_err(|source| BvhError::Io {
            path: path.to_owned(),
            source,
        })?;
        Bvh::parse(&text, path)
    }

    /// Parses BVH text; `path` only names the source in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Bvh, BvhError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text); // a byte-order mark
        let mut t = Tokens::new(text, path);
        t.expect("HIERARCHY")?;
        let mut joints = Vec::new();
        let mut num_channels = 0;
        let root_line = t.line_no();
        t.expect("ROOT")?;
        parse_joint(&mut t, root_line, None, 0, &mut joints, &mut num_channels)?;
        if t.peek().is_some_and(|tok| tok.eq_ignore_ascii_case("ROOT")) {
            return Err(BvhError::Invalid {
                path: path.to_owned(),
                line: t.line_no(),
                message: "a second ROOT: files with several skeletons are not supported".into(),
            });
        }
        t.expect("MOTION")?;
        t.expect("Frames:")?;
        let frames_line = t.line_no();
        let declared = t.number("the frame count")?;
        if declared < 0.0 || declared.fract() != 0.0 {
            return Err(BvhError::Syntax {
                path: path.to_owned(),
                line: frames_line,
                expected: "a whole number of frames".into(),
                found: format!("{declared}"),
            });
        }
        t.expect("Frame")?;
        t.expect("Time:")?;
        let time_line = t.line_no();
        let frame_time_s = t.number("the frame time in seconds")?;
        if !(frame_time_s > 1e-6 && frame_time_s <= 1.0) {
            return Err(BvhError::Invalid {
                path: path.to_owned(),
                line: time_line,
                message: format!("Frame Time: expected seconds per frame in (1e-6, 1], found {frame_time_s}"),
            });
        }
        let mut frames = Vec::new();
        while t.line < t.lines.len() {
            let (line, words) = &t.lines[t.line];
            if t.word != 0 {
                return Err(t.syntax("a new line for the first frame", t.peek()));
            }
            if words.len() != num_channels {
                return Err(BvhError::Invalid {
                    path: path.to_owned(),
                    line: *line,
                    message: format!(
                        "frame {} has {} values, expected {num_channels} (one per channel of the hierarchy)",
                        frames.len(),
                        words.len()
                    ),
                });
            }
            let mut values = Vec::with_capacity(num_channels);
            for w in words {
                match w.parse::<f64>() {
                    Ok(v) if v.is_finite() && v.abs() <= MAX_MAGNITUDE => values.push(v),
                    _ => {
                        return Err(BvhError::Syntax {
                            path: path.to_owned(),
                            line: *line,
                            expected: format!(
                                "frame {}: a finite channel value of magnitude at most {MAX_MAGNITUDE:e}",
                                frames.len()
                            ),
                            found: format!("{w:?}"),
                        });
                    }
                }
            }
            frames.push(values);
            t.line += 1;
        }
        if frames.len() as f64 != declared {
            return Err(BvhError::Invalid {
                path: path.to_owned(),
                line: frames_line,
                message: format!("Frames: {declared} declared, but {} frame lines follow", frames.len()),
            });
        }
        if frames.is_empty() {
            return Err(BvhError::Invalid {
                path: path.to_owned(),
                line: frames_line,
                message: "no frames: a motion needs at least one".into(),
            });
        }
        Ok(Bvh {
            path: path.to_owned(),
            joints,
            frame_time_s,
            frames,
            num_channels,
        })
    }

    /// Index of the joint named `name` (exact match).
    #[must_use]
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Children of joint `j`, in file order.
    pub fn children(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.joints.len()).filter(move |&k| self.joints[k].parent == Some(j))
    }

    /// Channel values of the rest pose: rotations zero, position channels at their joint's offset
    /// (so that the rest pose is the offsets whether or not a joint has position channels).
    #[must_use]
    pub fn rest_values(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.num_channels];
        for j in &self.joints {
            for (k, &c) in j.channels.iter().enumerate() {
                if !c.is_rotation() {
                    v[j.first_channel + k] = j.offset[c.axis()];
                }
            }
        }
        v
    }

    /// Joint `j`'s local transform `(rotation, translation)` in frame `values`: the rotation is the
    /// product of its rotation channels in file order, the translation its offset with position
    /// channels replacing their coordinates.
    #[must_use]
    pub fn local_transform(&self, j: usize, values: &[f64]) -> (DQuat, DVec3) {
        let joint = &self.joints[j];
        let mut rot = DQuat::IDENTITY;
        let mut pos = joint.offset;
        for (k, &c) in joint.channels.iter().enumerate() {
            let v = values[joint.first_channel + k];
            match c {
                Channel::Xrotation => rot *= DQuat::from_rotation_x(v.to_radians()),
                Channel::Yrotation => rot *= DQuat::from_rotation_y(v.to_radians()),
                Channel::Zrotation => rot *= DQuat::from_rotation_z(v.to_radians()),
                Channel::Xposition => pos.x = v,
                Channel::Yposition => pos.y = v,
                Channel::Zposition => pos.z = v,
            }
        }
        (rot.normalize(), pos)
    }

    /// World rotations and positions of every joint for channel values `values` (a frame, or all
    /// zeros for the rest pose), in file units.
    pub fn world_transforms(&self, values: &[f64], rot: &mut Vec<DQuat>, pos: &mut Vec<DVec3>) {
        rot.clear();
        pos.clear();
        for j in 0..self.joints.len() {
            let (r, t) = self.local_transform(j, values);
            match self.joints[j].parent {
                None => {
                    rot.push(r);
                    pos.push(t);
                }
                Some(p) => {
                    let (pr, pp) = (rot[p], pos[p]);
                    rot.push((pr * r).normalize());
                    pos.push(pp + pr * t);
                }
            }
        }
    }
}

/// Parses one joint whose `ROOT` / `JOINT` keyword (on `line`) was just read, `depth` joints below
/// the root.
fn parse_joint(
    t: &mut Tokens<'_>,
    line: usize,
    parent: Option<usize>,
    depth: usize,
    joints: &mut Vec<BvhJoint>,
    num_channels: &mut usize,
) -> Result<(), BvhError> {
    let Some(name) = t.rest_of_line().filter(|n| n != "{") else {
        return Err(BvhError::Syntax {
            path: t.path.to_owned(),
            line,
            expected: "a joint name after ROOT or JOINT, on the same line".into(),
            found: t.peek().map_or_else(
                || "the end of the file".to_owned(),
                |tok| format!("{tok:?} on the next line"),
            ),
        });
    };
    if depth > MAX_DEPTH {
        return Err(BvhError::Invalid {
            path: t.path.to_owned(),
            line,
            message: format!("joints nested more than {MAX_DEPTH} deep"),
        });
    }
    if joints.iter().any(|j: &BvhJoint| j.name == name) {
        return Err(BvhError::Invalid {
            path: t.path.to_owned(),
            line,
            message: format!("a second joint named {name:?}: joint names must be unique"),
        });
    }
    if joints.len() >= MAX_JOINTS {
        return Err(BvhError::Invalid {
            path: t.path.to_owned(),
            line,
            message: format!("more than {MAX_JOINTS} joints"),
        });
    }
    t.expect("{")?;
    t.expect("OFFSET")?;
    let offset = t.vec3("the joint's offset")?;
    t.expect("CHANNELS")?;
    let count_line = t.line_no();
    let count = t.number("the channel count (0 to 6)")?;
    if !(0.0..=6.0).contains(&count) || count.fract() != 0.0 {
        return Err(BvhError::Syntax {
            path: t.path.to_owned(),
            line: count_line,
            expected: "a channel count from 0 to 6".into(),
            found: format!("{count}"),
        });
    }
    let mut channels = Vec::with_capacity(count as usize);
    for _ in 0..count as usize {
        let tok = t.next();
        let c = tok.and_then(Channel::parse).ok_or_else(|| BvhError::Syntax {
            path: t.path.to_owned(),
            line: count_line,
            expected: "a channel (Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)".into(),
            found: found(tok),
        })?;
        if channels.contains(&c) {
            return Err(BvhError::Invalid {
                path: t.path.to_owned(),
                line: count_line,
                message: format!("joint {name:?} lists the channel {c:?} twice"),
            });
        }
        channels.push(c);
    }
    let index = joints.len();
    joints.push(BvhJoint {
        name,
        parent,
        offset,
        first_channel: *num_channels,
        channels,
        end_site: None,
        line,
    });
    *num_channels += count as usize;
    loop {
        let line = t.line_no();
        match t.next() {
            Some("}") => return Ok(()),
            Some(k) if k.eq_ignore_ascii_case("JOINT") => {
                parse_joint(t, line, Some(index), depth + 1, joints, num_channels)?;
            }
            Some(k) if k.eq_ignore_ascii_case("End") => {
                t.expect("Site")?;
                t.expect("{")?;
                t.expect("OFFSET")?;
                let tip = t.vec3("the End Site's offset")?;
                t.expect("}")?;
                if joints[index].end_site.is_some() {
                    return Err(BvhError::Invalid {
                        path: t.path.to_owned(),
                        line,
                        message: format!("joint {:?} has two End Sites", joints[index].name),
                    });
                }
                joints[index].end_site = Some(tip);
            }
            other => {
                return Err(BvhError::Syntax {
                    path: t.path.to_owned(),
                    line,
                    expected: "\"JOINT\", \"End Site\" or \"}\"".into(),
                    found: found(other),
                });
            }
        }
    }
}
