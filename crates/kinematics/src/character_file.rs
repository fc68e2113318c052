//! Loader for DeepMimic's character JSON (`data/characters/*.txt`) and controller JSON
//! (`data/controllers/*_ctrl.txt`, for the PD gains).
//!
//! What is read: `Skeleton.Joints` (type, parent, attach, limits, `TorqueLim`, `IsEndEffector`,
//! `DiffWeight`) and `BodyDefs` (shape, mass, attach, `EnableFallContact`). `DrawShapeDefs` are visual
//! only and ignored, as DeepMimic's physics ignores them. Non-zero `AttachTheta` is rejected: every
//! shipped character has none, and the rest of mimic assumes parallel joint frames.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;

use crate::skeleton::{AxisLimit, Body, Joint, JointId, JointKind, PdGains, Shape, Skeleton, SkeletonError};

/// A character or controller file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CharacterFileError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not the JSON shape expected.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parse error, with its line and column.
        source: serde_json::Error,
    },
    /// A field holds a value mimic does not accept.
    #[error("{path}: {item} {index} ({name}): field {field}: {message}")]
    Field {
        /// The file.
        path: PathBuf,
        /// `"joint"`, `"body"` or `"PD controller"`.
        item: &'static str,
        /// Index in its array.
        index: usize,
        /// Its `Name`.
        name: String,
        /// The field.
        field: &'static str,
        /// What was expected.
        message: String,
    },
    /// The skeleton breaks a tree invariant.
    #[error("{path}: {source}")]
    Skeleton {
        /// The file.
        path: PathBuf,
        /// The invariant.
        source: SkeletonError,
    },
}

#[derive(Deserialize)]
#[serde(rename_all = "PascalCase")]
struct CharacterJson {
    skeleton: SkeletonJson,
    body_defs: Vec<BodyJson>,
    #[serde(default)]
    #[allow(dead_code)]
    draw_shape_defs: serde_json::Value,
}

#[derive(Deserialize)]
#[serde(rename_all = "PascalCase")]
struct SkeletonJson {
    joints: Vec<JointJson>,
}

#[derive(Deserialize)]
#[serde(rename_all = "PascalCase")]
struct JointJson {
    #[serde(rename = "ID")]
    id: i64,
    name: String,
    #[serde(rename = "Type")]
    kind: String,
    parent: i64,
    attach_x: f64,
    attach_y: f64,
    attach_z: f64,
    #[serde(default)]
    attach_theta_x: f64,
    #[serde(default)]
    attach_theta_y: f64,
    #[serde(default)]
    attach_theta_z: f64,
    #[serde(default = "one")]
    lim_low0: f64,
    #[serde(default)]
    lim_high0: f64,
    #[serde(default = "one")]
    lim_low1: f64,
    #[serde(default)]
    lim_high1: f64,
    #[serde(default = "one")]
    lim_low2: f64,
    #[serde(default)]
    lim_high2: f64,
    torque_lim: Option<f64>,
    #[serde(default)]
    is_end_effector: i64,
    #[serde(default = "one")]
    diff_weight: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
#[serde(rename_all = "PascalCase")]
struct BodyJson {
    #[serde(rename = "ID")]
    id: i64,
    name: String,
    shape: String,
    mass: f64,
    #[serde(default)]
    enable_fall_contact: i64,
    attach_x: f64,
    attach_y: f64,
    attach_z: f64,
    #[serde(default)]
    attach_theta_x: f64,
    #[serde(default)]
    attach_theta_y: f64,
    #[serde(default)]
    attach_theta_z: f64,
    param0: f64,
    #[serde(default)]
    param1: f64,
    #[serde(default)]
    param2: f64,
}

#[derive(Deserialize)]
#[serde(rename_all = "PascalCase")]
struct ControllerJson {
    #[serde(rename = "PDControllers")]
    pd_controllers: Vec<PdJson>,
}

#[derive(Deserialize)]
#[serde(rename_all = "PascalCase")]
struct PdJson {
    #[serde(rename = "ID")]
    id: i64,
    name: String,
    kp: f64,
    kd: f64,
}

/// What to load: the character file, optionally its controller (for gains), and optionally
/// DeepMimic's `--fall_contact_bodies` override.
#[derive(Clone, Debug)]
pub struct CharacterFiles<'a> {
    /// DeepMimic character JSON (`humanoid3d.txt`).
    pub character: &'a Path,
    /// DeepMimic PD controller JSON (`humanoid3d_ctrl.txt`). Without it every gain is zero.
    pub controller: Option<&'a Path>,
    /// Body indices that end an episode on ground contact; `None` keeps each body's
    /// `EnableFallContact` from the character file.
    pub fall_contact_bodies: Option<&'a [usize]>,
}

fn read(path: &Path) -> Result<String, CharacterFileError> {
    std::fs::read_to_string(path).map_err(|source| CharacterFileError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Loads a DeepMimic character (and controller) into a [`Skeleton`].
pub fn load_character(files: &CharacterFiles<'_>) -> Result<Skeleton, CharacterFileError> {
    let path = files.character;
    let text = read(path)?;
    let json: CharacterJson = serde_json::from_str(&text).map_err(|source| CharacterFileError::Json {
        path: path.to_owned(),
        source,
    })?;
    let field = |item, index, name: &str, field, message: String| CharacterFileError::Field {
        path: path.to_owned(),
        item,
        index,
        name: name.to_owned(),
        field,
        message,
    };

    let mut joints = Vec::with_capacity(json.skeleton.joints.len());
    for (i, j) in json.skeleton.joints.iter().enumerate() {
        if j.id != i as i64 {
            return Err(field(
                "joint",
                i,
                &j.name,
                "ID",
                format!("expected {i} (joints listed in ID order), found {}", j.id),
            ));
        }
        let kind = match j.kind.as_str() {
            "none" => JointKind::Root,
            "spherical" => JointKind::Spherical,
            "revolute" => JointKind::Revolute,
            "fixed" => JointKind::Fixed,
            other => {
                return Err(field(
                    "joint",
                    i,
                    &j.name,
                    "Type",
                    format!("expected one of none, spherical, revolute, fixed; found {other:?}"),
                ));
            }
        };
        if [j.attach_theta_x, j.attach_theta_y, j.attach_theta_z] != [0.0; 3] {
            return Err(field(
                "joint",
                i,
                &j.name,
                "AttachTheta",
                "non-zero attach rotations are not supported".into(),
            ));
        }
        let parent = match j.parent {
            -1 => None,
            p if p >= 0 => Some(JointId(p as usize)),
            p => {
                return Err(field(
                    "joint",
                    i,
                    &j.name,
                    "Parent",
                    format!("expected -1 or a joint ID, found {p}"),
                ));
            }
        };
        let nums = [
            j.attach_x,
            j.attach_y,
            j.attach_z,
            j.lim_low0,
            j.lim_high0,
            j.lim_low1,
            j.lim_high1,
            j.lim_low2,
            j.lim_high2,
            j.diff_weight,
        ];
        if nums.iter().any(|v| !v.is_finite()) {
            return Err(field(
                "joint",
                i,
                &j.name,
                "Attach/Lim/DiffWeight",
                "expected finite numbers".into(),
            ));
        }
        let torque_limit_nm = match j.torque_lim {
            None => f32::INFINITY,
            Some(t) if t >= 0.0 => t as f32,
            Some(t) => {
                return Err(field(
                    "joint",
                    i,
                    &j.name,
                    "TorqueLim",
                    format!("expected >= 0, found {t}"),
                ));
            }
        };
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent,
            attach_m: Vec3::new(j.attach_x as f32, j.attach_y as f32, j.attach_z as f32),
            limits_rad: [
                AxisLimit::new(j.lim_low0 as f32, j.lim_high0 as f32),
                AxisLimit::new(j.lim_low1 as f32, j.lim_high1 as f32),
                AxisLimit::new(j.lim_low2 as f32, j.lim_high2 as f32),
            ],
            torque_limit_nm,
            is_end_effector: j.is_end_effector != 0,
            diff_weight: j.diff_weight as f32,
            gains: PdGains::default(),
        });
    }

    let mut bodies = Vec::with_capacity(json.body_defs.len());
    for (i, b) in json.body_defs.iter().enumerate() {
        if b.id != i as i64 {
            return Err(field(
                "body",
                i,
                &b.name,
                "ID",
                format!("expected {i} (bodies listed in ID order), found {}", b.id),
            ));
        }
        if [b.attach_theta_x, b.attach_theta_y, b.attach_theta_z] != [0.0; 3] {
            return Err(field(
                "body",
                i,
                &b.name,
                "AttachTheta",
                "non-zero attach rotations are not supported".into(),
            ));
        }
        let positive = |v: f64, f: &'static str| {
            if v.is_finite() && v > 0.0 {
                Ok(v as f32)
            } else {
                Err(field(
                    "body",
                    i,
                    &b.name,
                    f,
                    format!("expected a positive size, found {v}"),
                ))
            }
        };
        let shape = match b.shape.as_str() {
            "sphere" => Shape::Sphere {
                radius_m: 0.5 * positive(b.param0, "Param0")?,
            },
            "capsule" => Shape::Capsule {
                radius_m: 0.5 * positive(b.param0, "Param0")?,
                cylinder_length_m: positive(b.param1, "Param1")?,
            },
            "box" => Shape::Box {
                half_extents_m: 0.5
                    * Vec3::new(
                        positive(b.param0, "Param0")?,
                        positive(b.param1, "Param1")?,
                        positive(b.param2, "Param2")?,
                    ),
            },
            other => {
                return Err(field(
                    "body",
                    i,
                    &b.name,
                    "Shape",
                    format!("expected sphere, capsule or box; found {other:?}"),
                ));
            }
        };
        let fall_contact = match files.fall_contact_bodies {
            Some(list) => list.contains(&i),
            None => b.enable_fall_contact != 0,
        };
        bodies.push(Body {
            name: b.name.clone(),
            shape,
            mass_kg: b.mass as f32,
            attach_m: Vec3::new(b.attach_x as f32, b.attach_y as f32, b.attach_z as f32),
            fall_contact,
        });
    }

    if let Some(ctrl) = files.controller {
        let text = read(ctrl)?;
        let json: ControllerJson = serde_json::from_str(&text).map_err(|source| CharacterFileError::Json {
            path: ctrl.to_owned(),
            source,
        })?;
        for (i, pd) in json.pd_controllers.iter().enumerate() {
            let bad = |f, m: String| CharacterFileError::Field {
                path: ctrl.to_owned(),
                item: "PD controller",
                index: i,
                name: pd.name.clone(),
                field: f,
                message: m,
            };
            let Some(joint) = usize::try_from(pd.id).ok().and_then(|id| joints.get_mut(id)) else {
                return Err(bad(
                    "ID",
                    format!(
                        "expected a joint ID below {}, found {}",
                        json.pd_controllers.len(),
                        pd.id
                    ),
                ));
            };
            if joint.name != pd.name {
                return Err(bad("Name", format!("joint {} is called {:?}", pd.id, joint.name)));
            }
            if !(pd.kp.is_finite() && pd.kp >= 0.0 && pd.kd.is_finite() && pd.kd >= 0.0) {
                return Err(bad(
                    "Kp/Kd",
                    format!("expected finite non-negative gains, found {} / {}", pd.kp, pd.kd),
                ));
            }
            joint.gains = PdGains {
                kp_nm_per_rad: pd.kp as f32,
                kd_nm_s_per_rad: pd.kd as f32,
            };
        }
    }

    let skeleton = Skeleton { joints, bodies };
    skeleton.validate().map_err(|source| CharacterFileError::Skeleton {
        path: path.to_owned(),
        source,
    })?;
    Ok(skeleton)
}
