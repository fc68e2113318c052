//! Generalised coordinates of a character: [`Pose`] (positions) and [`PoseVelocity`] (rates).
//!
//! Both are indexed by joint. Revolute joints are stored as rotations about local z (their angle is
//! [`crate::math::revolute_angle_rad`]), fixed joints as the identity, so every joint has a local
//! rotation and FK needs no case split. The root's entries in the per-joint arrays are unused (the
//! root lives in the `root_*` fields) and kept at identity / zero.

use glam::{Quat, Vec3};

use crate::math::{canonical, quat_from_wxyz, quat_to_wxyz, revolute_angle_rad, revolute_rotation};
use crate::skeleton::{JointKind, Skeleton};

/// Where a character is: root placement and each joint's local rotation.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Root joint position in the world (m).
    pub root_pos_world_m: Vec3,
    /// Root orientation in the world.
    pub root_rot_world: Quat,
    /// Each joint's rotation relative to its parent joint frame; index 0 (the root) is unused.
    pub joint_rot_local: Vec<Quat>,
}

/// How fast a character moves: root velocities and each joint's local angular velocity.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseVelocity {
    /// Root joint linear velocity in the world (m/s).
    pub root_linvel_world_m_per_s: Vec3,
    /// Root angular velocity in the world (rad/s).
    pub root_angvel_world_rad_per_s: Vec3,
    /// Each joint's angular velocity relative to its parent, in the joint's own (child) frame
    /// (rad/s). Revolute joints have `(0, 0, rate)`, fixed joints zero; index 0 is unused.
    pub joint_angvel_local_rad_per_s: Vec<Vec3>,
}

impl Pose {
    /// The rest pose: root at the origin, every rotation identity.
    #[must_use]
    pub fn identity(num_joints: usize) -> Self {
        Pose {
            root_pos_world_m: Vec3::ZERO,
            root_rot_world: Quat::IDENTITY,
            joint_rot_local: vec![Quat::IDENTITY; num_joints],
        }
    }

    /// Copies `other` into `self` without allocating (both for the same skeleton).
    pub fn copy_from(&mut self, other: &Pose) {
        self.root_pos_world_m = other.root_pos_world_m;
        self.root_rot_world = other.root_rot_world;
        self.joint_rot_local.copy_from_slice(&other.joint_rot_local);
    }

    /// Reads a DeepMimic pose vector (the 43 numbers after a frame's duration for humanoid3d).
    /// Quaternions are normalised; `values.len()` must equal [`Skeleton::pose_width`].
    pub fn read_deepmimic(&mut self, skeleton: &Skeleton, values: &[f64]) {
        debug_assert_eq!(values.len(), skeleton.pose_width());
        let q = |o: usize| {
            quat_from_wxyz([
                values[o] as f32,
                values[o + 1] as f32,
                values[o + 2] as f32,
                values[o + 3] as f32,
            ])
            .normalize()
        };
        let mut o = 0;
        for (j, joint) in skeleton.joints.iter().enumerate() {
            match joint.kind {
                JointKind::Root => {
                    self.root_pos_world_m = Vec3::new(values[0] as f32, values[1] as f32, values[2] as f32);
                    self.root_rot_world = q(3);
                    self.joint_rot_local[j] = Quat::IDENTITY;
                }
                JointKind::Spherical => self.joint_rot_local[j] = q(o),
                JointKind::Revolute => self.joint_rot_local[j] = revolute_rotation(values[o] as f32),
                JointKind::Fixed => self.joint_rot_local[j] = Quat::IDENTITY,
            }
            o += joint.kind.pose_width();
        }
    }

    /// Writes the DeepMimic pose vector (quaternions w-first with `w >= 0`).
    pub fn write_deepmimic(&self, skeleton: &Skeleton, out: &mut Vec<f64>) {
        out.clear();
        for (j, joint) in skeleton.joints.iter().enumerate() {
            match joint.kind {
                JointKind::Root => {
                    out.extend(self.root_pos_world_m.to_array().map(f64::from));
                    out.extend(quat_to_wxyz(canonical(self.root_rot_world)).map(f64::from));
                }
                JointKind::Spherical => out.extend(quat_to_wxyz(canonical(self.joint_rot_local[j])).map(f64::from)),
                JointKind::Revolute => out.push(f64::from(revolute_angle_rad(self.joint_rot_local[j]))),
                JointKind::Fixed => {}
            }
        }
    }
}

impl PoseVelocity {
    /// All velocities zero.
    #[must_use]
    pub fn zero(num_joints: usize) -> Self {
        PoseVelocity {
            root_linvel_world_m_per_s: Vec3::ZERO,
            root_angvel_world_rad_per_s: Vec3::ZERO,
            joint_angvel_local_rad_per_s: vec![Vec3::ZERO; num_joints],
        }
    }

    /// Copies `other` into `self` without allocating (both for the same skeleton).
    pub fn copy_from(&mut self, other: &PoseVelocity) {
        self.root_linvel_world_m_per_s = other.root_linvel_world_m_per_s;
        self.root_angvel_world_rad_per_s = other.root_angvel_world_rad_per_s;
        self.joint_angvel_local_rad_per_s
            .copy_from_slice(&other.joint_angvel_local_rad_per_s);
    }

    /// Sets every velocity to zero.
    pub fn set_zero(&mut self) {
        self.root_linvel_world_m_per_s = Vec3::ZERO;
        self.root_angvel_world_rad_per_s = Vec3::ZERO;
        self.joint_angvel_local_rad_per_s.fill(Vec3::ZERO);
    }
}
