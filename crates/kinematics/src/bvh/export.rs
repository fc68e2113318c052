//! humanoid3d poses written as BVH (metres, Y up, `Zrotation Yrotation Xrotation`), named in the
//! CMU family so that [`super::JointMap::detect`] maps them back: for looking at a clip in any BVH
//! tool, and for the importer's round-trip test.
//!
//! The rest pose (all channels zero) is humanoid3d's: limbs straight down, facing +x. Knees and
//! elbows are written as their rotation about z; the wrists as channel-less joints with an End
//! Site; the toes and the top of the head as End Sites.

use std::fmt::Write;

use glam::{EulerRot, Quat, Vec3};

use crate::humanoid3d::joint;
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// `(humanoid3d joint, BVH name, End Site offset in m)` in the order the hierarchy is written
/// (depth first, children in this order).
const ORDER: [(usize, &str, Option<[f32; 3]>); 15] = [
    (joint::ROOT.0, "Hips", None),
    (joint::CHEST.0, "Spine1", None),
    (joint::NECK.0, "Head", Some([0.0, 0.2, 0.0])),
    (joint::RIGHT_SHOULDER.0, "RightArm", None),
    (joint::RIGHT_ELBOW.0, "RightForeArm", None),
    (joint::RIGHT_WRIST.0, "RightHand", Some([0.0, -0.08, 0.0])),
    (joint::LEFT_SHOULDER.0, "LeftArm", None),
    (joint::LEFT_ELBOW.0, "LeftForeArm", None),
    (joint::LEFT_WRIST.0, "LeftHand", Some([0.0, -0.08, 0.0])),
    (joint::RIGHT_HIP.0, "RightUpLeg", None),
    (joint::RIGHT_KNEE.0, "RightLeg", None),
    (joint::RIGHT_ANKLE.0, "RightFoot", Some([0.15, -0.05, 0.0])),
    (joint::LEFT_HIP.0, "LeftUpLeg", None),
    (joint::LEFT_KNEE.0, "LeftLeg", None),
    (joint::LEFT_ANKLE.0, "LeftFoot", Some([0.15, -0.05, 0.0])),
];

fn is_wrist(j: usize) -> bool {
    j == joint::RIGHT_WRIST.0 || j == joint::LEFT_WRIST.0
}

/// BVH text of `poses` (one frame each, `frame_time_s` apart) on humanoid3d (`skeleton`).
#[must_use]
pub fn humanoid3d_to_bvh(poses: &[Pose], frame_time_s: f64, skeleton: &Skeleton) -> String {
    let mut s = String::from("HIERARCHY\n");
    write_joint(&mut s, skeleton, 0, 0);
    let _ = writeln!(s, "MOTION\nFrames: {}\nFrame Time: {frame_time_s}", poses.len());
    let zyx_deg = |q: Quat| {
        let (z, y, x) = q.normalize().to_euler(EulerRot::ZYX);
        [z.to_degrees(), y.to_degrees(), x.to_degrees()]
    };
    for pose in poses {
        let mut values: Vec<f32> = Vec::with_capacity(6 + 3 * 12);
        for &(j, _, _) in &ORDER {
            if j == 0 {
                values.extend(pose.root_pos_world_m.to_array());
                values.extend(zyx_deg(pose.root_rot_world));
            } else if !is_wrist(j) {
                values.extend(zyx_deg(pose.joint_rot_local[j]));
            }
        }
        let cells: Vec<String> = values.iter().map(|v| format!("{v:.6}")).collect();
        let _ = writeln!(s, "{}", cells.join(" "));
    }
    s
}

fn write_joint(s: &mut String, skeleton: &Skeleton, k: usize, depth: usize) {
    let (j, name, end_site) = ORDER[k];
    let pad = "\t".repeat(depth);
    let offset: Vec3 = skeleton.joints[j].attach_m;
    let _ = writeln!(s, "{pad}{} {name}", if j == 0 { "ROOT" } else { "JOINT" });
    let _ = writeln!(s, "{pad}{{");
    let _ = writeln!(s, "{pad}\tOFFSET {:.6} {:.6} {:.6}", offset.x, offset.y, offset.z);
    if j == 0 {
        let _ = writeln!(
            s,
            "{pad}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
        );
    } else if is_wrist(j) {
        let _ = writeln!(s, "{pad}\tCHANNELS 0");
    } else {
        let _ = writeln!(s, "{pad}\tCHANNELS 3 Zrotation Yrotation Xrotation");
    }
    for (c, &(cj, _, _)) in ORDER.iter().enumerate() {
        if skeleton.joints[cj].parent.map(|p| p.0) == Some(j) {
            write_joint(s, skeleton, c, depth + 1);
        }
    }
    if let Some([x, y, z]) = end_site {
        let _ = writeln!(
            s,
            "{pad}\tEnd Site\n{pad}\t{{\n{pad}\t\tOFFSET {x:.6} {y:.6} {z:.6}\n{pad}\t}}"
        );
    }
    let _ = writeln!(s, "{pad}}}");
}
