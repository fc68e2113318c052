//! The hostile-action soak over all shipped clips: random, extreme and non-finite actions and random
//! pushes, with every step's observation, reward and ending checked (see `src/soak.rs`).
//!
//! `cargo run --release --example hostile_soak -- [--steps 10000000] [--seed 1]`: `--steps` is the
//! total of control steps, split evenly over the clips, each clip once without and once with the
//! motion term. Exits with status 1 if any contract was broken.
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use anyhow::bail;
use mimic::args::u64_flag;
use mimic::kinematics::{ClipOptions, humanoid3d};
use mimic::ppo::run::{resolve_clip, shipped_clips};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str, default: u64| u64_flag(&args, flag, default).map_err(anyhow::Error::msg);
    let steps = value("--steps", 10_000_000)?;
    let seed = value("--seed", 1)?;
    let skeleton = Arc::new(humanoid3d());
    let mut clips = Vec::new();
    for name in shipped_clips() {
        let clip = resolve_clip(&name)?.load(&skeleton, ClipOptions::default())?;
        clips.push((name, Arc::new(clip)));
    }
    if clips.is_empty() {
        bail!("no shipped clips found (motions/)");
    }
    let runs = 2 * clips.len() as u64;
    let per_run = steps.div_ceil(runs);
    eprintln!(
        "hostile soak: {} clips × (without, with the motion term) × {per_run} control steps on {} threads",
        clips.len(),
        rayon::current_num_threads()
    );
    let started = Instant::now();
    let done = AtomicU64::new(0);
    let report = mimic::soak::soak_clips(&skeleton, &clips, per_run, seed, &|name, motion, r| {
        let k = done.fetch_add(1, Ordering::SeqCst) + 1;
        eprintln!(
            "[{k:>2}/{runs}] {name}{}: {} steps, {} episodes, {} rejected actions, {} violations ({:.0} s)",
            if motion { " + motion" } else { "" },
            r.steps,
            r.episodes(),
            r.rejected,
            r.violations.len(),
            started.elapsed().as_secs_f64()
        );
    });
    let secs = started.elapsed().as_secs_f64();
    println!(
        "{} control steps ({:.0}/s) over {} clips; {} non-finite actions rejected; {} pushes (+{} non-finite, ignored)",
        report.steps,
        report.steps as f64 / secs,
        clips.len(),
        report.rejected,
        report.pushes,
        report.ignored_pushes
    );
    println!(
        "{} episodes ended: {} fell, {} diverged, {} clip ended, {} time limit; {} contract violations",
        report.episodes(),
        report.fell,
        report.diverged,
        report.clip_ended,
        report.time_limit,
        report.violations.len()
    );
    for v in &report.violations {
        println!("violation: {v}");
    }
    if !report.violations.is_empty() {
        std::process::exit(1);
    }
    Ok(())
}
