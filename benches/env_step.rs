//! Simulation throughput.
//!
//! - `env_step`: one 30 Hz control step of one environment at the default settings (120 Hz physics,
//!   8 PGS iterations), the character replaying walk open-loop and resetting when it falls.
//! - `physics_step`: one Rapier step of the humanoid at the default settings.
//! - `vec_env/*`: a `VecEnv` of 16 environments on all cores, per control step of every environment,
//!   at the default settings and at 240 and 600 Hz.
//!
//! `cargo bench --bench env_step` (`-- env_step` for the first alone).
use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mimic::kinematics::{Clip, ClipOptions, humanoid3d};
use mimic::sim::{EnvConfig, ImitationEnv, SimConfig, VecEnv};

fn walk() -> (Arc<mimic::kinematics::Skeleton>, Arc<Clip>) {
    let s = humanoid3d();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("motions/humanoid3d_walk.txt");
    let c = Clip::load(&path, &s, ClipOptions::default()).expect("shipped clip");
    (Arc::new(s), Arc::new(c))
}

fn bench_env(c: &mut Criterion) {
    let (s, clip) = walk();
    let mut env = ImitationEnv::new(s.clone(), clip.clone(), EnvConfig::default(), 1, 0).unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    env.reset(&mut obs);
    let mut target = clip.frame_pose(0).clone();
    let mut g = c.benchmark_group("sim");
    g.throughput(Throughput::Elements(1));
    g.bench_function("env_step", |b| {
        b.iter(|| {
            clip.sample_pose(env.reference_time_s() + 1.0 / 30.0, &s, &mut target);
            let r = env.step_with_targets(&target.joint_rot_local, &mut obs);
            if r.outcome.is_done() {
                env.reset(&mut obs);
            }
            black_box(r.reward)
        });
    });
    env.reset(&mut obs);
    g.bench_function("physics_step", |b| {
        let (world, _) = env.world_mut();
        b.iter(|| {
            world.step();
            black_box(world.bodies.len())
        });
    });
    g.finish();

    let n = 16;
    for (label, sim) in [
        ("default_120hz", SimConfig::default()),
        (
            "240hz",
            SimConfig {
                sim_hz: 240.0,
                ..SimConfig::default()
            },
        ),
        (
            "600hz",
            SimConfig {
                sim_hz: 600.0,
                ..SimConfig::default()
            },
        ),
    ] {
        let config = EnvConfig {
            sim,
            ..EnvConfig::default()
        };
        let mut v = VecEnv::new(s.clone(), clip.clone(), &config, n, 3).unwrap();
        let actions = vec![0.0_f32; n * v.action_len()];
        let mut g = c.benchmark_group("vec_env");
        g.throughput(Throughput::Elements(n as u64));
        g.sample_size(20);
        g.bench_function(label, |b| b.iter(|| v.step(black_box(&actions)).unwrap()));
        g.finish();
    }
}

criterion_group!(benches, bench_env);
criterion_main!(benches);
