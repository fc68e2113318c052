//! Invariant: a training run killed with SIGKILL again and again, at random moments and while its
//! checkpoint is being written, and resumed each time, ends with exactly the parameters, counters,
//! normaliser, `metrics.csv` rows (timing columns aside) and final evaluation of an uninterrupted run
//! of the same seed: no iteration missing or duplicated, no file corrupt.
//!
//! CI runs 20 kills (half at a random moment, half as soon as `checkpoint.tmp` appears, i.e. during
//! the write and its fsync). The long soak is
//! `MIMIC_KILL_SOAK_KILLS=200 cargo test --release -p ppo --test kill_soak -- --nocapture`.
//! The run is the real walk environment through the real binary, with overlap on (so the pending
//! rollout travels in every checkpoint) and a checkpoint after every iteration.
use std::path::Path;
use std::time::{Duration, Instant};

use ppo::metrics::MetricsTable;
use rand::{RngExt, SeedableRng};

mod common;
use common::{deterministic_columns, temp_dir};

const CONFIG: &str = r#"
clip = "walk"
seed = 3
num_envs = 4
num_steps = 64
hidden = [256, 256]
minibatch_size = 64
overlap = true
threads = 2
test_every = 4
test_episodes = 2
test_episode_s = 0.5
final_episodes = 2
checkpoint_every = 1
normalizer_samples = 4000
"#;

fn ppo(args: &[&str]) -> std::process::Command {
    let mut c = common::ppo(args);
    c.stderr(std::process::Stdio::null());
    c
}

/// The deterministic metrics as bits (empty test columns are NaN, which `==` would not match).
fn metric_bits(path: &Path) -> Vec<Vec<u64>> {
    deterministic_columns(path)
        .1
        .iter()
        .map(|r| r.iter().map(|x| x.to_bits()).collect())
        .collect()
}

/// Every parameter of both networks, as bits (records also carry random ids, so files differ).
fn parameters(run: &Path) -> (ppo::checkpoint::Header, Vec<u32>) {
    struct Collect(Vec<u32>);
    impl burn::module::ModuleVisitor for Collect {
        fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<burn::tensor::Tensor<D>>) {
            let data = p.val().into_data();
            self.0
                .extend(data.as_slice::<f32>().unwrap().iter().map(|x| x.to_bits()));
        }
    }
    use burn::module::Module;
    let loaded = ppo::run::load_run(run).unwrap();
    let mut c = Collect(Vec::new());
    loaded.trainer.actor.visit(&mut c);
    loaded.trainer.critic.visit(&mut c);
    (loaded.header, c.0)
}

#[test]
fn a_run_killed_twenty_times_even_while_checkpointing_ends_as_if_never_killed() {
    let kills_wanted: usize = std::env::var("MIMIC_KILL_SOAK_KILLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    // A resume trains until its kill: at most 0.8 s for a random one, to the next checkpoint for the
    // others. On the 2-core AMD EPYC VM of 2026-12-23, idle, an iteration here took about 20 ms, so a
    // random kill lets about 20 iterations through; this budget leaves twice that, on faster machines
    // too (6 per kill, enough on the slower VMs before, ran out there).
    let iterations = 60 + 25 * kills_wanted as u64;
    let dir = temp_dir("kill-soak");
    let config = dir.join("config.toml");
    std::fs::write(&config, format!("{CONFIG}samples = {}\n", iterations * 256)).unwrap();
    let config_arg = config.to_str().unwrap();

    let straight = dir.join("straight");
    let status = ppo(&["--config", config_arg, "--out", straight.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success(), "the uninterrupted run failed");

    let killed = dir.join("killed");
    let killed_arg = killed.to_str().unwrap();
    let ckpt = killed.join("checkpoint.mimic");
    let tmp = killed.join("checkpoint.tmp");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut kills, mut during_write, mut starts) = (0, 0, 0);
    let started = Instant::now();
    loop {
        assert!(
            started.elapsed() < Duration::from_secs(900),
            "the soak took over 15 minutes"
        );
        let mut child = if ckpt.exists() {
            ppo(&["--resume", killed_arg]).spawn().unwrap()
        } else {
            // Killed before its first checkpoint: start afresh (what it wrote belongs to no run).
            let _ = std::fs::remove_dir_all(&killed);
            ppo(&["--config", config_arg, "--out", killed_arg]).spawn().unwrap()
        };
        starts += 1;
        if kills == kills_wanted {
            assert!(child.wait().unwrap().success(), "the last resume failed");
            break;
        }
        // Half the kills at a random moment, half as soon as a checkpoint write is under way.
        let at_write = kills % 2 == 1;
        let deadline = Instant::now()
            + if at_write {
                Duration::from_secs(20)
            } else {
                Duration::from_millis(rng.random_range(100..800))
            };
        let mut finished = false;
        while Instant::now() < deadline {
            if let Some(status) = child.try_wait().unwrap() {
                assert!(status.success(), "a run exited with {status}");
                finished = true;
                break;
            }
            if at_write && tmp.exists() {
                break;
            }
            std::thread::sleep(Duration::from_micros(if at_write { 100 } else { 2000 }));
        }
        if finished {
            break; // trained to the end before this kill: go on with the checks
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        kills += 1;
        if tmp.exists() {
            during_write += 1;
        }
    }
    eprintln!(
        "kill soak: {kills} SIGKILLs ({during_write} with a checkpoint write under way), {starts} starts, {:.0} s",
        started.elapsed().as_secs_f64()
    );
    assert_eq!(
        kills, kills_wanted,
        "the run finished before all kills were made; lengthen it"
    );
    assert!(
        during_write >= kills_wanted / 4,
        "only {during_write} kills hit a checkpoint write"
    );

    let (a, b) = (straight.join("metrics.csv"), killed.join("metrics.csv"));
    let (rows_a, rows_b) = (metric_bits(&a), metric_bits(&b));
    let iters: Vec<f64> = MetricsTable::read(&b).unwrap().rows.iter().map(|r| r[0]).collect();
    assert_eq!(
        iters,
        (1..=iterations).map(|i| i as f64).collect::<Vec<_>>(),
        "every iteration exactly once"
    );
    assert!(rows_a == rows_b, "metrics differ from the uninterrupted run's");
    let ((ha, pa), (hb, pb)) = (parameters(&straight), parameters(&killed));
    assert_eq!((ha.samples, ha.iteration), (hb.samples, hb.iteration));
    assert_eq!(ha.normalizer, hb.normalizer);
    assert_eq!(
        (ha.rng_word_pos, ha.shuffle_rng_word_pos, ha.env_rng_word_pos),
        (hb.rng_word_pos, hb.shuffle_rng_word_pos, hb.env_rng_word_pos)
    );
    assert!(pa == pb, "parameters differ from the uninterrupted run's");
    let eval = |d: &Path| std::fs::read_to_string(d.join("evaluation.json")).unwrap();
    assert_eq!(eval(&straight), eval(&killed), "final evaluations differ");
    let _ = std::fs::remove_dir_all(&dir);
}
