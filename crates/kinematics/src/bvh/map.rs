//! Which source joint drives which humanoid3d joint.
//!
//! A [`JointMap`] names, for each of humanoid3d's 13 moving joints, the source joint whose **world
//! rotation** it takes (so the rotations of unmapped joints between two mapped ones, such as
//! `LowerBack·Spine·Spine1` under `chest`, are folded in), plus three *tips* that only give bone
//! directions: the toes (the foot's forward direction) and the top of the head.
//!
//! [`JointMap::detect`] tries the built-in naming families, case-insensitively and after dropping a
//! namespace prefix (`mixamorig:Hips` → `Hips`): CMU / cgspeed and SFU (`Hips`, `Spine1`,
//! `LeftUpLeg`, `LeftLeg`, `LeftFoot`, `LeftArm`, `LeftForeArm`, `LeftHand`), Mixamo (`Spine2`),
//! and the 19-joint family (`Chest`, `LeftHip`, `LeftKnee`, `LeftAnkle`, `LeftShoulder`,
//! `LeftElbow`, `LeftWrist`). Anything else takes a TOML map file ([`JointMap::from_toml`]):
//!
//! ```toml
//! root = "pelvis"
//! chest = "spine_03"
//! neck = "head"
//! right_hip = "thigh_r"
//! # … every joint of JointMap::TARGETS; the tips are optional:
//! right_toe = "ball_r"
//! ```

use std::collections::BTreeMap;

use super::parse::Bvh;

/// A humanoid3d joint (or tip) and the source joint that drives it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JointMap {
    /// `(target, source joint index)` for each of [`JointMap::TARGETS`], in that order.
    pub joints: Vec<(&'static str, usize)>,
    /// `(tip, source joint index)` for the tips found (of [`JointMap::TIPS`]).
    pub tips: Vec<(&'static str, usize)>,
    /// Which family matched, or "map file".
    pub family: String,
}

/// Candidate source names per target, best first (compared case-insensitively, without prefix).
const CANDIDATES: [(&str, &[&str]); 19] = [
    ("root", &["Hips", "Hip", "Pelvis", "Root"]),
    ("chest", &["Spine2", "Spine1", "Chest2", "Chest", "UpperChest", "Spine"]),
    ("neck", &["Head", "Neck1", "Neck"]),
    ("right_hip", &["RightUpLeg", "RightHip", "RightThigh", "RThigh"]),
    (
        "right_knee",
        &["RightLeg", "RightKnee", "RightShin", "RShin", "RightLowLeg"],
    ),
    ("right_ankle", &["RightFoot", "RightAnkle", "RFoot"]),
    ("right_shoulder", &["RightArm", "RightShoulder", "RightUpArm", "RShldr"]),
    (
        "right_elbow",
        &["RightForeArm", "RightElbow", "RightLowArm", "RForeArm"],
    ),
    ("right_wrist", &["RightHand", "RightWrist", "RHand"]),
    ("left_hip", &["LeftUpLeg", "LeftHip", "LeftThigh", "LThigh"]),
    ("left_knee", &["LeftLeg", "LeftKnee", "LeftShin", "LShin", "LeftLowLeg"]),
    ("left_ankle", &["LeftFoot", "LeftAnkle", "LFoot"]),
    ("left_shoulder", &["LeftArm", "LeftShoulder", "LeftUpArm", "LShldr"]),
    ("left_elbow", &["LeftForeArm", "LeftElbow", "LeftLowArm", "LForeArm"]),
    ("left_wrist", &["LeftHand", "LeftWrist", "LHand"]),
    ("right_toe", &["RightToeBase", "RightToe", "RightToes", "RightBall"]),
    ("left_toe", &["LeftToeBase", "LeftToe", "LeftToes", "LeftBall"]),
    ("head_top", &["HeadTop_End", "HeadTop", "Head_End"]),
    ("neck_base", &["Neck", "Neck1"]),
];

/// Errors of a joint map.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// No built-in family names every target joint.
    #[error(
        "{path}: no built-in joint-name family fits this skeleton (missing: {missing}); its joints are: {joints}. \
         Write a map file (TOML, `target = \"source joint\"` for {targets}) and pass it with --map"
    )]
    NoFamily {
        /// The BVH file.
        path: String,
        /// Targets with no candidate name in the file.
        missing: String,
        /// The file's joints.
        joints: String,
        /// The targets a map must name.
        targets: String,
    },
    /// A map file that does not parse or names unknown joints.
    #[error("{path}: {message}")]
    MapFile {
        /// The map file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Two targets on one source joint, or a source joint that is not under its target's parent.
    #[error("{path}: {message}")]
    Inconsistent {
        /// The BVH file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

fn bare(name: &str) -> String {
    name.rsplit(':').next().unwrap_or(name).to_ascii_lowercase()
}

impl JointMap {
    /// humanoid3d's joints a map must drive (the wrists give the forearm's direction).
    pub const TARGETS: [&'static str; 15] = [
        "root",
        "chest",
        "neck",
        "right_hip",
        "right_knee",
        "right_ankle",
        "right_shoulder",
        "right_elbow",
        "right_wrist",
        "left_hip",
        "left_knee",
        "left_ankle",
        "left_shoulder",
        "left_elbow",
        "left_wrist",
    ];
    /// Optional tips: toe directions and the top of the head (else the End Site or first child is
    /// used), and the base of the neck (for the chest's direction; else the neck's source).
    pub const TIPS: [&'static str; 4] = ["right_toe", "left_toe", "head_top", "neck_base"];

    /// The source joint driving `target` (a name of [`JointMap::TARGETS`] or a tip found).
    #[must_use]
    pub fn source(&self, target: &str) -> Option<usize> {
        self.joints
            .iter()
            .chain(&self.tips)
            .find(|(t, _)| *t == target)
            .map(|&(_, s)| s)
    }

    /// Finds the built-in family that names every target joint in `bvh`.
    pub fn detect(bvh: &Bvh) -> Result<JointMap, MapError> {
        let names: Vec<String> = bvh.joints.iter().map(|j| bare(&j.name)).collect();
        let find = |cands: &[&str]| {
            cands
                .iter()
                .find_map(|c| names.iter().position(|n| *n == c.to_ascii_lowercase()))
        };
        let mut joints = Vec::new();
        let mut tips = Vec::new();
        let mut missing = Vec::new();
        for (target, cands) in CANDIDATES {
            match (find(cands), JointMap::TARGETS.contains(&target)) {
                (Some(s), true) => joints.push((target, s)),
                (Some(s), false) => tips.push((target, s)),
                (None, true) => missing.push(target),
                (None, false) => {}
            }
        }
        if !missing.is_empty() {
            return Err(MapError::NoFamily {
                path: bvh.path.display().to_string(),
                missing: missing.join(", "),
                joints: bvh
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                targets: JointMap::TARGETS.join(", "),
            });
        }
        let family = if names.iter().any(|n| n == "spine2") {
            "Mixamo-style (Spine2)"
        } else if names.iter().any(|n| n == "leftupleg") {
            "CMU / SFU (LeftUpLeg)"
        } else {
            "Chest / LeftHip"
        };
        let mut map = JointMap {
            joints,
            tips,
            family: family.into(),
        };
        // Tips are optional: one found by name but not below its joint is dropped, not an error.
        let all_tips = std::mem::take(&mut map.tips);
        for tip in all_tips {
            map.tips.push(tip);
            if map.check(bvh).is_err() {
                map.tips.pop();
            }
        }
        map.check(bvh)?;
        Ok(map)
    }

    /// Reads a TOML map (`target = "source joint name"`, exact names) for `bvh`.
    pub fn from_toml(text: &str, map_path: &str, bvh: &Bvh) -> Result<JointMap, MapError> {
        let err = |message: String| MapError::MapFile {
            path: map_path.to_owned(),
            message,
        };
        let table: BTreeMap<String, String> =
            toml::from_str(text).map_err(|e| err(format!("expected `target = \"source joint\"` lines: {e}")))?;
        let mut joints = Vec::new();
        let mut tips = Vec::new();
        for (key, source) in &table {
            let Some(&target) = JointMap::TARGETS
                .iter()
                .chain(&JointMap::TIPS)
                .find(|t| **t == key.as_str())
            else {
                return Err(err(format!(
                    "unknown target {key:?}; expected one of {}, {}",
                    JointMap::TARGETS.join(", "),
                    JointMap::TIPS.join(", ")
                )));
            };
            let Some(s) = bvh.joint(source) else {
                return Err(err(format!(
                    "{key} = {source:?}: no such joint in {}; its joints are: {}",
                    bvh.path.display(),
                    bvh.joints
                        .iter()
                        .map(|j| j.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            };
            if JointMap::TARGETS.contains(&target) {
                joints.push((target, s));
            } else {
                tips.push((target, s));
            }
        }
        joints.sort_by_key(|(t, _)| JointMap::TARGETS.iter().position(|x| x == t));
        let missing: Vec<&str> = JointMap::TARGETS
            .iter()
            .copied()
            .filter(|t| !joints.iter().any(|(x, _)| x == t))
            .collect();
        if !missing.is_empty() {
            return Err(err(format!("missing targets: {}", missing.join(", "))));
        }
        let map = JointMap {
            joints,
            tips,
            family: "map file".into(),
        };
        map.check(bvh)?;
        Ok(map)
    }

    /// Each target's source must descend from its humanoid3d parent's source, and no two targets
    /// may share a source joint.
    fn check(&self, bvh: &Bvh) -> Result<(), MapError> {
        let inconsistent = |message: String| MapError::Inconsistent {
            path: bvh.path.display().to_string(),
            message,
        };
        for (i, (a, sa)) in self.joints.iter().enumerate() {
            if let Some((b, _)) = self.joints[..i].iter().find(|(_, sb)| sb == sa) {
                return Err(inconsistent(format!(
                    "{a} and {b} are both mapped to {:?}",
                    bvh.joints[*sa].name
                )));
            }
        }
        let parent_of = |t: &str| -> Option<&str> {
            Some(match t {
                "root" => return None,
                "chest" | "right_hip" | "left_hip" => "root",
                "neck" | "right_shoulder" | "left_shoulder" => "chest",
                "right_knee" => "right_hip",
                "right_ankle" => "right_knee",
                "right_elbow" => "right_shoulder",
                "right_wrist" => "right_elbow",
                "left_knee" => "left_hip",
                "left_ankle" => "left_knee",
                "left_elbow" => "left_shoulder",
                "left_wrist" => "left_elbow",
                "right_toe" => "right_ankle",
                "left_toe" => "left_ankle",
                "head_top" => "neck",
                "neck_base" => "chest",
                _ => return None,
            })
        };
        for &(t, s) in self.joints.iter().chain(&self.tips) {
            let Some(p) = parent_of(t) else { continue };
            let ps = self.source(p).expect("targets are complete");
            let mut k = bvh.joints[s].parent;
            let mut found = false;
            while let Some(a) = k {
                if a == ps {
                    found = true;
                    break;
                }
                k = bvh.joints[a].parent;
            }
            if !found {
                return Err(inconsistent(format!(
                    "{t} is mapped to {:?}, which is not below {p}'s joint {:?}",
                    bvh.joints[s].name, bvh.joints[ps].name
                )));
            }
        }
        Ok(())
    }
}
