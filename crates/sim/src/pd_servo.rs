//! PD servos: joint targets → Rapier's implicit ForceBased joint motors.
//!
//! Rapier solves each motor inside the constraint solver as a soft velocity constraint whose
//! stiffness and damping are DeepMimic's kp and kd (N·m/rad, N·m·s/rad). Worked through, the torque
//! is `[kp·e − kd·ω − h·kp·ω] / (1 + (h²kp + h·kd)·JM⁻¹Jᵀ)`: the Stable-PD form of Tan et al., per
//! axis, with the diagonal effective mass. It is stable at any rate, unlike an explicit spring.
//!
//! - Spherical targets are encoded per axis as `θᵢ = 2·asin(q*ᵢ)` of the target quaternion (w ≥ 0) in
//!   the parent joint frame, which is exactly the impulse joint's own angular error, so the
//!   equilibrium is the target rotation.
//! - Revolute targets are the hinge angle, clamped to the joint's limits (the limit is enforced; a
//!   target past it would only press the joint into it with the full torque). A target given as a
//!   rotation is read in `(−π, π]`, so an angle past −π has already wrapped by then: the action
//!   decoder clamps the angle before it becomes a rotation ([`crate::ActionDim::limits_rad`]).
//! - **Torque limits are per axis**: each of the three motor axes is clamped to DeepMimic's
//!   `TorqueLim`, a box instead of DeepMimic's ball on the torque vector. A spherical joint can thus
//!   exert up to √3× the limit along a diagonal (the PyBullet port does the same).

use glam::Quat;
use kinematics::math::{canonical, revolute_angle_rad};
use kinematics::{JointKind, Skeleton};
use rapier3d::prelude::{JointAxis, PhysicsWorld};

use crate::humanoid::Humanoid;

/// Sets every actuated joint's motor target from `targets` (local rotations, indexed by joint;
/// revolute entries are rotations about z). Allocation-free.
pub fn set_targets(world: &mut PhysicsWorld, humanoid: &Humanoid, skeleton: &Skeleton, targets: &[Quat]) {
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let Some(handle) = humanoid.joints[j] else {
            continue;
        };
        let (kp, kd) = (joint.gains.kp_nm_per_rad, joint.gains.kd_nm_s_per_rad);
        match joint.kind {
            JointKind::Spherical => {
                let q = canonical(targets[j]);
                if let Some(ij) = world.impulse_joints.get_mut(handle, false) {
                    for (axis, c) in [(JointAxis::AngX, q.x), (JointAxis::AngY, q.y), (JointAxis::AngZ, q.z)] {
                        ij.data
                            .set_motor_position(axis, 2.0 * c.clamp(-1.0, 1.0).asin(), kp, kd);
                    }
                }
            }
            JointKind::Revolute => {
                if let Some(ij) = world.impulse_joints.get_mut(handle, false) {
                    let l = joint.limits_rad[0];
                    let mut angle = revolute_angle_rad(targets[j]);
                    if l.is_limited() {
                        let (lo, hi) = crate::action::hinge_range(l.low_rad, l.high_rad);
                        angle = angle.clamp(lo, hi);
                    }
                    ij.data.set_motor_position(JointAxis::AngX, angle, kp, kd);
                }
            }
            JointKind::Root | JointKind::Fixed => {}
        }
    }
}
