//! One pure function per imitation-reward error, on two [`CharacterState`]s (simulated, reference).
//!
//! These return the *error* each term exponentiates; [`crate::ImitationReward`] turns them into
//! rewards. All are invariant to rotating both characters about the vertical axis and to translating
//! both (heights are measured from each character's own ground).

use glam::{Vec3, Vec3A};
use kinematics::math::angle_between_squared;
use kinematics::{CharacterState, WorldPose};

use crate::config::{ComQuantity, RootErrorWeights};

/// A joint that enters the pose and velocity errors, with its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightedJoint {
    /// Joint index (0 = root orientation).
    pub joint: usize,
    /// Weight (normalised DiffWeight, or 1 for plain sums).
    pub weight: f32,
}

/// Pose error (rad²): `Σ wⱼ θⱼ²`, θ the shortest-arc angle between the two characters' joint
/// rotations (world for the root, local otherwise).
#[inline]
#[must_use]
pub fn pose_error(sim: &CharacterState, reference: &CharacterState, joints: &[WeightedJoint]) -> f32 {
    let mut err = 0.0;
    for wj in joints {
        let theta2 = if wj.joint == 0 {
            angle_between_squared(sim.pose.root_rot_world, reference.pose.root_rot_world)
        } else {
            angle_between_squared(
                sim.pose.joint_rot_local[wj.joint],
                reference.pose.joint_rot_local[wj.joint],
            )
        };
        err += wj.weight * theta2;
    }
    err
}

/// Velocity error (rad²/s²): `Σ wⱼ ‖ω̂ⱼ − ωⱼ‖²`, world frame for the root, local otherwise.
#[inline]
#[must_use]
pub fn velocity_error(sim: &CharacterState, reference: &CharacterState, joints: &[WeightedJoint]) -> f32 {
    let mut err = 0.0;
    for wj in joints {
        let d = if wj.joint == 0 {
            sim.velocity.root_angvel_world_rad_per_s - reference.velocity.root_angvel_world_rad_per_s
        } else {
            sim.velocity.joint_angvel_local_rad_per_s[wj.joint]
                - reference.velocity.joint_angvel_local_rad_per_s[wj.joint]
        };
        err += wj.weight * d.length_squared();
    }
    err
}

/// A joint position as the end-effector term sees it: horizontal offset from the root joint in the
/// character's heading frame, and height above its ground (m).
#[inline]
#[must_use]
pub fn heading_frame_point(world: &WorldPose, p_world: Vec3A) -> Vec3A {
    let mut p = world.to_heading_frame(p_world);
    p.y = p_world.y - world.ground_height_m;
    p
}

/// End-effector error (m²): `Σ_e ‖p̃_sim − p̃_ref‖²` over `joints`, in [`heading_frame_point`]
/// coordinates. The caller divides by the count for DeepMimic's mean.
#[inline]
#[must_use]
pub fn end_effector_error(sim: &WorldPose, reference: &WorldPose, joints: &[usize]) -> f32 {
    joints
        .iter()
        .map(|&j| {
            (heading_frame_point(sim, sim.joint_pos_world_m[j])
                - heading_frame_point(reference, reference.joint_pos_world_m[j]))
            .length_squared()
        })
        .sum()
}

/// Root error: position (height from ground), orientation, linear and angular velocity, world frame.
#[inline]
#[must_use]
pub fn root_error(sim: &CharacterState, reference: &CharacterState, w: &RootErrorWeights) -> f32 {
    let ground = |s: &CharacterState| Vec3::new(0.0, s.world.ground_height_m, 0.0);
    let dp = (sim.pose.root_pos_world_m - ground(sim)) - (reference.pose.root_pos_world_m - ground(reference));
    let theta2 = angle_between_squared(sim.pose.root_rot_world, reference.pose.root_rot_world);
    let dv = sim.velocity.root_linvel_world_m_per_s - reference.velocity.root_linvel_world_m_per_s;
    let dw = sim.velocity.root_angvel_world_rad_per_s - reference.velocity.root_angvel_world_rad_per_s;
    w.position * dp.length_squared()
        + w.rotation * theta2
        + w.linear_velocity * dv.length_squared()
        + w.angular_velocity * dw.length_squared()
}

/// COM error: `‖Δv_com‖²` (m²/s²) or `‖Δp_com‖²` (m², heights from the ground), world frame.
#[inline]
#[must_use]
pub fn com_error(sim: &WorldPose, reference: &WorldPose, quantity: ComQuantity) -> f32 {
    match quantity {
        ComQuantity::Velocity => (sim.com_linvel_world_m_per_s - reference.com_linvel_world_m_per_s).length_squared(),
        ComQuantity::Position => {
            let g = |w: &WorldPose| Vec3A::new(0.0, w.ground_height_m, 0.0);
            ((sim.com_world_m - g(sim)) - (reference.com_world_m - g(reference))).length_squared()
        }
    }
}
