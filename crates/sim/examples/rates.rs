//! Speed and fidelity of physics rates: control steps/s (one thread, open-loop replay of walk with
//! resets on falls), worst joint separation under random full-range actions (and, with joint
//! projection, the solver's stretch before it), and held-root spinkick
//! tracking error. `cargo run --release -p sim --example rates`
use std::sync::Arc;
use std::time::Instant;

use kinematics::math::angle_between;
use kinematics::{Clip, ClipOptions, humanoid3d};
use sim::{EnvConfig, ImitationEnv, SimConfig};

fn main() {
    let s = Arc::new(humanoid3d());
    let load = |n: &str| {
        Arc::new(
            Clip::load(
                format!("{}/../../motions/humanoid3d_{n}.txt", env!("CARGO_MANIFEST_DIR")).as_ref(),
                &s,
                ClipOptions::default(),
            )
            .unwrap(),
        )
    };
    let (walk, kick) = (load("walk"), load("spinkick"));
    println!(
        "sim_hz substeps pgs warm proj  control_steps/s  max_sep_mm  stretch_mm  spinkick_track_deg  walk_track_deg"
    );
    let configs: Vec<(f64, usize, usize, bool, bool)> = match std::env::args().nth(1).as_deref() {
        Some("sweep") => vec![
            (120.0, 1, 1, false, false),
            (120.0, 2, 1, false, false),
            (240.0, 1, 1, false, false),
            (240.0, 2, 1, false, false),
            (240.0, 4, 1, false, false),
            (600.0, 1, 1, false, false),
            (600.0, 2, 1, false, false),
        ],
        Some("pick") => vec![
            (120.0, 1, 4, true, false),
            (120.0, 1, 8, true, false),
            (240.0, 1, 4, true, false),
            (240.0, 1, 8, true, false),
            (120.0, 1, 8, true, true),
        ],
        _ => vec![
            (120.0, 1, 1, true, false),
            (120.0, 1, 4, true, false),
            (120.0, 2, 2, true, false),
            (240.0, 1, 1, true, false),
            (240.0, 1, 2, true, false),
            (240.0, 1, 4, true, false),
            (240.0, 2, 2, true, false),
        ],
    };
    for (hz, sub, pgs, warm, proj) in configs {
        let sim = SimConfig {
            sim_hz: hz,
            substeps: sub,
            pgs_iterations: pgs,
            warmstart_joints: warm,
            joint_projection: proj,
            ..SimConfig::default()
        };
        // Speed: open-loop replay of walk from RSI, reset on any ending.
        let mut env = ImitationEnv::new(
            s.clone(),
            walk.clone(),
            EnvConfig {
                sim: sim.clone(),
                ..EnvConfig::default()
            },
            3,
            0,
        )
        .unwrap();
        let mut obs = vec![0.0; env.observation_len()];
        env.reset(&mut obs);
        let mut target = walk.frame_pose(0).clone();
        let steps = 1500;
        let start = Instant::now();
        for _ in 0..steps {
            walk.sample_pose(env.reference_time_s() + 1.0 / 30.0, &s, &mut target);
            let r = env.step_with_targets(&target.joint_rot_local, &mut obs);
            if r.outcome.is_done() {
                env.reset(&mut obs);
            }
        }
        let sps = steps as f64 / start.elapsed().as_secs_f64();
        // Separation under random actions, free character.
        let held = std::env::var("HELD").is_ok();
        let mut env = ImitationEnv::new(
            s.clone(),
            walk.clone(),
            EnvConfig {
                sim: sim.clone(),
                early_termination: false,
                random_start: false,
                ..EnvConfig::default()
            },
            3,
            0,
        )
        .unwrap();
        env.reset_at(0.3, &mut obs);
        if held {
            env.hold_in_air(&kinematics::Pose::identity(s.num_joints()), 2.0);
        }
        let space = env.action_space().clone();
        let mut action = vec![0.0_f32; space.len()];
        let mut state = 12345_u64;
        let (mut worst, mut stretch) = (0.0_f32, 0.0_f32);
        for _ in 0..90 {
            for (a, d) in action.iter_mut().zip(&space.dims) {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *a = d.low + ((state >> 40) as f32 / (1u64 << 24) as f32) * (d.high - d.low);
            }
            env.step(&action, &mut obs).unwrap();
            worst = worst.max(env.humanoid().max_joint_separation_m(env.world()));
            stretch = stretch.max(env.solver_stretch_m());
        }
        let mut track = |clip: &Arc<Clip>| {
            let mut env = ImitationEnv::new(
                s.clone(),
                clip.clone(),
                EnvConfig {
                    sim: sim.clone(),
                    early_termination: false,
                    random_start: false,
                    ..EnvConfig::default()
                },
                3,
                0,
            )
            .unwrap();
            env.reset_at(0.0, &mut obs);
            env.hold_in_air(clip.frame_pose(0), 2.0);
            let mut target = clip.frame_pose(0).clone();
            let (mut sum, mut n) = (0.0_f32, 0);
            for i in 1..=(2.0 * clip.duration_s() * 30.0) as usize {
                let t = i as f64 / 30.0;
                clip.sample_pose(t, &s, &mut target);
                env.step_with_targets(&target.joint_rot_local, &mut obs);
                if t > 0.5 {
                    for (j, joint) in s.joints.iter().enumerate() {
                        if joint.kind.is_actuated() {
                            sum += angle_between(env.sim_state().pose.joint_rot_local[j], target.joint_rot_local[j]);
                            n += 1;
                        }
                    }
                }
            }
            (sum / n as f32).to_degrees()
        };
        println!(
            "{hz:>6} {sub:>8} {pgs:>3} {warm:>5} {proj:>5}  {sps:>15.0}  {:>10.2}  {:>10.2}  {:>18.2}  {:>14.2}",
            worst * 1000.0,
            stretch * 1000.0,
            track(&kick),
            track(&walk)
        );
    }
}
