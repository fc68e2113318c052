//! The clip checker: what a user wants to know about a clip before training on it.
//!
//! [`check_clip`] reports frame timing, quaternion normalisation, ground penetration (lowest body
//! point per frame, from the skeleton's shapes), per-cycle root and heading drift, and whether the
//! loop closes smoothly. Malformed files never get this far: [`crate::ClipFile`] rejects them with
//! the file, frame and column.

use serde::Serialize;

use crate::clip::{Clip, ClipOptions};
use crate::clip_file::{ClipFile, LoopMode, quaternion_columns};
use crate::fk::WorldPose;
use crate::math::{angle_between, heading_rad};
use crate::skeleton::{JointKind, Skeleton};

/// A frame whose duration differs from the clip's median frame duration by more than 1 %.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct IrregularFrame {
    /// Frame index.
    pub frame: usize,
    /// Its duration (s).
    pub duration_s: f64,
}

/// The quaternion furthest from unit norm.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct WorstQuaternion {
    /// Frame index.
    pub frame: usize,
    /// First column of the quaternion in the frame.
    pub column: usize,
    /// Whose rotation.
    pub joint: String,
    /// Its norm as written.
    pub norm: f64,
}

/// Everything [`check_clip`] measures.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ClipReport {
    /// The file.
    pub path: String,
    /// Loop mode.
    pub loop_mode: LoopMode,
    /// Number of frames.
    pub frames: usize,
    /// Duration `T` (s).
    pub duration_s: f64,
    /// Median frame duration (s), excluding the unused last one.
    pub median_frame_s: f64,
    /// Shortest and longest frame duration (s), excluding the last one.
    pub frame_s_range: [f64; 2],
    /// Frames whose duration is off the median by more than 1 %.
    pub irregular_frames: Vec<IrregularFrame>,
    /// Last frame's duration as written (DeepMimic ignores it).
    pub last_frame_duration_s: f64,
    /// Quaternions whose norm differs from 1 by more than 1e-3 (they are normalised on load).
    pub non_unit_quaternions: usize,
    /// The worst of them, if any.
    pub worst_quaternion: Option<WorstQuaternion>,
    /// Lowest body point per frame (m, world y; negative = inside the ground).
    pub lowest_point_per_frame_m: Vec<f32>,
    /// Minimum of `lowest_point_per_frame_m` and its frame.
    pub lowest_point_m: (f32, usize),
    /// Frames with any body more than 1 mm inside the ground.
    pub frames_below_ground: usize,
    /// Root displacement from first to last frame (m): the per-cycle offset of a wrapping clip.
    pub root_drift_per_cycle_m: [f32; 3],
    /// Heading change from first to last frame (rad): the yaw snap at each wrap.
    pub heading_drift_per_cycle_rad: f32,
    /// Largest joint-rotation gap between the last and the first frame (rad), root rotation
    /// excluding heading included.
    pub loop_pose_gap_rad: f32,
    /// Joint with that gap.
    pub loop_pose_gap_joint: String,
    /// Vertical root gap between last and first frame (m).
    pub loop_height_gap_m: f32,
    /// Largest jump in joint angular velocity across the wrap (rad/s), next to the largest jump
    /// between any two consecutive frames inside the clip, for scale.
    pub loop_velocity_jump_rad_per_s: f32,
    /// Largest frame-to-frame velocity jump inside the clip (rad/s).
    pub max_inner_velocity_jump_rad_per_s: f32,
    /// Whether a wrapping clip closes smoothly (pose gap < 0.1 rad, height gap < 2 cm, and the
    /// velocity jump across the wrap no larger than the largest jump inside the clip).
    pub loop_closes_smoothly: bool,
    /// Human-readable warnings.
    pub warnings: Vec<String>,
}

/// Checks a parsed clip file against `skeleton`.
#[must_use]
pub fn check_clip(file: &ClipFile, skeleton: &Skeleton) -> ClipReport {
    let clip = Clip::from_file(
        file,
        skeleton,
        ClipOptions {
            velocity_filter: crate::VelocityFilter::Off,
            ..ClipOptions::default()
        },
    );
    let n = file.frames.len();
    let durations: Vec<f64> = file.frames[..n - 1].iter().map(|f| f[0]).collect();
    let mut sorted = durations.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let irregular_frames: Vec<IrregularFrame> = durations
        .iter()
        .enumerate()
        .filter(|(_, d)| ((**d - median) / median).abs() > 0.01)
        .map(|(frame, &duration_s)| IrregularFrame { frame, duration_s })
        .collect();
    let frame_s_range = [sorted[0], sorted[sorted.len() - 1]];

    let mut non_unit = 0;
    let mut worst: Option<WorstQuaternion> = None;
    for (f, frame) in file.frames.iter().enumerate() {
        for (c, joint) in quaternion_columns(skeleton) {
            let norm = frame[c..c + 4].iter().map(|x| x * x).sum::<f64>().sqrt();
            if (norm - 1.0).abs() > 1e-3 {
                non_unit += 1;
            }
            if worst.as_ref().is_none_or(|w| (norm - 1.0).abs() > (w.norm - 1.0).abs()) {
                worst = Some(WorstQuaternion {
                    frame: f,
                    column: c,
                    joint,
                    norm,
                });
            }
        }
    }
    let worst_quaternion = worst.filter(|w| (w.norm - 1.0).abs() > 1e-3);

    let mut world = WorldPose::new(skeleton);
    let mut lowest = Vec::with_capacity(n);
    for i in 0..n {
        world.update_positions(clip.frame_pose(i));
        lowest.push(world.lowest_point_m(skeleton));
    }
    let (low_frame, low) = lowest
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0));
    let below = lowest.iter().filter(|&&y| y < -1e-3).count();

    let (first, last) = (clip.frame_pose(0), clip.frame_pose(n - 1));
    let drift = last.root_pos_world_m - first.root_pos_world_m;
    let h0 = heading_rad(first.root_rot_world);
    let h1 = heading_rad(last.root_rot_world);
    let heading_drift = wrap_pi(h1 - h0);
    // Root tilt gap with the heading drift taken out, then every joint.
    let unyawed = crate::math::heading_rotation(-heading_drift) * last.root_rot_world;
    let mut gap = (angle_between(first.root_rot_world, unyawed), "root".to_owned());
    for (j, joint) in skeleton.joints.iter().enumerate() {
        if joint.kind.is_actuated() {
            let g = angle_between(first.joint_rot_local[j], last.joint_rot_local[j]);
            if g > gap.0 {
                gap = (g, joint.name.clone());
            }
        }
    }
    let height_gap = drift.y;

    let jump = |a: &crate::PoseVelocity, b: &crate::PoseVelocity| {
        skeleton
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.kind != JointKind::Fixed && j.kind != JointKind::Root)
            .map(|(i, _)| (a.joint_angvel_local_rad_per_s[i] - b.joint_angvel_local_rad_per_s[i]).length())
            .fold(0.0_f32, f32::max)
    };
    // Frame n-1 copies n-2's velocity; compare the last real difference with the first.
    let loop_jump = jump(clip.frame_velocity(n - 2), clip.frame_velocity(0));
    let inner_jump = (0..n.saturating_sub(2))
        .map(|i| jump(clip.frame_velocity(i), clip.frame_velocity(i + 1)))
        .fold(0.0_f32, f32::max);
    let smooth = gap.0 < 0.1 && height_gap.abs() < 0.02 && loop_jump <= inner_jump.max(1e-3) * 1.0001;

    let mut warnings = Vec::new();
    if !irregular_frames.is_empty() {
        warnings.push(format!(
            "frame durations vary (median {median:.6} s, range {:.6}..{:.6} s)",
            frame_s_range[0], frame_s_range[1]
        ));
    }
    if non_unit > 0 {
        warnings.push(format!(
            "{non_unit} quaternion(s) are not unit length (normalised on load)"
        ));
    }
    if below > 0 {
        warnings.push(format!(
            "{below} frame(s) put a body more than 1 mm into the ground (lowest {:.4} m at frame {low_frame})",
            low
        ));
    }
    if file.loop_mode == LoopMode::Wrap {
        if heading_drift.abs() > 0.05 {
            warnings.push(format!(
                "heading drifts {heading_drift:.3} rad per cycle; the reference snaps back at each wrap"
            ));
        }
        if height_gap.abs() > 0.01 {
            warnings.push(format!("root height differs by {height_gap:.3} m between last and first frame (zeroed in the cycle offset by default)"));
        }
        if !smooth {
            warnings.push(format!(
                "loop does not close smoothly: pose gap {:.3} rad at {}, height gap {height_gap:.3} m, velocity jump {loop_jump:.2} rad/s (largest inside the clip {inner_jump:.2})",
                gap.0, gap.1
            ));
        }
    }

    ClipReport {
        path: file.path.display().to_string(),
        loop_mode: file.loop_mode,
        frames: n,
        duration_s: clip.duration_s(),
        median_frame_s: median,
        frame_s_range,
        irregular_frames,
        last_frame_duration_s: file.frames[n - 1][0],
        non_unit_quaternions: non_unit,
        worst_quaternion,
        lowest_point_per_frame_m: lowest.clone(),
        lowest_point_m: (low, low_frame),
        frames_below_ground: below,
        root_drift_per_cycle_m: drift.to_array(),
        heading_drift_per_cycle_rad: heading_drift,
        loop_pose_gap_rad: gap.0,
        loop_pose_gap_joint: gap.1,
        loop_height_gap_m: height_gap,
        loop_velocity_jump_rad_per_s: loop_jump,
        max_inner_velocity_jump_rad_per_s: inner_jump,
        loop_closes_smoothly: smooth,
        warnings,
    }
}

fn wrap_pi(a: f32) -> f32 {
    let two_pi = std::f32::consts::TAU;
    let mut a = a % two_pi;
    if a > std::f32::consts::PI {
        a -= two_pi;
    } else if a < -std::f32::consts::PI {
        a += two_pi;
    }
    a
}

impl ClipReport {
    /// The report as a short human-readable text.
    #[must_use]
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.path);
        let _ = writeln!(s, "  loop mode            {:?}", self.loop_mode);
        let _ = writeln!(s, "  frames               {}", self.frames);
        let _ = writeln!(s, "  duration             {:.4} s", self.duration_s);
        let _ = writeln!(
            s,
            "  frame duration       median {:.6} s, range {:.6}..{:.6} s, {} irregular",
            self.median_frame_s,
            self.frame_s_range[0],
            self.frame_s_range[1],
            self.irregular_frames.len()
        );
        let _ = writeln!(s, "  non-unit quaternions {}", self.non_unit_quaternions);
        if let Some(w) = &self.worst_quaternion {
            let _ = writeln!(
                s,
                "    worst              frame {}, column {} ({}): norm {:.6}",
                w.frame, w.column, w.joint, w.norm
            );
        }
        let _ = writeln!(
            s,
            "  lowest body point    {:.4} m at frame {} ({} frame(s) more than 1 mm below ground)",
            self.lowest_point_m.0, self.lowest_point_m.1, self.frames_below_ground
        );
        let d = self.root_drift_per_cycle_m;
        let _ = writeln!(s, "  root drift / cycle   ({:.3}, {:.3}, {:.3}) m", d[0], d[1], d[2]);
        let _ = writeln!(s, "  heading drift / cycle {:.4} rad", self.heading_drift_per_cycle_rad);
        let _ = writeln!(
            s,
            "  loop closure         pose gap {:.4} rad ({}), height gap {:.4} m, velocity jump {:.2} rad/s (inner max {:.2})",
            self.loop_pose_gap_rad,
            self.loop_pose_gap_joint,
            self.loop_height_gap_m,
            self.loop_velocity_jump_rad_per_s,
            self.max_inner_velocity_jump_rad_per_s
        );
        if self.loop_mode == LoopMode::Wrap {
            let _ = writeln!(
                s,
                "  loop closes smoothly {}",
                if self.loop_closes_smoothly { "yes" } else { "no" }
            );
        }
        if self.warnings.is_empty() {
            let _ = writeln!(s, "  no warnings");
        } else {
            for w in &self.warnings {
                let _ = writeln!(s, "  warning: {w}");
            }
        }
        s
    }
}
