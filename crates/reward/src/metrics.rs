//! Losses between two characters, usable as metrics between clips.
//!
//! - `L_P` (m): `Σ_k ‖p̂_k − p_k‖` over the keypoints, each in its character's heading frame relative
//!   to the root joint, with height above ground (the end-effector term's coordinates).
//! - `L_R` (rad): `Σ_j θ_j`, the shortest-arc angle between the two characters' rotations over the
//!   root (world) and every actuated joint (local).
//! - `L_M` (m): `Σ_k ‖ê_k − e_k‖`, see [`crate::motion_encoding`].

use kinematics::math::angle_between;
use kinematics::{CharacterState, JointId, Skeleton};

use crate::terms::heading_frame_point;

/// `L_P` (m) over `keypoints`.
#[must_use]
pub fn keypoint_loss(sim: &CharacterState, reference: &CharacterState, keypoints: &[JointId]) -> f32 {
    keypoints
        .iter()
        .map(|k| {
            (heading_frame_point(&sim.world, sim.world.joint_pos_world_m[k.0])
                - heading_frame_point(&reference.world, reference.world.joint_pos_world_m[k.0]))
            .length()
        })
        .sum()
}

/// `L_R` (rad) over the root and every actuated joint.
#[must_use]
pub fn rotation_loss(sim: &CharacterState, reference: &CharacterState, skeleton: &Skeleton) -> f32 {
    let mut sum = angle_between(sim.pose.root_rot_world, reference.pose.root_rot_world);
    for (j, joint) in skeleton.joints.iter().enumerate() {
        if joint.kind.is_actuated() {
            sum += angle_between(sim.pose.joint_rot_local[j], reference.pose.joint_rot_local[j]);
        }
    }
    sum
}
