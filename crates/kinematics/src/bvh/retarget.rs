//! Retargeting a BVH motion onto humanoid3d by rotations.
//!
//! For every source frame `f` and mapped joint `t` (source joint `s`), the target's **world**
//! rotation is
//!
//! ```text
//! G_t(f) = M · W_s(f) · W_s(rest)⁻¹ · M⁻¹ · Q_t
//! ```
//!
//! - `W_s` is the source joint's world rotation (so unmapped joints in between are folded in), and
//!   `W_s(f)·W_s(rest)⁻¹` is how far it has turned since the rest pose (the offsets with every
//!   rotation channel zero, or a chosen frame such as the T-pose that cgspeed's CMU files carry in
//!   frame 0).
//! - `M` converts axes: it takes the source's up (the coordinate axis nearest the rest pose's
//!   hips-to-neck direction), right (the left-to-right hip line, made level) and forward
//!   (up × right) onto humanoid3d's +y, +z and +x. Y-up and Z-up files alike need no flag.
//! - `Q_t` is the shortest rotation taking humanoid3d's rest bone direction (−y for legs and arms,
//!   +y for the spine and head, +x for the foot) onto the source's rest bone direction, so that the
//!   two rest poses (say a T-pose and humanoid3d's arms-down pose) are aligned bone by bone and twist
//!   is measured from there.
//!
//! Local rotations follow down the tree, `L_t = G_parent⁻¹ · G_t`, with each parent as actually
//! written. Knees and elbows keep the twist of `L_t` about humanoid3d's hinge axis (local z) as a
//! signed angle; the dropped rest of the rotation is reported. Because the child is computed from
//! the parent as written, what a hinge drops does not spill into the ankle or wrist.
//!
//! The root follows the midpoint of the source's hips, scaled by the ratio of leg lengths
//! (humanoid3d's 0.831 m hip-to-ankle against the source's). A capture floor that slopes along the
//! direction of travel is levelled (a line fitted to the lowest body point of the lower frames),
//! and the whole clip is lowered or raised so that its lowest body point over all frames (from the
//! body shapes) touches the ground. It starts at x = z = 0. The result is resampled to a fixed rate (slerp of rotations, linear
//! positions and hinge angles).

use glam::{DQuat, DVec3, Quat, Vec3};

use super::map::JointMap;
use super::parse::Bvh;
use crate::clip_file::{ClipFile, LoopMode};
use crate::fk::WorldPose;
use crate::humanoid3d::joint;
use crate::math::{revolute_angle_rad, revolute_rotation, slerp_shortest};
use crate::pose::Pose;
use crate::skeleton::{JointKind, Skeleton};

/// How to retarget.
#[derive(Clone, Debug, PartialEq)]
pub struct RetargetOptions {
    /// Frame whose pose is the source's rest pose; `None`: the offsets (rotation channels zero,
    /// position channels at their offsets).
    pub rest_frame: Option<usize>,
    /// First source frame of the clip (`--skip`: drop a T-pose frame).
    pub first_frame: usize,
    /// One past the last source frame (`None`: to the end).
    pub end_frame: Option<usize>,
    /// Output frame rate (Hz).
    pub rate_hz: f64,
    /// Loop mode written into the clip.
    pub loop_mode: LoopMode,
}

impl Default for RetargetOptions {
    fn default() -> Self {
        RetargetOptions {
            rest_frame: None,
            first_frame: 0,
            end_frame: None,
            rate_hz: 30.0,
            loop_mode: LoopMode::None,
        }
    }
}

/// What the retargeting did, for the user and the tests.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RetargetReport {
    /// The joint-name family (or "map file").
    pub family: String,
    /// `(target, source joint name)` for every driven joint and tip.
    pub mapping: Vec<(String, String)>,
    /// Source frames used (`first..end`) and the source rate (Hz).
    pub source_frames: (usize, usize),
    /// Source frame rate (Hz).
    pub source_rate_hz: f64,
    /// Frames written, at `rate_hz`.
    pub frames: usize,
    /// Output rate (Hz).
    pub rate_hz: f64,
    /// Metres per source unit (leg-length ratio).
    pub scale_m_per_unit: f64,
    /// Source leg length (hip to ankle, mean of both legs) in source units.
    pub source_leg_length: f64,
    /// The source's up and forward axes (source coordinates) found in its rest pose.
    pub source_up: [f64; 3],
    /// Forward axis.
    pub source_forward: [f64; 3],
    /// Per hinge (knees, elbows): `(name, mean, max)` degrees of rotation the hinge could not keep.
    pub hinge_dropped_deg: Vec<(String, f64, f64)>,
    /// Per hinge: `(name, min, max)` angle written (degrees).
    pub hinge_range_deg: Vec<(String, f64, f64)>,
    /// Slope of the capture floor along the direction of travel that was taken out of the root's
    /// height (m per m; 0 for clips that travel less than 2 m).
    pub floor_slope: f64,
    /// Height added to every frame to put the lowest body point on the ground (m).
    pub ground_shift_m: f64,
    /// Median over frames of the lowest body point after the shift (m): how high the feet float on
    /// a typical frame.
    pub median_lowest_point_m: f64,
    /// Mean and max distance between humanoid3d's mapped joints and the source's joints rebuilt
    /// with humanoid3d's bone lengths (m), over the written frames that fall on a source frame.
    /// The rebuilt source starts at humanoid3d's root for the spine (chest, neck) and at
    /// humanoid3d's hips and shoulders for the limbs (those sit on the root and chest bodies), then
    /// follows the source's bone directions with humanoid3d's lengths, so an error anywhere up a
    /// chain shows at every joint below it.
    pub position_error_m: (f64, f64),
    /// Mean of that distance per humanoid3d joint (m), root first.
    pub position_error_by_joint_m: Vec<(String, f64)>,
}

/// A retargeted clip and its report.
#[derive(Clone, Debug)]
pub struct Retargeted {
    /// The clip (write it with [`ClipFile::to_text`]).
    pub clip: ClipFile,
    /// The poses written, one per frame.
    pub poses: Vec<Pose>,
    /// What was done.
    pub report: RetargetReport,
}

/// Bad options or a skeleton that cannot be retargeted.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct RetargetError {
    /// The BVH file.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

/// Rest bone direction of humanoid3d per target (world frame at its rest pose), and the target
/// (or tip) whose source gives the source's direction.
fn bone(target: &str) -> (DVec3, &'static [&'static str]) {
    match target {
        "chest" => (DVec3::Y, &["neck_base", "neck"]),
        "neck" => (DVec3::Y, &["head_top"]),
        "right_hip" => (DVec3::NEG_Y, &["right_knee"]),
        "right_knee" => (DVec3::NEG_Y, &["right_ankle"]),
        "right_ankle" => (DVec3::X, &["right_toe"]),
        "right_shoulder" => (DVec3::NEG_Y, &["right_elbow"]),
        "right_elbow" => (DVec3::NEG_Y, &["right_wrist"]),
        "left_hip" => (DVec3::NEG_Y, &["left_knee"]),
        "left_knee" => (DVec3::NEG_Y, &["left_ankle"]),
        "left_ankle" => (DVec3::X, &["left_toe"]),
        "left_shoulder" => (DVec3::NEG_Y, &["left_elbow"]),
        "left_elbow" => (DVec3::NEG_Y, &["left_wrist"]),
        _ => (DVec3::ZERO, &[]),
    }
}

/// Joints placed by their parent body's rotation alone (the start of each limb).
const ATTACHED: [&str; 4] = ["right_hip", "left_hip", "right_shoulder", "left_shoulder"];

/// Most frames a clip may have (about 1.9 hours at 30 Hz).
const MAX_FRAMES: usize = 200_000;

/// Farthest the root may be from the origin (m): beyond it, f32 positions lose the millimetres.
const MAX_ROOT_M: f64 = 10_000.0;

/// humanoid3d's 0.421546 + 0.409870 m from hip to ankle.
const TARGET_LEG_M: f64 = 0.421_546 + 0.409_870;

/// Retargets `bvh` (mapped by `map`) onto humanoid3d.
pub fn retarget(
    bvh: &Bvh,
    map: &JointMap,
    skeleton: &Skeleton,
    o: &RetargetOptions,
) -> Result<Retargeted, RetargetError> {
    let err = |message: String| RetargetError {
        path: bvh.path.display().to_string(),
        message,
    };
    let n = bvh.frames.len();
    let end = o.end_frame.unwrap_or(n);
    if end > n || end.checked_sub(o.first_frame).is_none_or(|k| k < 2) {
        return Err(err(format!(
            "frames {}..{end}: expected at least 2 frames within the file's {n}",
            o.first_frame
        )));
    }
    if let Some(r) = o.rest_frame.filter(|&r| r >= n) {
        return Err(err(format!("rest frame {r}: the file has frames 0..{n}")));
    }
    if !(o.rate_hz.is_finite() && o.rate_hz >= 1.0 && o.rate_hz <= 1000.0) {
        return Err(err(format!("rate: expected 1 to 1000 Hz, found {}", o.rate_hz)));
    }
    if skeleton.joints.len() != 15 || skeleton.joints[joint::RIGHT_KNEE.0].kind != JointKind::Revolute {
        return Err(err(
            "the importer writes humanoid3d clips; this skeleton is not humanoid3d".into(),
        ));
    }
    let src = |t: &str| map.source(t).expect("every target is mapped");

    // ── Rest pose: body axes, M, bone directions, leg length ─────────────────────────────────────
    let offsets = bvh.rest_values();
    let rest_values = o.rest_frame.map_or(&offsets, |r| &bvh.frames[r]);
    let (mut rest_rot, mut rest_pos) = (Vec::new(), Vec::new());
    bvh.world_transforms(rest_values, &mut rest_rot, &mut rest_pos);
    let p = |t: &str| rest_pos[src(t)];
    let leg = |h: &str, k: &str, a: &str| (p(k) - p(h)).length() + (p(a) - p(k)).length();
    let source_leg = 0.5 * (leg("right_hip", "right_knee", "right_ankle") + leg("left_hip", "left_knee", "left_ankle"));
    if source_leg.is_nan() || source_leg <= 0.0 {
        return Err(err(
            "the legs have no length in the rest pose (hip, knee and ankle coincide)".into(),
        ));
    }
    let eps = 1e-4 * source_leg;
    let right_raw = p("right_hip") - p("left_hip");
    let hip_mid_rest = 0.5 * (p("right_hip") + p("left_hip"));
    let up_raw = p("neck") - hip_mid_rest;
    if right_raw.length() < eps || up_raw.length() < eps {
        return Err(err(
            "cannot find the body's axes in the rest pose: the hips or the spine have no width".into(),
        ));
    }
    // World up is the coordinate axis nearest the rest pose's hips-to-neck direction (a rest pose
    // may lean, but the ground is level in the file's axes); right is the hip line made level.
    let up = [DVec3::X, DVec3::Y, DVec3::Z, DVec3::NEG_X, DVec3::NEG_Y, DVec3::NEG_Z]
        .into_iter()
        .max_by(|a, b| a.dot(up_raw).total_cmp(&b.dot(up_raw)))
        .expect("six axes");
    let right_level = right_raw - up * right_raw.dot(up);
    if right_level.length() < eps {
        return Err(err(
            "the hips are stacked vertically in the rest pose: no left-right axis".into(),
        ));
    }
    let right = right_level.normalize();
    let forward = up.cross(right);
    // M: source (forward, up, right) → target (x, y, z).
    let m = DQuat::from_mat3(&glam::DMat3::from_cols(forward, up, right).transpose());
    let m_inv = m.conjugate();
    let mut q_align = [DQuat::IDENTITY; 15];
    for (t, s) in &map.joints {
        let (d_target, ends) = bone(t);
        if d_target == DVec3::ZERO {
            continue;
        }
        let end_pos = ends
            .iter()
            .filter_map(|e| map.source(e))
            .map(|e| rest_pos[e])
            .find(|q| (*q - rest_pos[*s]).length() > eps)
            .or_else(|| {
                bvh.joints[*s]
                    .end_site
                    .map(|tip| rest_pos[*s] + rest_rot[*s] * tip)
                    .filter(|q| (*q - rest_pos[*s]).length() > eps)
            })
            .or_else(|| {
                bvh.children(*s)
                    .map(|c| rest_pos[c])
                    .find(|q| (*q - rest_pos[*s]).length() > eps)
            })
            .ok_or_else(|| {
                err(format!(
                    "{t}: its joint {:?} has no bone to point along",
                    bvh.joints[*s].name
                ))
            })?;
        let mut d_source = m * (end_pos - rest_pos[*s]);
        if d_target == DVec3::X {
            d_source.y = 0.0; // the rest foot is taken as flat: only its heading counts
        }
        if d_source.length() < eps {
            return Err(err(format!(
                "{t}: its bone points straight up or down in the rest pose"
            )));
        }
        let ti = target_index(t);
        q_align[ti] = DQuat::from_rotation_arc(d_target, d_source.normalize());
    }
    let scale = TARGET_LEG_M / source_leg;

    // ── Every used source frame → a humanoid3d pose ──────────────────────────────────────────────
    let (mut rot, mut pos) = (Vec::new(), Vec::new());
    let mut poses = Vec::with_capacity(end - o.first_frame);
    let mut dropped: Vec<Vec<f64>> = vec![Vec::new(); 4];
    let hinges = [
        joint::RIGHT_KNEE,
        joint::RIGHT_ELBOW,
        joint::LEFT_KNEE,
        joint::LEFT_ELBOW,
    ];
    for f in o.first_frame..end {
        bvh.world_transforms(&bvh.frames[f], &mut rot, &mut pos);
        let desired = |t: &str| -> DQuat {
            let s = src(t);
            (m * rot[s] * rest_rot[s].conjugate() * m_inv * q_align[target_index(t)]).normalize()
        };
        let mut pose = Pose::identity(15);
        let mut world = [DQuat::IDENTITY; 15];
        for (j, jt) in skeleton.joints.iter().enumerate() {
            let name = jt.name.as_str();
            match jt.kind {
                JointKind::Root => {
                    world[j] = desired("root");
                    pose.root_rot_world = to_f32(world[j]);
                    let hip_mid = 0.5 * (pos[src("right_hip")] + pos[src("left_hip")]);
                    let p = m * hip_mid * scale;
                    if !(p.is_finite() && p.length() <= MAX_ROOT_M) {
                        return Err(err(format!(
                            "frame {f}: the hips are {:.3e} m from the origin once scaled ({scale:.4} m per unit); \
                             expected within {MAX_ROOT_M} m",
                            p.length()
                        )));
                    }
                    pose.root_pos_world_m = Vec3::new(p.x as f32, p.y as f32, p.z as f32);
                }
                JointKind::Fixed => {
                    world[j] = world[jt.parent.expect("fixed joints have parents").0];
                }
                kind => {
                    let parent = world[jt.parent.expect("non-root joints have parents").0];
                    let local = (parent.conjugate() * desired(name)).normalize();
                    let (local, written) = if kind == JointKind::Revolute {
                        let angle = revolute_angle_rad(to_f32(local));
                        let hinge = DQuat::from_rotation_z(f64::from(angle));
                        let k = hinges.iter().position(|h| h.0 == j).expect("humanoid3d's hinges");
                        let rest = (local * hinge.conjugate()).normalize();
                        dropped[k].push((2.0 * rest.w.abs().min(1.0).acos()).to_degrees());
                        (hinge, revolute_rotation(angle))
                    } else {
                        (local, to_f32(local))
                    };
                    world[j] = (parent * local).normalize();
                    pose.joint_rot_local[j] = written;
                }
            }
        }
        if let Some(j) =
            (0..15).find(|&j| !pose.joint_rot_local[j].is_finite() || (j == 0 && !pose.root_rot_world.is_finite()))
        {
            return Err(err(format!(
                "frame {f}: the rotation of {} is not a number (degenerate source rotations or rest pose)",
                skeleton.joints[j].name
            )));
        }
        poses.push(pose);
    }

    // ── Resample ─────────────────────────────────────────────────────────────────────────────────
    let duration_s = (end - o.first_frame - 1) as f64 * bvh.frame_time_s;
    let count_f = (duration_s * o.rate_hz + 1e-9).floor() + 1.0;
    if count_f > MAX_FRAMES as f64 {
        return Err(err(format!(
            "{duration_s:.0} s at {} Hz would be {count_f:.0} frames; at most {MAX_FRAMES} are written (trim with --skip / --end)",
            o.rate_hz
        )));
    }
    let count = count_f as usize;
    let mut out: Vec<Pose> = (0..count)
        .map(|k| {
            let u = k as f64 / o.rate_hz / bvh.frame_time_s;
            let i = (u.floor() as usize).min(poses.len() - 1);
            let w = (u - i as f64).clamp(0.0, 1.0) as f32;
            let (a, b) = (&poses[i], &poses[(i + 1).min(poses.len() - 1)]);
            lerp_pose(a, b, w, skeleton)
        })
        .collect();

    // ── Level floor, ground and start position ──────────────────────────────────────────────────
    let mut world = WorldPose::new(skeleton);
    let lowest_of = |out: &[Pose], world: &mut WorldPose| -> Vec<f64> {
        out.iter()
            .map(|pose| {
                world.update_positions(pose);
                f64::from(world.lowest_point_m(skeleton))
            })
            .collect()
    };
    let mut lowest = lowest_of(&out, &mut world);
    // A capture floor that is not level in the file's axes (a few cm over a walk's length is
    // common) shows as the lowest body point drifting along the direction of travel. Fit
    // `h = a + b·s` (s: root position along the travel) to the frames at or below a first fit, and
    // take the slope out of the root's height, when the clip travels at least 2 m (over a single
    // gait cycle the lowest point's rise and fall within the cycle would pass for a slope).
    let first_xz = glam::Vec2::new(out[0].root_pos_world_m.x, out[0].root_pos_world_m.z);
    let last = out[out.len() - 1].root_pos_world_m;
    let travel = glam::Vec2::new(last.x, last.z) - first_xz;
    let mut floor_slope = 0.0;
    if travel.length() >= 2.0 {
        let dir = travel.normalize();
        let s: Vec<f64> = out
            .iter()
            .map(|p| f64::from((glam::Vec2::new(p.root_pos_world_m.x, p.root_pos_world_m.z) - first_xz).dot(dir)))
            .collect();
        let fit = |keep: &dyn Fn(usize) -> bool| -> Option<(f64, f64)> {
            let idx: Vec<usize> = (0..s.len()).filter(|&i| keep(i)).collect();
            let n = idx.len() as f64;
            if n < 2.0 {
                return None;
            }
            let (ms, mh) = (
                idx.iter().map(|&i| s[i]).sum::<f64>() / n,
                idx.iter().map(|&i| lowest[i]).sum::<f64>() / n,
            );
            let sxx: f64 = idx.iter().map(|&i| (s[i] - ms).powi(2)).sum();
            let sxh: f64 = idx.iter().map(|&i| (s[i] - ms) * (lowest[i] - mh)).sum();
            (sxx > 1e-9).then(|| (mh - sxh / sxx * ms, sxh / sxx))
        };
        if let Some((a, b)) = fit(&|_| true) {
            let (_, b2) = fit(&|i| lowest[i] <= a + b * s[i]).unwrap_or((a, b));
            floor_slope = b2;
            for (p, si) in out.iter_mut().zip(&s) {
                p.root_pos_world_m.y -= (b2 * si) as f32;
            }
            lowest = lowest_of(&out, &mut world);
        }
    }
    let shift = -lowest.iter().copied().fold(f64::INFINITY, f64::min);
    let start = out[0].root_pos_world_m;
    for pose in &mut out {
        pose.root_pos_world_m.x -= start.x;
        pose.root_pos_world_m.z -= start.z;
        pose.root_pos_world_m.y += shift as f32;
    }
    for l in &mut lowest {
        *l += shift;
    }
    lowest.sort_by(f64::total_cmp);
    let median_lowest = lowest[lowest.len() / 2];

    // ── Position error against the source rebuilt with humanoid3d's bone lengths ──────────────────
    let (mut err_sum, mut err_max, mut err_n) = (0.0_f64, 0.0_f64, 0usize);
    let mut err_joint = [0.0_f64; 15];
    let mut err_frames = 0usize;
    for (k, pose) in out.iter().enumerate() {
        let t_s = k as f64 / o.rate_hz;
        let f = (o.first_frame + (t_s / bvh.frame_time_s).round() as usize).min(end - 1);
        if ((f - o.first_frame) as f64 * bvh.frame_time_s - t_s).abs() > 0.05 * bvh.frame_time_s {
            continue; // only output frames that fall on a source frame
        }
        bvh.world_transforms(&bvh.frames[f], &mut rot, &mut pos);
        world.update_positions(pose);
        err_frames += 1;
        let mut rebuilt = [DVec3::ZERO; 15];
        let root = world.joint_pos_world_m[0];
        rebuilt[0] = DVec3::new(f64::from(root.x), f64::from(root.y), f64::from(root.z));
        let hip_mid = 0.5 * (pos[src("right_hip")] + pos[src("left_hip")]);
        for (j, jt) in skeleton.joints.iter().enumerate().skip(1) {
            let parent = jt.parent.expect("non-root").0;
            let from = if parent == 0 {
                hip_mid
            } else {
                pos[src(&skeleton.joints[parent].name)]
            };
            let got = world.joint_pos_world_m[j];
            let got = DVec3::new(f64::from(got.x), f64::from(got.y), f64::from(got.z));
            if ATTACHED.contains(&jt.name.as_str()) {
                // Rigidly attached to the root or chest: where it sits follows from its parent's
                // rotation and humanoid3d's build, not from a bone of its own. Its limb is rebuilt
                // from where humanoid3d has it.
                rebuilt[j] = got;
                continue;
            }
            let d = m * (pos[src(&jt.name)] - from);
            let len = f64::from(jt.attach_m.length());
            rebuilt[j] = rebuilt[parent]
                + if d.length() > eps {
                    d.normalize() * len
                } else {
                    DVec3::ZERO
                };
            let e = (got - rebuilt[j]).length();
            err_sum += e;
            err_joint[j] += e;
            err_max = err_max.max(e);
            err_n += 1;
        }
    }

    // ── The clip ─────────────────────────────────────────────────────────────────────────────────
    let dt = 1.0 / o.rate_hz;
    let mut frames = Vec::with_capacity(out.len());
    let mut values = Vec::new();
    for (k, pose) in out.iter().enumerate() {
        pose.write_deepmimic(skeleton, &mut values);
        let mut frame = Vec::with_capacity(values.len() + 1);
        frame.push(if k + 1 == out.len() { 0.0 } else { dt });
        frame.extend(values.iter().map(|v| (v * 1e6).round() / 1e6));
        frames.push(frame);
    }
    let names = ["right_knee", "right_elbow", "left_knee", "left_elbow"];
    let hinge_dropped_deg = names
        .iter()
        .zip(&dropped)
        .map(|(name, d)| {
            let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
            ((*name).to_owned(), mean, d.iter().copied().fold(0.0, f64::max))
        })
        .collect();
    let hinge_range_deg = names
        .iter()
        .zip(hinges)
        .map(|(name, h)| {
            let angles = out
                .iter()
                .map(|p| f64::from(revolute_angle_rad(p.joint_rot_local[h.0])).to_degrees());
            let (lo, hi) = angles.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| (lo.min(a), hi.max(a)));
            ((*name).to_owned(), lo, hi)
        })
        .collect();
    let report = RetargetReport {
        family: map.family.clone(),
        mapping: map
            .joints
            .iter()
            .chain(&map.tips)
            .map(|(t, s)| ((*t).to_owned(), bvh.joints[*s].name.clone()))
            .collect(),
        source_frames: (o.first_frame, end),
        source_rate_hz: 1.0 / bvh.frame_time_s,
        frames: out.len(),
        rate_hz: o.rate_hz,
        scale_m_per_unit: scale,
        source_leg_length: source_leg,
        source_up: up.to_array(),
        source_forward: forward.to_array(),
        hinge_dropped_deg,
        hinge_range_deg,
        floor_slope,
        ground_shift_m: shift,
        median_lowest_point_m: median_lowest,
        position_error_m: (err_sum / err_n.max(1) as f64, err_max),
        position_error_by_joint_m: skeleton
            .joints
            .iter()
            .zip(err_joint)
            .map(|(j, e)| (j.name.clone(), e / err_frames.max(1) as f64))
            .collect(),
    };
    let clip = ClipFile {
        path: bvh.path.with_extension("txt"),
        loop_mode: o.loop_mode,
        vel_filter_cutoff_hz: None,
        frames,
    };
    Ok(Retargeted {
        clip,
        poses: out,
        report,
    })
}

fn target_index(t: &str) -> usize {
    JointMap::TARGETS
        .iter()
        .position(|x| *x == t)
        .expect("a humanoid3d target")
}

fn to_f32(q: DQuat) -> Quat {
    Quat::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize()
}

fn lerp_pose(a: &Pose, b: &Pose, w: f32, skeleton: &Skeleton) -> Pose {
    let mut p = a.clone();
    p.root_pos_world_m = a.root_pos_world_m.lerp(b.root_pos_world_m, w);
    p.root_rot_world = slerp_shortest(a.root_rot_world, b.root_rot_world, w);
    for (j, jt) in skeleton.joints.iter().enumerate() {
        p.joint_rot_local[j] = match jt.kind {
            JointKind::Revolute => {
                let (x, y) = (
                    revolute_angle_rad(a.joint_rot_local[j]),
                    revolute_angle_rad(b.joint_rot_local[j]),
                );
                revolute_rotation(x + (y - x) * w)
            }
            JointKind::Spherical => slerp_shortest(a.joint_rot_local[j], b.joint_rot_local[j], w),
            _ => a.joint_rot_local[j],
        };
    }
    p
}
