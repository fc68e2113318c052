//! Frame-by-frame comparison of two clips: A plays the character, B the reference.
//!
//! Both are sampled at B's frame times (A with its own loop mode), with velocities from the clips.
//! Every reward term, `L_P`, `L_R` and `L_M` is computed per frame; the motion term and `L_M` start
//! once `T` seconds of B have passed.

use kinematics::{CharacterState, Clip, Skeleton};
use serde::Serialize;

use crate::imitation::{ImitationReward, RewardTerms};
use crate::metrics::{keypoint_loss, rotation_loss};
use crate::motion_encoding::MotionEncodingError;

/// One frame of a comparison.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FrameComparison {
    /// B's frame index.
    pub frame: usize,
    /// Its time (s).
    pub time_s: f64,
    /// Every term and loss at this frame.
    #[serde(flatten)]
    pub terms: ComparedTerms,
}

/// Reward terms and losses of a comparison, for one frame or as means over frames (`motion` and
/// `lm` are `null` where the motion term is inactive, before `t >= T`; means take the active frames).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ComparedTerms {
    /// Pose reward.
    pub pose: f32,
    /// Velocity reward.
    pub velocity: f32,
    /// End-effector reward.
    pub end_effector: f32,
    /// Root reward.
    pub root: f32,
    /// COM reward.
    pub com: f32,
    /// Motion reward.
    pub motion: Option<f32>,
    /// Total reward.
    pub total: f32,
    /// `L_P` (m).
    pub lp: f32,
    /// `L_R` (rad).
    pub lr: f32,
    /// `L_M` (m).
    pub lm: Option<f32>,
}

/// A whole comparison.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Comparison {
    /// The character clip.
    pub a: String,
    /// The reference clip.
    pub b: String,
    /// Motion window `T` (s).
    pub window_s: f64,
    /// Means over frames.
    pub mean: ComparedTerms,
    /// Every frame.
    pub per_frame: Vec<FrameComparison>,
}

/// Compares clip `a` (character) against `b` (reference) at `b`'s frame times.
pub fn compare_clips(
    skeleton: &Skeleton,
    reward: &ImitationReward,
    a: &Clip,
    b: &Clip,
) -> Result<Comparison, MotionEncodingError> {
    let times = b.frame_times_s();
    let min_dt = times.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    let mut history = reward.motion_history(min_dt);
    let mut sa = CharacterState::new(skeleton);
    let mut sb = CharacterState::new(skeleton);
    let mut per_frame = Vec::with_capacity(times.len());
    for (frame, &t) in times.iter().enumerate() {
        sa.set_from_clip(a, t, skeleton);
        sb.set_from_clip(b, t, skeleton);
        let terms: RewardTerms = reward.step(&mut history, t, &sa, &sb)?;
        per_frame.push(FrameComparison {
            frame,
            time_s: t,
            terms: ComparedTerms {
                pose: terms.pose,
                velocity: terms.velocity,
                end_effector: terms.end_effector,
                root: terms.root,
                com: terms.com,
                motion: terms.motion,
                total: terms.total,
                lp: keypoint_loss(&sa, &sb, &reward.motion().keypoints),
                lr: rotation_loss(&sa, &sb, skeleton),
                lm: terms.errors.motion.map(|m| m.l_m),
            },
        });
    }
    let n = per_frame.len() as f32;
    let mean = |f: fn(&ComparedTerms) -> f32| per_frame.iter().map(|p| f(&p.terms)).sum::<f32>() / n;
    let mean_opt = |f: fn(&ComparedTerms) -> Option<f32>| {
        let v: Vec<f32> = per_frame.iter().filter_map(|p| f(&p.terms)).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32)
    };
    let mean = ComparedTerms {
        pose: mean(|f| f.pose),
        velocity: mean(|f| f.velocity),
        end_effector: mean(|f| f.end_effector),
        root: mean(|f| f.root),
        com: mean(|f| f.com),
        motion: mean_opt(|f| f.motion),
        total: mean(|f| f.total),
        lp: mean(|f| f.lp),
        lr: mean(|f| f.lr),
        lm: mean_opt(|f| f.lm),
    };
    Ok(Comparison {
        a: a.name.clone(),
        b: b.name.clone(),
        window_s: reward.config().motion.window_s,
        mean,
        per_frame,
    })
}

impl Comparison {
    /// A readable table of the means.
    #[must_use]
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let m = &self.mean;
        let opt = |v: Option<f32>| v.map_or("   (inactive)".to_owned(), |x| format!("{x:>13.4}"));
        let mut s = String::new();
        let _ = writeln!(
            s,
            "A (character): {}   B (reference): {}   frames: {}   window T: {} s",
            self.a,
            self.b,
            self.per_frame.len(),
            self.window_s
        );
        let _ = writeln!(s, "{:<14} {:>13}", "term", "mean");
        for (name, v) in [
            ("pose", m.pose),
            ("velocity", m.velocity),
            ("end_effector", m.end_effector),
            ("root", m.root),
            ("com", m.com),
        ] {
            let _ = writeln!(s, "{name:<14} {v:>13.4}");
        }
        let _ = writeln!(s, "{:<14} {}", "motion", opt(m.motion));
        let _ = writeln!(s, "{:<14} {:>13.4}", "total", m.total);
        let _ = writeln!(s, "{:<14} {:>13.4}   (m)", "L_P", m.lp);
        let _ = writeln!(s, "{:<14} {:>13.4}   (rad)", "L_R", m.lr);
        let _ = writeln!(s, "{:<14} {}   (m)", "L_M", opt(m.lm));
        s
    }
}
