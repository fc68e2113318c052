//! [`Clip`]: a reference motion that can be sampled at any time.
//!
//! - Frames may have any (positive) durations; lookup is a binary search on cumulative times.
//! - Root position and revolute angles interpolate linearly; root and spherical rotations slerp on the
//!   shortest arc. Velocities interpolate linearly between frame velocities ([`crate::velocity`]).
//! - [`LoopMode::Wrap`]: cycle `c = ⌊t/T⌋`, the frame is evaluated at `t − c·T`, and the root
//!   position advances by `c·Δ`, with `Δ` = last frame's root position − first frame's.
//!   **Vertical offset:** by default `Δy` is zeroed ([`CycleOffset::Horizontal`], as DeepMimic's 2021
//!   code does), because a clip whose first and last root heights differ would otherwise sink or
//!   climb by that difference every cycle (DeepMimic 2018 kept it, [`CycleOffset::Full`]).
//!   **Heading drift:** not accumulated, as in DeepMimic. A clip whose last heading differs from its
//!   first (walk turns 0.12 rad per cycle) snaps back at every wrap, and `Δ` is not rotated by the
//!   drift. `kinematics check` reports both drifts per cycle so a user can see them.
//! - [`LoopMode::None`]: time clamps to `[0, T]`; outside it the pose holds and velocities are zero.

use std::path::Path;

use glam::Vec3;

use crate::clip_file::{ClipFile, ClipFileError, LoopMode};
use crate::math::slerp_shortest;
use crate::pose::{Pose, PoseVelocity};
use crate::skeleton::{JointKind, Skeleton};
use crate::velocity::{filter_velocities, frame_velocities};

/// DeepMimic 2018's default reference-velocity low-pass cutoff (Hz).
pub const DEFAULT_VEL_FILTER_CUTOFF_HZ: f64 = 6.0;

/// Whether reference velocities are low-pass filtered.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityFilter {
    /// DeepMimic 2018: zero-phase Butterworth at the file's `VelFilterCutoff`, else 6 Hz.
    DeepMimic,
    /// Plain forward differences (DeepMimic 2021, the PyBullet port).
    Off,
    /// Zero-phase Butterworth at this cutoff (Hz).
    CutoffHz(f64),
}

/// How the root advances from one cycle of a wrapping clip to the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CycleOffset {
    /// `Δ` with its vertical component zeroed (default; DeepMimic 2021).
    Horizontal,
    /// The full `Δ`, vertical included (DeepMimic 2018).
    Full,
}

/// Choices made when a clip is built from its file.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClipOptions {
    /// Reference-velocity filter; default [`VelocityFilter::DeepMimic`].
    pub velocity_filter: VelocityFilter,
    /// Cycle root offset; default [`CycleOffset::Horizontal`].
    pub cycle_offset: CycleOffset,
}

impl Default for ClipOptions {
    fn default() -> Self {
        ClipOptions {
            velocity_filter: VelocityFilter::DeepMimic,
            cycle_offset: CycleOffset::Horizontal,
        }
    }
}

/// A reference motion: frames with times, poses and velocities.
#[derive(Clone, Debug)]
pub struct Clip {
    /// A short name (the file stem, `humanoid3d_` removed).
    pub name: String,
    loop_mode: LoopMode,
    times_s: Vec<f64>,
    poses: Vec<Pose>,
    velocities: Vec<PoseVelocity>,
    cycle_offset_m: Vec3,
    vel_filter_cutoff_hz: Option<f64>,
}

/// Where in a clip a time falls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipTime {
    /// Completed cycles (0 for one-shot clips).
    pub cycle: i64,
    /// Time inside the cycle, in `[0, T]` (s).
    pub local_s: f64,
    /// Frame interval: the sample lies between frames `frame` and `frame + 1`.
    pub frame: usize,
    /// Fraction of the way from `frame` to `frame + 1`, in `[0, 1]`.
    pub u: f32,
    /// Whether the time lies outside a one-shot clip (velocities are then zero).
    pub clamped: bool,
}

impl Clip {
    /// Reads a clip file for `skeleton`.
    pub fn load(path: &Path, skeleton: &Skeleton, options: ClipOptions) -> Result<Self, ClipFileError> {
        Ok(Self::from_file(&ClipFile::read(path, skeleton)?, skeleton, options))
    }

    /// Builds a clip from a parsed file (which has already been validated for this skeleton).
    #[must_use]
    pub fn from_file(file: &ClipFile, skeleton: &Skeleton, options: ClipOptions) -> Self {
        let mut times_s = Vec::with_capacity(file.frames.len());
        let mut t = 0.0;
        let mut poses = Vec::with_capacity(file.frames.len());
        for frame in &file.frames {
            times_s.push(t);
            t += frame[0];
            let mut pose = Pose::identity(skeleton.num_joints());
            pose.read_deepmimic(skeleton, &frame[1..]);
            poses.push(pose);
        }
        let name = file
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().trim_start_matches("humanoid3d_").to_owned())
            .unwrap_or_default();
        Self::from_frames(
            name,
            file.loop_mode,
            times_s,
            poses,
            skeleton,
            options,
            file.vel_filter_cutoff_hz,
        )
    }

    /// Builds a clip from poses at increasing times (`times_s[0]` is shifted to 0).
    ///
    /// # Panics
    /// If there are fewer than two frames, the lengths differ, or times do not increase: callers
    /// building clips in code own these invariants (file input is validated by [`ClipFile`]).
    #[must_use]
    pub fn from_frames(
        name: String,
        loop_mode: LoopMode,
        mut times_s: Vec<f64>,
        poses: Vec<Pose>,
        skeleton: &Skeleton,
        options: ClipOptions,
        file_cutoff_hz: Option<f64>,
    ) -> Self {
        assert!(
            poses.len() >= 2 && poses.len() == times_s.len(),
            "a clip needs >= 2 frames with one time each"
        );
        let t0 = times_s[0];
        times_s.iter_mut().for_each(|t| *t -= t0);
        assert!(times_s.windows(2).all(|w| w[1] > w[0]), "frame times must increase");
        let mut velocities = frame_velocities(skeleton, &times_s, &poses);
        let cutoff = match options.velocity_filter {
            VelocityFilter::DeepMimic => Some(file_cutoff_hz.unwrap_or(DEFAULT_VEL_FILTER_CUTOFF_HZ)),
            VelocityFilter::Off => None,
            VelocityFilter::CutoffHz(hz) => Some(hz),
        };
        if let Some(hz) = cutoff {
            filter_velocities(&mut velocities, times_s[1] - times_s[0], hz);
        }
        let mut cycle_offset_m = poses[poses.len() - 1].root_pos_world_m - poses[0].root_pos_world_m;
        if options.cycle_offset == CycleOffset::Horizontal {
            cycle_offset_m.y = 0.0;
        }
        Clip {
            name,
            loop_mode,
            times_s,
            poses,
            velocities,
            cycle_offset_m,
            vel_filter_cutoff_hz: cutoff,
        }
    }

    /// How the clip continues past its end.
    #[must_use]
    pub fn loop_mode(&self) -> LoopMode {
        self.loop_mode
    }

    /// Duration `T` (s): the time of the last frame.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.times_s[self.times_s.len() - 1]
    }

    /// Number of frames.
    #[must_use]
    pub fn num_frames(&self) -> usize {
        self.poses.len()
    }

    /// Time of frame `i` (s).
    #[must_use]
    pub fn frame_time_s(&self, i: usize) -> f64 {
        self.times_s[i]
    }

    /// All frame times (s).
    #[must_use]
    pub fn frame_times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// The pose of frame `i`, as stored (first cycle).
    #[must_use]
    pub fn frame_pose(&self, i: usize) -> &Pose {
        &self.poses[i]
    }

    /// The velocity of frame `i` (filtered if the clip filters).
    #[must_use]
    pub fn frame_velocity(&self, i: usize) -> &PoseVelocity {
        &self.velocities[i]
    }

    /// Root displacement per cycle applied when wrapping (m).
    #[must_use]
    pub fn cycle_offset_m(&self) -> Vec3 {
        self.cycle_offset_m
    }

    /// The rigid motion that carries a wrapping clip's cycle `cycle − 1` on into cycle `cycle`:
    /// `p ↦ rotation · (p − end) + start`, where `end` is the root at the end of cycle `cycle − 1`
    /// (last frame, offset `(cycle − 1)·Δ`) and `start` the root at the start of `cycle` (first
    /// frame, offset `cycle·Δ`), and `rotation` turns about +y by the first frame's heading minus the
    /// last frame's. Applied to positions sampled in cycle `cycle − 1`, it gives where they lie
    /// relative to cycle `cycle` if the motion had carried on without the heading snap or the root
    /// jump at the wrap (both are zero for a clip whose loop closes exactly). Returns
    /// `(rotation, end, start)` (m, clip coordinates). Used to keep the motion term's reference
    /// history continuous across wraps.
    #[must_use]
    pub fn cycle_seam(&self, cycle: i64) -> (glam::Quat, Vec3, Vec3) {
        let (first, last) = (&self.poses[0], &self.poses[self.poses.len() - 1]);
        let turn = crate::math::heading_rad(first.root_rot_world) - crate::math::heading_rad(last.root_rot_world);
        let end = last.root_pos_world_m + self.cycle_offset_m * (cycle - 1) as f32;
        let start = first.root_pos_world_m + self.cycle_offset_m * cycle as f32;
        (glam::Quat::from_rotation_y(turn), end, start)
    }

    /// The velocity filter cutoff in use (Hz), if any.
    #[must_use]
    pub fn vel_filter_cutoff_hz(&self) -> Option<f64> {
        self.vel_filter_cutoff_hz
    }

    /// Phase in `[0, 1)` at time `t_s` (`[0, 1]` for one-shot clips).
    #[must_use]
    pub fn phase(&self, t_s: f64) -> f64 {
        self.locate(t_s).local_s / self.duration_s()
    }

    /// Where time `t_s` falls: cycle, local time, frame interval and fraction.
    #[must_use]
    pub fn locate(&self, t_s: f64) -> ClipTime {
        let dur = self.duration_s();
        let (cycle, local_s, clamped) = match self.loop_mode {
            LoopMode::Wrap => {
                let c = (t_s / dur).floor();
                let local = (t_s - c * dur).clamp(0.0, dur);
                // Rounding can land exactly on T; that is the start of the next cycle.
                if local >= dur {
                    (c as i64 + 1, 0.0, false)
                } else {
                    (c as i64, local, false)
                }
            }
            LoopMode::None => (0, t_s.clamp(0.0, dur), !(0.0..=dur).contains(&t_s)),
        };
        let n = self.times_s.len();
        let frame = (self.times_s.partition_point(|&t| t <= local_s).max(1) - 1).min(n - 2);
        let (t0, t1) = (self.times_s[frame], self.times_s[frame + 1]);
        let u = (((local_s - t0) / (t1 - t0)) as f32).clamp(0.0, 1.0);
        ClipTime {
            cycle,
            local_s,
            frame,
            u,
            clamped,
        }
    }

    /// Samples the pose at `t_s` into `pose` (allocation-free).
    pub fn sample_pose(&self, t_s: f64, skeleton: &Skeleton, pose: &mut Pose) {
        let at = self.locate(t_s);
        self.pose_at(&at, skeleton, pose);
    }

    /// Samples pose and velocity at `t_s` (allocation-free).
    pub fn sample(&self, t_s: f64, skeleton: &Skeleton, pose: &mut Pose, velocity: &mut PoseVelocity) {
        let at = self.locate(t_s);
        self.pose_at(&at, skeleton, pose);
        if at.clamped {
            velocity.set_zero();
            return;
        }
        let (a, b) = (&self.velocities[at.frame], &self.velocities[at.frame + 1]);
        let u = at.u;
        velocity.root_linvel_world_m_per_s = a.root_linvel_world_m_per_s.lerp(b.root_linvel_world_m_per_s, u);
        velocity.root_angvel_world_rad_per_s = a.root_angvel_world_rad_per_s.lerp(b.root_angvel_world_rad_per_s, u);
        for ((out, va), vb) in velocity
            .joint_angvel_local_rad_per_s
            .iter_mut()
            .zip(&a.joint_angvel_local_rad_per_s)
            .zip(&b.joint_angvel_local_rad_per_s)
        {
            *out = va.lerp(*vb, u);
        }
    }

    fn pose_at(&self, at: &ClipTime, skeleton: &Skeleton, pose: &mut Pose) {
        let (a, b) = (&self.poses[at.frame], &self.poses[at.frame + 1]);
        let offset = self.cycle_offset_m * at.cycle as f32;
        if at.u == 0.0 || at.u == 1.0 {
            let src = if at.u == 0.0 { a } else { b };
            pose.root_pos_world_m = src.root_pos_world_m + offset;
            pose.root_rot_world = src.root_rot_world;
            pose.joint_rot_local.copy_from_slice(&src.joint_rot_local);
            return;
        }
        let u = at.u;
        pose.root_pos_world_m = a.root_pos_world_m.lerp(b.root_pos_world_m, u) + offset;
        pose.root_rot_world = slerp_shortest(a.root_rot_world, b.root_rot_world, u);
        for (j, joint) in skeleton.joints.iter().enumerate() {
            pose.joint_rot_local[j] = match joint.kind {
                JointKind::Spherical | JointKind::Revolute => {
                    slerp_shortest(a.joint_rot_local[j], b.joint_rot_local[j], u)
                }
                JointKind::Root | JointKind::Fixed => a.joint_rot_local[j],
            };
        }
    }
}
