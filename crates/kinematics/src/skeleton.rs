//! The character description: joints, bodies, PD gains, limits and reward weights.
//!
//! A [`Skeleton`] is a tree of [`Joint`]s in parent-before-child order; body `i` ([`Body`]) is
//! rigidly attached to joint `i`. Joint 0 is the free root. Every joint frame is parallel to its
//! parent's at zero joint angle (DeepMimic's `AttachTheta` are all zero for humanoid3d, and the
//! loaders reject non-zero values rather than silently ignoring them).

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Index of a joint (and of the body attached to it) in a [`Skeleton`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct JointId(pub usize);

/// How a joint moves relative to its parent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// The free-floating root: 3 translational + 3 rotational DoF, unactuated.
    Root,
    /// Ball joint: 3 rotational DoF, stored as a quaternion.
    Spherical,
    /// Hinge about the joint's local **z** axis: 1 DoF, stored as an angle.
    Revolute,
    /// Welded to its parent: 0 DoF.
    Fixed,
}

impl JointKind {
    /// Numbers this joint takes in a DeepMimic pose vector (root 7, spherical 4, revolute 1, fixed 0).
    #[must_use]
    pub const fn pose_width(self) -> usize {
        match self {
            JointKind::Root => 7,
            JointKind::Spherical => 4,
            JointKind::Revolute => 1,
            JointKind::Fixed => 0,
        }
    }

    /// Degrees of freedom (root 6, spherical 3, revolute 1, fixed 0).
    #[must_use]
    pub const fn dof(self) -> usize {
        match self {
            JointKind::Root => 6,
            JointKind::Spherical => 3,
            JointKind::Revolute => 1,
            JointKind::Fixed => 0,
        }
    }

    /// Whether the joint rotates relative to its parent (it is neither the root nor fixed).
    #[must_use]
    pub const fn is_actuated(self) -> bool {
        matches!(self, JointKind::Spherical | JointKind::Revolute)
    }
}

/// Limit of one rotational axis in radians. DeepMimic's convention: `low > high` means "no limit".
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisLimit {
    /// Lower bound (rad).
    pub low_rad: f32,
    /// Upper bound (rad).
    pub high_rad: f32,
}

impl AxisLimit {
    /// DeepMimic's default for a missing limit: low 1, high 0, i.e. unlimited.
    pub const NONE: AxisLimit = AxisLimit {
        low_rad: 1.0,
        high_rad: 0.0,
    };

    /// A limit from `low` to `high` (rad).
    #[must_use]
    pub const fn new(low_rad: f32, high_rad: f32) -> Self {
        AxisLimit { low_rad, high_rad }
    }

    /// Whether the limit restricts motion (`low <= high`).
    #[must_use]
    pub fn is_limited(&self) -> bool {
        self.low_rad <= self.high_rad
    }
}

/// PD servo gains of one joint, applied to each of its rotational DoF.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PdGains {
    /// Stiffness (N·m/rad).
    pub kp_nm_per_rad: f32,
    /// Damping (N·m·s/rad).
    pub kd_nm_s_per_rad: f32,
}

/// One joint of the tree.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    /// DeepMimic's joint name (`"right_knee"`).
    pub name: String,
    /// How the joint moves.
    pub kind: JointKind,
    /// Parent joint; `None` only for the root.
    pub parent: Option<JointId>,
    /// Joint origin in the parent joint's frame (m).
    pub attach_m: Vec3,
    /// Per-axis limits (x, y, z) in radians. Only revolute limits are physical in DeepMimic; spherical
    /// limits size the action normalisation.
    pub limits_rad: [AxisLimit; 3],
    /// Bound on the joint torque vector's norm (N·m); `f32::INFINITY` when unbounded, 0 for the root.
    pub torque_limit_nm: f32,
    /// Whether the joint is an end effector in the imitation reward.
    pub is_end_effector: bool,
    /// DeepMimic's `DiffWeight`: the joint's weight in the pose and velocity rewards (before
    /// normalisation).
    pub diff_weight: f32,
    /// PD servo gains (zero for unactuated joints).
    pub gains: PdGains,
}

/// A collision and inertial shape, in its body's frame (capsule axis = local y).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A sphere.
    Sphere {
        /// Radius (m). DeepMimic's `Param0` is the diameter.
        radius_m: f32,
    },
    /// A capsule along local y.
    Capsule {
        /// Radius (m). DeepMimic's `Param0` is the diameter.
        radius_m: f32,
        /// Length of the cylindrical part, hemisphere centre to centre (m): DeepMimic's `Param1`.
        cylinder_length_m: f32,
    },
    /// A box.
    Box {
        /// Half extents along local x, y, z (m). DeepMimic's `Param0..2` are full extents.
        half_extents_m: Vec3,
    },
}

impl Shape {
    /// Distance from the shape's centre to its lowest point along world `-y`, for a shape whose
    /// local axes are rotated by `rot` (used to find ground penetration).
    #[must_use]
    pub fn support_below(&self, rot: glam::Quat) -> f32 {
        match *self {
            Shape::Sphere { radius_m } => radius_m,
            Shape::Capsule {
                radius_m,
                cylinder_length_m,
            } => {
                let axis = rot * Vec3::Y;
                radius_m + 0.5 * cylinder_length_m * axis.y.abs()
            }
            Shape::Box { half_extents_m } => {
                // Support of a box along -y: Σ_i h_i·|axis_i · y|.
                let ax = rot * Vec3::X;
                let ay = rot * Vec3::Y;
                let az = rot * Vec3::Z;
                half_extents_m.x * ax.y.abs() + half_extents_m.y * ay.y.abs() + half_extents_m.z * az.y.abs()
            }
        }
    }
}

/// A rigid body attached to the joint of the same index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// DeepMimic's body name (`"right_shin"` is called `"right_knee"` there: bodies share joint names).
    pub name: String,
    /// Collision and inertial shape.
    pub shape: Shape,
    /// Mass (kg).
    pub mass_kg: f32,
    /// Body centre (= centre of mass) in its joint's frame (m).
    pub attach_m: Vec3,
    /// Whether touching the ground with this body ends an episode (DeepMimic's fall-contact bodies).
    pub fall_contact: bool,
}

/// A character: joints in parent-before-child order, one body per joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Skeleton {
    /// Joints; `joints[0]` is the root.
    pub joints: Vec<Joint>,
    /// Bodies; `bodies[i]` hangs on `joints[i]`.
    pub bodies: Vec<Body>,
}

/// A skeleton that breaks the tree invariants.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum SkeletonError {
    /// No joints at all.
    #[error("the skeleton has no joints")]
    Empty,
    /// Joint and body counts differ.
    #[error("the skeleton has {joints} joints but {bodies} bodies (expected one body per joint)")]
    BodyCount {
        /// Joint count.
        joints: usize,
        /// Body count.
        bodies: usize,
    },
    /// The first joint is not a root, or a later one is.
    #[error("joint {index} ({name}): expected {expected}")]
    Root {
        /// Joint index.
        index: usize,
        /// Joint name.
        name: String,
        /// What was expected there.
        expected: &'static str,
    },
    /// A parent that does not come before its child.
    #[error("joint {index} ({name}): parent {parent} must be an earlier joint")]
    ParentOrder {
        /// Joint index.
        index: usize,
        /// Joint name.
        name: String,
        /// The parent index given.
        parent: usize,
    },
    /// A non-finite or negative number.
    #[error("{what} of {name}: expected a finite, non-negative number, found {value}")]
    BadNumber {
        /// Which field.
        what: &'static str,
        /// Joint or body name.
        name: String,
        /// The value.
        value: f32,
    },
}

impl Skeleton {
    /// Checks the tree invariants (root first, parents before children, one body per joint,
    /// finite non-negative masses and sizes).
    pub fn validate(&self) -> Result<(), SkeletonError> {
        if self.joints.is_empty() {
            return Err(SkeletonError::Empty);
        }
        if self.joints.len() != self.bodies.len() {
            return Err(SkeletonError::BodyCount {
                joints: self.joints.len(),
                bodies: self.bodies.len(),
            });
        }
        for (i, j) in self.joints.iter().enumerate() {
            let is_root = j.kind == JointKind::Root;
            if (i == 0) != is_root || (i == 0) != j.parent.is_none() {
                return Err(SkeletonError::Root {
                    index: i,
                    name: j.name.clone(),
                    expected: if i == 0 {
                        "the root (type none, parent -1)"
                    } else {
                        "a non-root joint with a parent"
                    },
                });
            }
            if let Some(p) = j.parent
                && p.0 >= i
            {
                return Err(SkeletonError::ParentOrder {
                    index: i,
                    name: j.name.clone(),
                    parent: p.0,
                });
            }
            for (what, v) in [
                ("diff weight", j.diff_weight),
                ("kp", j.gains.kp_nm_per_rad),
                ("kd", j.gains.kd_nm_s_per_rad),
            ] {
                if !v.is_finite() || v < 0.0 {
                    return Err(SkeletonError::BadNumber {
                        what,
                        name: j.name.clone(),
                        value: v,
                    });
                }
            }
        }
        for b in &self.bodies {
            if !b.mass_kg.is_finite() || b.mass_kg <= 0.0 {
                return Err(SkeletonError::BadNumber {
                    what: "mass",
                    name: b.name.clone(),
                    value: b.mass_kg,
                });
            }
        }
        Ok(())
    }

    /// Number of joints (= bodies).
    #[must_use]
    pub fn num_joints(&self) -> usize {
        self.joints.len()
    }

    /// The joint called `name`.
    #[must_use]
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j.name == name).map(JointId)
    }

    /// Total mass (kg).
    #[must_use]
    pub fn total_mass_kg(&self) -> f32 {
        self.bodies.iter().map(|b| b.mass_kg).sum()
    }

    /// Degrees of freedom (34 for humanoid3d).
    #[must_use]
    pub fn dof(&self) -> usize {
        self.joints.iter().map(|j| j.kind.dof()).sum()
    }

    /// Width of a DeepMimic pose vector (43 for humanoid3d); a clip frame has one more number, the
    /// frame duration.
    #[must_use]
    pub fn pose_width(&self) -> usize {
        self.joints.iter().map(|j| j.kind.pose_width()).sum()
    }

    /// Offset of each joint's block in the pose vector.
    #[must_use]
    pub fn pose_offsets(&self) -> Vec<usize> {
        let mut off = 0;
        self.joints
            .iter()
            .map(|j| {
                let o = off;
                off += j.kind.pose_width();
                o
            })
            .collect()
    }

    /// The end-effector joints, in joint order.
    #[must_use]
    pub fn end_effectors(&self) -> Vec<JointId> {
        self.joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.is_end_effector)
            .map(|(i, _)| JointId(i))
            .collect()
    }

    /// DiffWeights divided by their sum (Σ = 1), as DeepMimic's reward uses them.
    #[must_use]
    pub fn normalized_diff_weights(&self) -> Vec<f32> {
        let sum: f32 = self.joints.iter().map(|j| j.diff_weight).sum();
        let sum = if sum > 0.0 { sum } else { 1.0 };
        self.joints.iter().map(|j| j.diff_weight / sum).collect()
    }
}
