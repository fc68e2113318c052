//! Diagnostics: held-root tracking error per joint for a clip at the default settings.
//! `cargo run --release -p sim --example diagnose -- spinkick`
use std::sync::Arc;

use kinematics::math::{angle_between, revolute_angle_rad};
use kinematics::{Clip, ClipOptions, JointKind, humanoid3d};
use sim::{EnvConfig, ImitationEnv, SimConfig};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "spinkick".into());
    let hz: f64 = args.next().map_or(240.0, |s| s.parse().unwrap());
    let substeps: usize = args.next().map_or(1, |s| s.parse().unwrap());
    let s = humanoid3d();
    let path = format!("{}/../../motions/humanoid3d_{name}.txt", env!("CARGO_MANIFEST_DIR"));
    let clip = Clip::load(path.as_ref(), &s, ClipOptions::default()).unwrap();
    let config = EnvConfig {
        random_start: false,
        early_termination: false,
        sim: SimConfig {
            sim_hz: hz,
            substeps,
            ..SimConfig::default()
        },
        ..EnvConfig::default()
    };
    let mut env = ImitationEnv::new(Arc::new(s.clone()), Arc::new(clip.clone()), config, 1, 0).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(0.0, &mut obs);
    env.hold_in_air(clip.frame_pose(0), 2.0);
    let mut target = clip.frame_pose(0).clone();
    let mut sum = vec![0.0_f32; s.num_joints()];
    let mut max = vec![0.0_f32; s.num_joints()];
    let mut n = 0;
    for i in 1..=(2.0 * clip.duration_s() * 30.0) as usize {
        let t = i as f64 / 30.0;
        clip.sample_pose(t, &s, &mut target);
        env.step_with_targets(&target.joint_rot_local, &mut obs);
        if t > 0.5 {
            n += 1;
            for (j, joint) in s.joints.iter().enumerate() {
                if joint.kind.is_actuated() {
                    let e = angle_between(env.sim_state().pose.joint_rot_local[j], target.joint_rot_local[j]);
                    sum[j] += e;
                    max[j] = max[j].max(e);
                }
            }
        }
    }
    // Per-joint worst separation under random full-range actions (free character).
    let mut env = ImitationEnv::new(
        Arc::new(s.clone()),
        Arc::new(clip.clone()),
        EnvConfig {
            early_termination: false,
            random_start: false,
            sim: SimConfig {
                sim_hz: hz,
                substeps,
                ..SimConfig::default()
            },
            ..EnvConfig::default()
        },
        3,
        0,
    )
    .unwrap();
    env.reset_at(0.3, &mut obs);
    let space = env.action_space().clone();
    let mut action = vec![0.0_f32; space.len()];
    let mut state = 12345_u64;
    let mut sep = vec![0.0_f32; s.num_joints()];
    let scale: f32 = std::env::var("AMP").map_or(1.0, |v| v.parse().unwrap());
    for _ in 0..90 {
        for (a, d) in action.iter_mut().zip(&space.dims) {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let mid = 0.5 * (d.low + d.high);
            *a = mid + scale * (((state >> 40) as f32 / (1u64 << 24) as f32) - 0.5) * (d.high - d.low);
        }
        env.step(&action, &mut obs).unwrap();
        let (world, bodies) = (env.world(), &env.humanoid().bodies);
        for (j, joint) in s
            .joints
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, j)| j.kind != kinematics::JointKind::Fixed)
        {
            let (bp, bc) = (&world.bodies[bodies[joint.parent.unwrap().0]], &world.bodies[bodies[j]]);
            sep[j] = sep[j].max((bp.translation() + *bp.rotation() * joint.attach_m - bc.translation()).length());
        }
    }
    for (j, joint) in s
        .joints
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, j)| j.kind != kinematics::JointKind::Fixed)
    {
        println!("separation {:<16} {:7.2} mm", joint.name, sep[j] * 1000.0);
    }
    for (j, joint) in s.joints.iter().enumerate() {
        if joint.kind.is_actuated() {
            let extra = if joint.kind == JointKind::Revolute {
                format!(
                    "target {:.2} sim {:.2}",
                    revolute_angle_rad(target.joint_rot_local[j]),
                    revolute_angle_rad(env.sim_state().pose.joint_rot_local[j])
                )
            } else {
                String::new()
            };
            println!(
                "{:<16} mean {:6.2}°  max {:6.1}°  {extra}",
                joint.name,
                (sum[j] / n as f32).to_degrees(),
                max[j].to_degrees()
            );
        }
    }
}
