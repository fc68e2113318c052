//! DeepMimic's 197-D state (reference doc §4.2), written into a caller's `&mut [f32]`.
//!
//! | index | content |
//! |---|---|
//! | 0 | phase in [0, 1) |
//! | 1 | root joint height above the ground (m) |
//! | 2 + 7i .. 4 + 7i | body i centre, heading frame, relative to the root joint (m) |
//! | 5 + 7i .. 8 + 7i | body i rotation, heading frame, (w, x, y, z) with w ≥ 0; body 0 in the world frame |
//! | 107 + 6i .. 109 + 6i | body i linear velocity, heading frame (body 0: world) (m/s) |
//! | 110 + 6i .. 112 + 6i | body i angular velocity, heading frame (body 0: world) (rad/s) |
//!
//! Body 0's world-frame rotation and velocities follow DeepMimic 2018's `RecordWorldRootRot = true`.

use glam::Vec3A;
use kinematics::WorldPose;
use kinematics::math::{canonical, quat_to_wxyz};

/// Length of the state for a character of `num_bodies` bodies (197 for 15).
#[must_use]
pub const fn observation_len(num_bodies: usize) -> usize {
    2 + 13 * num_bodies
}

/// Writes the state of `world` at `phase` into `out` (length [`observation_len`]). Allocation-free.
pub fn write_observation(world: &WorldPose, phase: f32, out: &mut [f32]) {
    let n = world.num_joints();
    debug_assert_eq!(out.len(), observation_len(n));
    out[0] = phase;
    out[1] = world.joint_pos_world_m[0].y - world.ground_height_m;
    let (pose_part, vel_part) = out[2..].split_at_mut(7 * n);
    for i in 0..n {
        let p = world.to_heading_frame(world.body_pos_world_m[i]);
        let q = if i == 0 {
            world.joint_rot_world[0]
        } else {
            world.world_to_heading * world.joint_rot_world[i]
        };
        let q = quat_to_wxyz(canonical(q));
        let o = &mut pose_part[7 * i..7 * i + 7];
        o[..3].copy_from_slice(&p.to_array());
        o[3..].copy_from_slice(&q);
        let (v, w): (Vec3A, Vec3A) = if i == 0 {
            (
                world.body_linvel_world_m_per_s[0],
                world.joint_angvel_world_rad_per_s[0],
            )
        } else {
            (
                world.rotate_to_heading(world.body_linvel_world_m_per_s[i]),
                world.rotate_to_heading(world.joint_angvel_world_rad_per_s[i]),
            )
        };
        let o = &mut vel_part[6 * i..6 * i + 6];
        o[..3].copy_from_slice(&v.to_array());
        o[3..].copy_from_slice(&w.to_array());
    }
}
