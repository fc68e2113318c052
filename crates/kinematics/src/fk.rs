//! Forward kinematics: joint and body placement, velocities, centre of mass and heading.
//!
//! [`WorldPose::update`] writes into buffers allocated once for the skeleton, so it can run every
//! control step. Joint `j`'s world rotation is `R_parent · q_local`, its origin
//! `p_parent + R_parent · attach`; body centres are `p_j + R_j · body.attach`. Velocities follow
//! the tree: `ω_j = ω_parent + R_j · ω_local`, `v_j = v_parent + ω_parent × (p_j − p_parent)`, and a
//! body centre moves at `v_j + ω_j × (c − p_j)`.

use glam::{Quat, Vec3};

use crate::math::{heading_rad, world_to_heading};
use crate::pose::{Pose, PoseVelocity};
use crate::skeleton::Skeleton;

/// A character placed in the world: everything the reward and the state encoding read.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldPose {
    /// Joint origins (m), world frame.
    pub joint_pos_world_m: Vec<Vec3>,
    /// Joint (= body) frames, world.
    pub joint_rot_world: Vec<Quat>,
    /// Joint angular velocities = body angular velocities (rad/s), world.
    pub joint_angvel_world_rad_per_s: Vec<Vec3>,
    /// Velocities of the joint origins (m/s), world.
    pub joint_linvel_world_m_per_s: Vec<Vec3>,
    /// Body centres of mass (m), world.
    pub body_pos_world_m: Vec<Vec3>,
    /// Body centre velocities (m/s), world.
    pub body_linvel_world_m_per_s: Vec<Vec3>,
    /// Whole-character centre of mass (m), world.
    pub com_world_m: Vec3,
    /// Centre-of-mass velocity (m/s), world.
    pub com_linvel_world_m_per_s: Vec3,
    /// Root heading: yaw of the pelvis x axis about +y (rad).
    pub heading_rad: f32,
    /// World → heading-frame rotation (about +y by `-heading_rad`).
    pub world_to_heading: Quat,
    /// Height of the ground under this character (m). Heights in the reward are measured from it.
    pub ground_height_m: f32,
}

impl WorldPose {
    /// Buffers for `skeleton`, all zero.
    #[must_use]
    pub fn new(skeleton: &Skeleton) -> Self {
        let n = skeleton.num_joints();
        WorldPose {
            joint_pos_world_m: vec![Vec3::ZERO; n],
            joint_rot_world: vec![Quat::IDENTITY; n],
            joint_angvel_world_rad_per_s: vec![Vec3::ZERO; n],
            joint_linvel_world_m_per_s: vec![Vec3::ZERO; n],
            body_pos_world_m: vec![Vec3::ZERO; n],
            body_linvel_world_m_per_s: vec![Vec3::ZERO; n],
            com_world_m: Vec3::ZERO,
            com_linvel_world_m_per_s: Vec3::ZERO,
            heading_rad: 0.0,
            world_to_heading: Quat::IDENTITY,
            ground_height_m: 0.0,
        }
    }

    /// Positions only (velocities untouched): joints, bodies, COM, heading.
    pub fn update_positions(&mut self, skeleton: &Skeleton, pose: &Pose) {
        let mut mass_pos = Vec3::ZERO;
        for (j, joint) in skeleton.joints.iter().enumerate() {
            let (p, r) = match joint.parent {
                None => (pose.root_pos_world_m, pose.root_rot_world),
                Some(parent) => {
                    let rp = self.joint_rot_world[parent.0];
                    (self.joint_pos_world_m[parent.0] + rp * joint.attach_m, rp * pose.joint_rot_local[j])
                }
            };
            self.joint_pos_world_m[j] = p;
            self.joint_rot_world[j] = r;
            let body = &skeleton.bodies[j];
            let c = p + r * body.attach_m;
            self.body_pos_world_m[j] = c;
            mass_pos += body.mass_kg * c;
        }
        self.com_world_m = mass_pos / skeleton.total_mass_kg();
        self.heading_rad = heading_rad(pose.root_rot_world);
        self.world_to_heading = world_to_heading(self.heading_rad);
    }

    /// Positions and velocities.
    pub fn update(&mut self, skeleton: &Skeleton, pose: &Pose, velocity: &PoseVelocity) {
        self.update_positions(skeleton, pose);
        let mut mass_vel = Vec3::ZERO;
        for (j, joint) in skeleton.joints.iter().enumerate() {
            let (v, w) = match joint.parent {
                None => (velocity.root_linvel_world_m_per_s, velocity.root_angvel_world_rad_per_s),
                Some(parent) => {
                    let wp = self.joint_angvel_world_rad_per_s[parent.0];
                    let arm = self.joint_pos_world_m[j] - self.joint_pos_world_m[parent.0];
                    (
                        self.joint_linvel_world_m_per_s[parent.0] + wp.cross(arm),
                        wp + self.joint_rot_world[j] * velocity.joint_angvel_local_rad_per_s[j],
                    )
                }
            };
            self.joint_linvel_world_m_per_s[j] = v;
            self.joint_angvel_world_rad_per_s[j] = w;
            let vb = v + w.cross(self.body_pos_world_m[j] - self.joint_pos_world_m[j]);
            self.body_linvel_world_m_per_s[j] = vb;
            mass_vel += skeleton.bodies[j].mass_kg * vb;
        }
        self.com_linvel_world_m_per_s = mass_vel / skeleton.total_mass_kg();
    }

    /// A world point in this character's heading frame, relative to its root joint: horizontal
    /// offset rotated by `-heading`, vertical offset from the root kept.
    #[inline]
    #[must_use]
    pub fn to_heading_frame(&self, p_world: Vec3) -> Vec3 {
        self.world_to_heading * (p_world - self.joint_pos_world_m[0])
    }

    /// Lowest point of any body shape (m, world y): where the character meets or enters the ground.
    #[must_use]
    pub fn lowest_point_m(&self, skeleton: &Skeleton) -> f32 {
        skeleton
            .bodies
            .iter()
            .enumerate()
            .map(|(j, b)| self.body_pos_world_m[j].y - b.shape.support_below(self.joint_rot_world[j]))
            .fold(f32::INFINITY, f32::min)
    }
}

/// A character's full kinematic state: generalised coordinates plus their world placement.
///
/// This is what the reward compares; simulation and reference both produce one.
#[derive(Clone, Debug, PartialEq)]
pub struct CharacterState {
    /// Generalised positions.
    pub pose: Pose,
    /// Generalised velocities.
    pub velocity: PoseVelocity,
    /// FK of the two; refresh with [`CharacterState::update_world`] after changing them.
    pub world: WorldPose,
}

impl CharacterState {
    /// Rest pose, zero velocity.
    #[must_use]
    pub fn new(skeleton: &Skeleton) -> Self {
        let mut s = CharacterState {
            pose: Pose::identity(skeleton.num_joints()),
            velocity: PoseVelocity::zero(skeleton.num_joints()),
            world: WorldPose::new(skeleton),
        };
        s.update_world(skeleton);
        s
    }

    /// Recomputes [`CharacterState::world`] from pose and velocity.
    pub fn update_world(&mut self, skeleton: &Skeleton) {
        self.world.update(skeleton, &self.pose, &self.velocity);
    }

    /// Samples `clip` at `t_s` and updates the world placement.
    pub fn set_from_clip(&mut self, clip: &crate::Clip, t_s: f64, skeleton: &Skeleton) {
        clip.sample(t_s, skeleton, &mut self.pose, &mut self.velocity);
        self.update_world(skeleton);
    }
}
