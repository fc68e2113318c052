//! Reference velocities of a clip, as DeepMimic computes them (`cMotion::BuildFrameVel`).
//!
//! 1. A forward difference between frames `f` and `f+1`, stored at frame `f`; the last frame copies
//!    the one before. Root linear velocity is `Δp/dt` (world); root angular velocity is the rotation
//!    vector of `q₁·q₀⁻¹` over `dt` (world frame, DeepMimic after its 2019 fix); spherical joints use
//!    `q₀⁻¹·q₁` (local, child frame); revolute joints `Δθ/dt`.
//! 2. Optionally (DeepMimic 2018's default, 6 Hz) every velocity component is low-pass filtered with
//!    a zero-phase (forward then backward) second-order Butterworth filter whose sampling rate is
//!    `1 / duration of frame 0`, the filter state starting from the first (last) sample.
//!
//! At query time [`crate::Clip::sample`] interpolates linearly between the bracketing frames.

use glam::Vec3;

use crate::math::{angular_velocity_local, angular_velocity_world, revolute_angle_rad};
use crate::pose::{Pose, PoseVelocity};
use crate::skeleton::{JointKind, Skeleton};

/// Forward-difference velocities at every frame; `times_s[f]` is frame `f`'s time.
#[must_use]
pub fn frame_velocities(skeleton: &Skeleton, times_s: &[f64], poses: &[Pose]) -> Vec<PoseVelocity> {
    let n = poses.len();
    let mut out = Vec::with_capacity(n);
    for f in 0..n.saturating_sub(1) {
        let dt = (times_s[f + 1] - times_s[f]) as f32;
        let (a, b) = (&poses[f], &poses[f + 1]);
        let mut v = PoseVelocity::zero(skeleton.num_joints());
        v.root_linvel_world_m_per_s = (b.root_pos_world_m - a.root_pos_world_m) / dt;
        v.root_angvel_world_rad_per_s = angular_velocity_world(a.root_rot_world, b.root_rot_world, dt);
        for (j, joint) in skeleton.joints.iter().enumerate() {
            v.joint_angvel_local_rad_per_s[j] = match joint.kind {
                JointKind::Spherical => angular_velocity_local(a.joint_rot_local[j], b.joint_rot_local[j], dt),
                JointKind::Revolute => {
                    let d = revolute_angle_rad(b.joint_rot_local[j]) - revolute_angle_rad(a.joint_rot_local[j]);
                    Vec3::new(0.0, 0.0, d / dt)
                }
                JointKind::Root | JointKind::Fixed => Vec3::ZERO,
            };
        }
        out.push(v);
    }
    if let Some(last) = out.last().cloned() {
        out.push(last);
    } else if n == 1 {
        out.push(PoseVelocity::zero(skeleton.num_joints()));
    }
    out
}

/// Filters every velocity component of `velocities` in place with [`butterworth_zero_phase`].
pub fn filter_velocities(velocities: &mut [PoseVelocity], sample_dt_s: f64, cutoff_hz: f64) {
    if velocities.len() < 2 {
        return;
    }
    let num_joints = velocities[0].joint_angvel_local_rad_per_s.len();
    let mut column = vec![0.0_f64; velocities.len()];
    // Each column is one scalar: (which vector, component).
    let vectors = 2 + num_joints;
    for vec_index in 0..vectors {
        for axis in 0..3 {
            let get = |v: &PoseVelocity| -> f32 {
                let x = match vec_index {
                    0 => v.root_linvel_world_m_per_s,
                    1 => v.root_angvel_world_rad_per_s,
                    j => v.joint_angvel_local_rad_per_s[j - 2],
                };
                x[axis]
            };
            for (c, v) in column.iter_mut().zip(velocities.iter()) {
                *c = f64::from(get(v));
            }
            butterworth_zero_phase(&mut column, sample_dt_s, cutoff_hz);
            for (c, v) in column.iter().zip(velocities.iter_mut()) {
                let x = match vec_index {
                    0 => &mut v.root_linvel_world_m_per_s,
                    1 => &mut v.root_angvel_world_rad_per_s,
                    j => &mut v.joint_angvel_local_rad_per_s[j - 2],
                };
                x[axis] = *c as f32;
            }
        }
    }
}

/// Zero-phase second-order Butterworth low-pass, in place: one pass forward, one backward.
///
/// The biquad comes from the bilinear transform with pre-warping, `K = tan(π·f_c/f_s)`. Each pass
/// starts with its history equal to its first input, so a constant signal passes unchanged.
/// A cutoff at or above Nyquist leaves the signal as it is.
pub fn butterworth_zero_phase(x: &mut [f64], sample_dt_s: f64, cutoff_hz: f64) {
    let n = x.len();
    if n == 0 {
        return;
    }
    let fs = 1.0 / sample_dt_s;
    if !(cutoff_hz > 0.0 && cutoff_hz < 0.5 * fs) {
        return;
    }
    let k = (std::f64::consts::PI * cutoff_hz / fs).tan();
    let k2 = k * k;
    let sqrt2k = std::f64::consts::SQRT_2 * k;
    let norm = 1.0 / (1.0 + sqrt2k + k2);
    let b0 = k2 * norm;
    let b1 = 2.0 * b0;
    let b2 = b0;
    let a1 = 2.0 * (k2 - 1.0) * norm;
    let a2 = (1.0 - sqrt2k + k2) * norm;
    let pass = |x: &mut dyn Iterator<Item = &mut f64>, first: f64| {
        let (mut x1, mut x2, mut y1, mut y2) = (first, first, first, first);
        for v in x {
            let x0 = *v;
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            *v = y0;
            x2 = x1;
            x1 = x0;
            y2 = y1;
            y1 = y0;
        }
    };
    let first = x[0];
    pass(&mut x.iter_mut(), first);
    let last = x[n - 1];
    pass(&mut x.iter_mut().rev(), last);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_passes_unchanged() {
        let mut x = vec![2.5; 40];
        butterworth_zero_phase(&mut x, 1.0 / 30.0, 6.0);
        assert!(x.iter().all(|v| (v - 2.5).abs() < 1e-12));
    }

    #[test]
    fn attenuates_high_frequency_and_keeps_low() {
        let dt = 1.0 / 60.0;
        let low: Vec<f64> = (0..600)
            .map(|i| (2.0 * std::f64::consts::PI * 1.0 * i as f64 * dt).sin())
            .collect();
        let high: Vec<f64> = (0..600)
            .map(|i| (2.0 * std::f64::consts::PI * 20.0 * i as f64 * dt).sin())
            .collect();
        let (mut l, mut h) = (low.clone(), high.clone());
        butterworth_zero_phase(&mut l, dt, 6.0);
        butterworth_zero_phase(&mut h, dt, 6.0);
        let rms = |v: &[f64]| (v[100..500].iter().map(|x| x * x).sum::<f64>() / 400.0).sqrt();
        // Zero-phase: the squared magnitude response. At 1 Hz it is ~1, at 20 Hz (|H|² ≈ 0.006).
        assert!((rms(&l) / rms(&low) - 1.0).abs() < 0.01);
        assert!(rms(&h) / rms(&high) < 0.02);
        // Zero phase: the filtered low sine stays aligned with the input.
        let corr: f64 = l[100..500].iter().zip(&low[100..500]).map(|(a, b)| a * b).sum::<f64>() / 200.0;
        assert!(corr > 0.99);
    }
}
