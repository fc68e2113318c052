//! End-to-end training throughput on the imitation task: samples/s and the split between
//! simulation, policy inference and learning, at the default settings (16 environments, 256 steps,
//! 1024-512 networks, one epoch of 256-sample minibatches), with the phases one after the other and
//! overlapped (`overlap = true`: the learner works on the last rollout while the next is collected,
//! so the split's sum exceeds the wall time).
//!
//! `cargo bench --bench train_throughput` (prints figures; `MIMIC_BENCH_ITERS` sets the iterations,
//! default 6, the first is a warm-up).
use std::time::Instant;

use mimic::ppo::PpoConfig;
use mimic::ppo::run::build_trainer;

fn main() -> anyhow::Result<()> {
    // Criterion-style flags (`--bench`, filters) are accepted and ignored.
    let iters: usize = std::env::var("MIMIC_BENCH_ITERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(6);
    for (label, motion, overlap) in [
        ("walk", false, false),
        ("walk, overlap", false, true),
        ("walk + motion term", true, false),
        ("walk + motion term, overlap", true, true),
    ] {
        let config = PpoConfig {
            clip: "walk".into(),
            overlap,
            motion: mimic::reward::MotionEncodingConfig::default().with_enabled(motion),
            test_every: 0,
            ..PpoConfig::default()
        };
        let (mut trainer, _, _) = build_trainer(&config)?;
        trainer.iteration()?; // warm-up
        let (mut sim, mut inf, mut learn) = (0.0, 0.0, 0.0);
        let start = Instant::now();
        for _ in 1..iters {
            let (s, _) = trainer.iteration()?;
            sim += s.sim_s;
            inf += s.inference_s;
            learn += s.learn_s;
        }
        let wall = start.elapsed().as_secs_f64();
        let samples = ((iters - 1) * config.batch_size()) as f64;
        println!(
            "train_throughput/{label}: {:.0} samples/s end to end ({} threads); per 4096 samples: simulation {:.3} s, inference {:.3} s, learning {:.3} s",
            samples / wall,
            rayon::current_num_threads(),
            sim / samples * 4096.0,
            inf / samples * 4096.0,
            learn / samples * 4096.0
        );
    }
    Ok(())
}
