//! Reward throughput: the full imitation reward (FK of both characters, motion-history update, all
//! five DeepMimic terms and the motion term) on one thread, and the batched path for 4096 characters.
//!
//! `cargo bench --bench reward` (add `-- --quick` for a short run).
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mimic::kinematics::{CharacterState, Clip, ClipOptions, humanoid3d};
use mimic::reward::{ImitationReward, RewardBatch, RewardConfig};

fn clip(name: &str) -> Clip {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("motions/humanoid3d_{name}.txt"));
    Clip::load(&path, &humanoid3d(), ClipOptions::default()).expect("shipped clip")
}

fn bench_reward(c: &mut Criterion) {
    let s = humanoid3d();
    let reference_clip = clip("spinkick");
    let sim_clip = clip("walk");
    let reward = ImitationReward::new(&s, RewardConfig::default().with_motion(true)).unwrap();
    // 64 distinct (sim, reference) pose pairs, cycled through so caches see realistic variety.
    let pairs: Vec<(CharacterState, CharacterState)> = (0..64)
        .map(|i| {
            let t = f64::from(i) / 30.0;
            let (mut a, mut b) = (CharacterState::new(&s), CharacterState::new(&s));
            a.set_from_clip(&sim_clip, t, &s);
            b.set_from_clip(&reference_clip, t, &s);
            (a, b)
        })
        .collect();

    let mut g = c.benchmark_group("reward");
    g.throughput(Throughput::Elements(1));
    {
        let (mut sim, mut reference) = pairs[0].clone();
        let mut history = reward.motion_history(1.0 / 30.0);
        let mut step = 0_u64;
        g.bench_function("full_single", |bench| {
            bench.iter(|| {
                let (a, b) = &pairs[(step % 64) as usize];
                sim.pose.copy_from(&a.pose);
                sim.velocity.copy_from(&a.velocity);
                reference.pose.copy_from(&b.pose);
                reference.velocity.copy_from(&b.velocity);
                sim.update_world();
                reference.update_world();
                let t = step as f64 / 30.0;
                step += 1;
                black_box(reward.step(&mut history, t, &sim, &reference).unwrap())
            });
        });
    }
    {
        let (a, b) = &pairs[5];
        g.bench_function("terms_only", |bench| {
            bench.iter(|| black_box(reward.evaluate(black_box(a), black_box(b), None)))
        });
    }
    {
        let mut st = pairs[3].0.clone();
        g.bench_function("fk_one_character", |bench| {
            bench.iter(|| {
                st.update_world();
                black_box(st.world.com_linvel_world_m_per_s)
            });
        });
    }
    g.finish();

    // 64 characters stay in cache (like a trainer's envs, each evaluated right after its physics
    // step); 4096 do not (about 50 MB of states and histories per call), so that row is memory-bound.
    for n in [64_usize, 4096] {
        let mut batch = RewardBatch::new(&s, &reward, n, 1.0 / 30.0);
        for i in 0..n {
            let (a, b) = &pairs[i % 64];
            batch.sims[i] = a.clone();
            batch.refs[i] = b.clone();
        }
        let mut times = vec![0.0_f64; n];
        let mut g = c.benchmark_group("reward_batch");
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("full_{n}"), |bench| {
            bench.iter(|| {
                for t in &mut times {
                    *t += 1.0 / 30.0;
                }
                batch.evaluate(&reward, &times).unwrap();
                black_box(batch.terms[n - 1].total)
            });
        });
        g.finish();
    }
}

criterion_group!(benches, bench_reward);
criterion_main!(benches);
