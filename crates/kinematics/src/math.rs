//! The one home of quaternion and heading math in mimic.
//!
//! Conventions (the same as DeepMimic's): the world is **y-up**, a character at zero heading faces
//! **+x**, and its right side is **+z**. Files store quaternions **w-first** `(w, x, y, z)`; glam stores
//! them `(x, y, z, w)`. Every conversion between the two goes through [`quat_from_wxyz`] and
//! [`quat_to_wxyz`]. Angles are in radians.

use glam::{Quat, Vec3};

/// Builds a glam quaternion from a w-first array, as DeepMimic files store it. Not normalised.
#[inline]
#[must_use]
pub fn quat_from_wxyz(wxyz: [f32; 4]) -> Quat {
    Quat::from_xyzw(wxyz[1], wxyz[2], wxyz[3], wxyz[0])
}

/// Writes a glam quaternion as a w-first array.
#[inline]
#[must_use]
pub fn quat_to_wxyz(q: Quat) -> [f32; 4] {
    [q.w, q.x, q.y, q.z]
}

/// Returns `q` or `-q`, whichever has `w >= 0`. Both represent the same rotation.
#[inline]
#[must_use]
pub fn canonical(q: Quat) -> Quat {
    if q.w < 0.0 { -q } else { q }
}

/// Angle of a unit quaternion's rotation, on the shortest arc, in `[0, π]`.
///
/// Computed as `2·atan2(|v|, |w|)`, which stays accurate for tiny angles where `2·acos(w)` does not,
/// and which is the same for `q` and `-q`.
#[inline]
#[must_use]
pub fn rotation_angle(q: Quat) -> f32 {
    let v = Vec3::new(q.x, q.y, q.z).length();
    2.0 * v.atan2(q.w.abs())
}

/// Shortest-arc angle between two unit quaternions, in `[0, π]`: the angle of `a⁻¹·b`.
#[inline]
#[must_use]
pub fn angle_between(a: Quat, b: Quat) -> f32 {
    rotation_angle(a.conjugate() * b)
}

/// Rotation vector (axis × angle, the quaternion log map) on the shortest arc: `|result| <= π`.
#[inline]
#[must_use]
pub fn rotation_vector(q: Quat) -> Vec3 {
    let q = canonical(q);
    let v = Vec3::new(q.x, q.y, q.z);
    let s = v.length();
    if s < 1e-12 {
        // First-order expansion: q ≈ (1, θ/2·axis).
        return 2.0 * v;
    }
    let angle = 2.0 * s.atan2(q.w);
    v * (angle / s)
}

/// Unit quaternion from a rotation vector (axis × angle).
#[inline]
#[must_use]
pub fn from_rotation_vector(v: Vec3) -> Quat {
    Quat::from_scaled_axis(v)
}

/// Heading (yaw about +y) of a rotation, in `(-π, π]`: DeepMimic's `atan2(-d_z, d_x)` with
/// `d = q·x̂`, the body's forward axis projected onto the ground plane.
///
/// A rotation by α about +y has heading α.
#[inline]
#[must_use]
pub fn heading_rad(q: Quat) -> f32 {
    let d = q * Vec3::X;
    (-d.z).atan2(d.x)
}

/// The rotation about +y by `heading_rad`.
#[inline]
#[must_use]
pub fn heading_rotation(heading_rad: f32) -> Quat {
    Quat::from_rotation_y(heading_rad)
}

/// The rotation that takes world vectors into a character's heading frame (rotation about +y by
/// `-heading`): DeepMimic's origin transform without its translation.
#[inline]
#[must_use]
pub fn world_to_heading(heading_rad: f32) -> Quat {
    Quat::from_rotation_y(-heading_rad)
}

/// Rotation about the local z axis by `angle_rad`: how a revolute joint's angle becomes a rotation.
#[inline]
#[must_use]
pub fn revolute_rotation(angle_rad: f32) -> Quat {
    Quat::from_rotation_z(angle_rad)
}

/// Angle of a rotation about the local z axis, in `(-π, π]`. The inverse of [`revolute_rotation`]
/// for angles inside that range.
#[inline]
#[must_use]
pub fn revolute_angle_rad(q: Quat) -> f32 {
    let q = canonical(q);
    2.0 * q.z.atan2(q.w)
}

/// Angular velocity that takes `q0` to `q1` in `dt_s`, expressed in the **world** frame:
/// the rotation vector of `q1·q0⁻¹` divided by `dt_s`. DeepMimic's root angular velocity.
#[inline]
#[must_use]
pub fn angular_velocity_world(q0: Quat, q1: Quat, dt_s: f32) -> Vec3 {
    rotation_vector(q1 * q0.conjugate()) / dt_s
}

/// Angular velocity that takes `q0` to `q1` in `dt_s`, expressed in the **local (child)** frame:
/// the rotation vector of `q0⁻¹·q1` divided by `dt_s`. DeepMimic's joint angular velocity.
#[inline]
#[must_use]
pub fn angular_velocity_local(q0: Quat, q1: Quat, dt_s: f32) -> Vec3 {
    rotation_vector(q0.conjugate() * q1) / dt_s
}

/// Spherical linear interpolation on the shortest arc (flips `b` when `a·b < 0`).
#[inline]
#[must_use]
pub fn slerp_shortest(a: Quat, b: Quat, u: f32) -> Quat {
    // glam's slerp already takes the shortest path; this wrapper names the contract we rely on.
    a.slerp(b, u)
}

/// Euler rotation composed as `Rz·Ry·Rx`, as DeepMimic's `AttachTheta{X,Y,Z}`.
#[inline]
#[must_use]
pub fn euler_zyx(x_rad: f32, y_rad: f32, z_rad: f32) -> Quat {
    Quat::from_rotation_z(z_rad) * Quat::from_rotation_y(y_rad) * Quat::from_rotation_x(x_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wxyz_round_trip() {
        let q = quat_from_wxyz([0.5, 0.5, -0.5, 0.5]);
        assert_eq!(q, Quat::from_xyzw(0.5, -0.5, 0.5, 0.5));
        assert_eq!(quat_to_wxyz(q), [0.5, 0.5, -0.5, 0.5]);
    }

    #[test]
    fn heading_of_yaw_is_the_yaw() {
        for a in [-3.0_f32, -1.0, 0.0, 0.4, 2.5] {
            let q = Quat::from_rotation_y(a) * Quat::from_rotation_z(0.3);
            assert!((heading_rad(q) - a).abs() < 1e-5, "{a}");
        }
    }

    #[test]
    fn rotation_vector_round_trip_and_sign() {
        let v = Vec3::new(0.3, -1.1, 0.7);
        let q = from_rotation_vector(v);
        assert!((rotation_vector(q) - v).length() < 1e-5);
        assert!((rotation_vector(-q) - v).length() < 1e-5);
        assert!((rotation_angle(-q) - v.length()).abs() < 1e-5);
    }

    #[test]
    fn revolute_angle_round_trip() {
        for a in [-3.1_f32, -1.57, 0.0, 0.2, 3.1] {
            assert!((revolute_angle_rad(revolute_rotation(a)) - a).abs() < 1e-5);
        }
    }
}
