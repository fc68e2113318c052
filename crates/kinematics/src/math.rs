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

/// `atan(z)` for `z` in `[0, 1]`: an odd degree-15 polynomial fitted (near-minimax, Chebyshev nodes
/// with Lawson reweighting) to `atan` on `[0, 1]`. Measured error below 2e-7 rad when evaluated in f32,
/// i.e. at f32 resolution; about 5× cheaper than libm's `atan2f`, and the pose reward calls it for every
/// joint of both characters.
#[inline]
#[must_use]
pub fn atan_unit(z: f32) -> f32 {
    const C: [f32; 8] = [
        0.999_999_34,
        -0.333_298_6,
        0.199_465_66,
        -0.139_086_3,
        0.096_422,
        -0.055_912_334,
        0.021_862_954,
        -0.004_054_564_5,
    ];
    let z2 = z * z;
    let mut p = C[7];
    for &c in C[..7].iter().rev() {
        p = p.mul_add(z2, c);
    }
    z * p
}

/// `atan2(y, x)` for `y, x >= 0`, in `[0, π/2]`, via [`atan_unit`]. Returns 0 when both are 0.
#[inline]
#[must_use]
pub fn atan2_first_quadrant(y: f32, x: f32) -> f32 {
    if y <= x {
        if x == 0.0 { 0.0 } else { atan_unit(y / x) }
    } else {
        std::f32::consts::FRAC_PI_2 - atan_unit(x / y)
    }
}

/// Angle of a unit quaternion's rotation, on the shortest arc, in `[0, π]`.
///
/// Computed as `2·atan2(|v|, |w|)`, which stays accurate for tiny angles where `2·acos(w)` does not,
/// and which is the same for `q` and `-q`.
#[inline]
#[must_use]
pub fn rotation_angle(q: Quat) -> f32 {
    let v = Vec3::new(q.x, q.y, q.z).length();
    2.0 * atan2_first_quadrant(v, q.w.abs())
}

/// Shortest-arc angle between two unit quaternions, in `[0, π]`: the angle of `a⁻¹·b`.
#[inline]
#[must_use]
pub fn angle_between(a: Quat, b: Quat) -> f32 {
    rotation_angle(a.conjugate() * b)
}

/// Squared shortest-arc angle between two unit quaternions (rad²), from dot products alone: the
/// relative rotation `a⁻¹·b` has `|w| = |a·b|` and, by Lagrange's identity, `|v|² = |a|²|b|² − w²`
/// (exactly 0 for equal or opposite inputs, whatever their rounding). The reward's hot path uses this;
/// it agrees with [`angle_between`]² to 2e-6 rad² (the cancellation in `|v|²` costs precision only
/// where θ² is itself that small).
#[inline]
#[must_use]
pub fn angle_between_squared(a: Quat, b: Quat) -> f32 {
    let w = a.dot(b).abs();
    let v = (a.length_squared() * b.length_squared() - w * w).max(0.0).sqrt();
    let theta = 2.0 * atan2_first_quadrant(v, w);
    theta * theta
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

/// [`world_to_heading`] of a rotation's own heading, without trigonometric calls: the half-angle
/// formulas on the pelvis x axis projected onto the ground. Falls back to the identity when that axis
/// points straight up or down (heading undefined).
#[inline]
#[must_use]
pub fn world_to_heading_of(q: Quat) -> Quat {
    let d = q * Vec3::X;
    let len = (d.x * d.x + d.z * d.z).sqrt();
    if len < 1e-9 {
        return Quat::IDENTITY;
    }
    // Heading h: cos h = d.x/len, sin h = -d.z/len. Rotation by -h about y: (0, -sin(h/2), 0, cos(h/2)).
    let (c, s) = (d.x / len, -d.z / len);
    // Take the larger half-angle term from its square root and the other from sin h = 2·sin·cos:
    // the square root of 1 − c alone loses every heading below ~3e-4 rad to f32 cancellation (and
    // of 1 + c every heading that close to π). For h in (−π, π], cos(h/2) ≥ 0 and sin(h/2) has the
    // sign of sin h.
    let (half_sin, half_cos) = if c >= 0.0 {
        let half_cos = (0.5 * (1.0 + c)).sqrt();
        (s / (2.0 * half_cos), half_cos)
    } else {
        let half_sin = (0.5 * (1.0 - c)).sqrt();
        let half_sin = if s < 0.0 { -half_sin } else { half_sin };
        (half_sin, s / (2.0 * half_sin))
    };
    Quat::from_xyzw(0.0, -half_sin, 0.0, half_cos)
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
    fn atan_polynomial_is_accurate_to_f32_resolution() {
        let mut worst = 0.0_f64;
        for i in 0..=200_000 {
            let z = i as f64 / 200_000.0;
            worst = worst.max((f64::from(atan_unit(z as f32)) - z.atan()).abs());
        }
        assert!(worst < 2e-7, "max error {worst}");
        for (y, x) in [
            (0.0_f32, 0.0_f32),
            (1.0, 0.0),
            (0.0, 1.0),
            (3.0, 1.0),
            (1.0, 3.0),
            (1e-6, 1.0),
        ] {
            let e = (atan2_first_quadrant(y, x) - y.atan2(x)).abs();
            assert!(e < 3e-7, "atan2({y}, {x}) off by {e}");
        }
    }

    #[test]
    fn squared_angle_from_dot_matches_the_exact_angle() {
        let mut worst = 0.0_f32;
        for i in 0..2000 {
            let t = i as f32 * 0.0017;
            let a = Quat::from_scaled_axis(Vec3::new(t.sin(), 0.3 * t, t.cos()) * 0.9);
            let b = a * Quat::from_axis_angle(Vec3::new(0.2, -1.0, 0.5).normalize(), t.powi(3) % 3.1);
            let exact = angle_between(a, b);
            worst = worst.max((angle_between_squared(a, b) - exact * exact).abs());
        }
        assert!(worst < 2e-6, "worst {worst}");
    }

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
    fn heading_rotation_without_trig_resolves_headings_near_zero_and_pi() {
        // The half-angle formulas once took sin(h/2) from sqrt((1 − cos h)/2): in f32 every heading
        // below ~3e-4 rad came out as 0 (and near π likewise), a visible error in the motion term.
        use std::f32::consts::PI;
        for a in [1e-6_f32, -1e-6, 1e-4, -1e-4, 3e-4, -3e-4, PI - 1e-4, -PI + 1e-4] {
            let q = Quat::from_rotation_y(a) * Quat::from_rotation_x(0.3);
            let h = world_to_heading_of(q);
            let expect = world_to_heading(a);
            // Quaternion components differ by half the angle error; both have w ≥ 0 here.
            let err = 2.0 * (h.y - expect.y).abs().max((h.w - expect.w).abs());
            assert!(err < 2e-6, "heading {a}: off by {err} rad");
        }
    }

    #[test]
    fn heading_rotation_without_trig_matches_the_angle() {
        for a in [-3.1_f32, -2.0, -0.5, 0.0, 0.3, 1.7, 3.1] {
            for tilt in [0.0_f32, 0.4, -1.0] {
                let q = Quat::from_rotation_y(a) * Quat::from_rotation_x(tilt) * Quat::from_rotation_z(0.2);
                let h = world_to_heading_of(q);
                let expect = world_to_heading(heading_rad(q));
                assert!(angle_between(h, expect) < 1e-5, "a {a} tilt {tilt}");
            }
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
