//! Diagnostics: held-root tracking error per joint for a clip at the default settings.
//! `cargo run --release -p sim --example diagnose -- spinkick`
use std::sync::Arc;

use glam::Vec3;
use kinematics::math::{angle_between, revolute_angle_rad};
use kinematics::{CharacterState, Clip, ClipOptions, JointKind, humanoid3d};
use rapier3d::prelude::RigidBodyType;
use sim::{EnvConfig, ImitationEnv, SimConfig};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "spinkick".into());
    let hz: f64 = args.next().map_or(240.0, |s| s.parse().unwrap());
    let substeps: usize = args.next().map_or(1, |s| s.parse().unwrap());
    let s = humanoid3d();
    let path = format!(
        "{}/../../motions/humanoid3d_{name}.txt",
        env!("CARGO_MANIFEST_DIR")
    );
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
    let mut env =
        ImitationEnv::new(Arc::new(s.clone()), Arc::new(clip.clone()), config, 1, 0).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(0.0, &mut obs);
    let mut st = CharacterState::new(&s);
    st.pose.copy_from(clip.frame_pose(0));
    st.pose.root_pos_world_m = Vec3::new(0.0, 2.0, 0.0);
    st.update_world();
    {
        let (world, h) = env.world_mut();
        h.set_state(world, &st.world);
        world.bodies[h.bodies[0]].set_body_type(RigidBodyType::Fixed, true);
    }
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
                    let e = angle_between(
                        env.sim_state().pose.joint_rot_local[j],
                        target.joint_rot_local[j],
                    );
                    sum[j] += e;
                    max[j] = max[j].max(e);
                }
            }
        }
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
