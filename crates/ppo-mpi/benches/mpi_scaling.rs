//! Data-parallel scaling: samples/s of walk training with 1 rank × 1 thread, 1 rank × 2 threads and
//! 2 ranks × 1 thread (`mpirun`; with 16 environments each, and with the 1-rank batch split over
//! the 2) on this machine; the bytes and milliseconds of communication per
//! iteration; and from those a model of the throughput at 8, 64 and 512 ranks on 10 Gb/s and
//! 100 Gb/s networks (written up in `docs/scale-out.md`).
//!
//! `cargo bench -p ppo-mpi --features mpi --bench mpi_scaling` (about 4 minutes on 2 cores);
//! `MIMIC_SCALING_ITERATIONS` sets the iterations per configuration (default 24, the first 3 not
//! timed).
//!
//! # The model (weak scaling: every rank collects `num_envs × num_steps` samples per iteration)
//!
//! `t(N) = t_rank + w₂·e(N)/e(2) + G · [c + 2·log₂N·α + 2·(N−1)/N · B/β] + K · 2·log₂N·α`
//!
//! - `t_rank`: one rank's compute per iteration with one thread (simulation, inference, learning,
//!   without communication), measured in the 2-rank run;
//! - `w₂`: the time a rank of the 2-rank run waits for the other (time in collective calls outside
//!   the gradient all-reduces). Ranks whose iteration times spread normally with σ wait for the slowest,
//!   which exceeds their mean by σ·e(N), `e(N)` the expected maximum of N standard normals
//!   (0.56 for 2, 3.05 for 512);
//! - `G` gradient all-reduces per iteration (epochs × minibatches) of `B` bytes (both networks'
//!   gradients, f32), each a copy out of and back into Burn's tensors (`c`, measured here) and a
//!   reduce-scatter plus all-gather (Rabenseifner: `2·log₂N` messages of latency `α` and
//!   `2·(N−1)/N · B` bytes at bandwidth `β` per rank);
//! - `K` small reductions per iteration (normaliser 2, advantages 2, the job's row, the stop flag,
//!   `ranks.csv`'s gather: 7, and 2 more at each checkpoint, left out), latency-bound.
//!
//! Throughput is `N · samples_per_rank / t(N)`, efficiency its ratio to `N · samples_per_rank /
//! t_rank`. Networks: 10 Gb/s Ethernet with TCP (α = 25 µs,
//! β = 1.1 GB/s achieved) and 100 Gb/s InfiniBand EDR with RDMA (α = 2 µs, β = 11 GB/s).
use std::path::{Path, PathBuf};
use std::process::Command;

const SAMPLES_PER_RANK_ITERATION: u64 = 16 * 256;
const WARMUP: usize = 3;

fn config(dir: &Path) -> PathBuf {
    let path = dir.join("bench.toml");
    // The default walk run, without the periodic test episodes (rank 0 would run them alone), at the
    // 256 steps per environment that `docs/scale-out.md`'s figures were measured with (the default
    // until 2026-12-16; `train` counts samples in them).
    std::fs::write(
        &path,
        "clip = \"walk\"\nnum_steps = 256\ntest_every = 0\nfinal_episodes = 0\ncheckpoint_every = 1000\n",
    )
    .unwrap();
    path
}

/// A CSV file as a header and rows of numbers (empty cells NaN).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_owned).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    (header, rows)
}

fn column(table: &(Vec<String>, Vec<Vec<f64>>), name: &str) -> Vec<f64> {
    let i = table
        .0
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    table.1.iter().map(|r| r[i]).collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

struct Measured {
    samples_per_s: f64,
    /// Per iteration, means over timed iterations (and ranks).
    sim_s: f64,
    inference_s: f64,
    learn_s: f64,
    out: PathBuf,
}

/// Trains `iterations` iterations of `ranks × threads`, with `num_envs` environments (and
/// `minibatch` samples per minibatch) per rank.
fn train(
    dir: &Path,
    name: &str,
    ranks: usize,
    threads: usize,
    iterations: usize,
    num_envs: usize,
    minibatch: usize,
) -> Measured {
    let out = dir.join(name);
    let _ = std::fs::remove_dir_all(&out);
    let samples = (iterations * ranks * num_envs * 256).to_string();
    let threads = threads.to_string();
    let (num_envs, minibatch) = (num_envs.to_string(), minibatch.to_string());
    let cfg = config(dir);
    let args = [
        "--num-envs",
        &num_envs,
        "--minibatch-size",
        &minibatch,
        "--config",
        cfg.to_str().unwrap(),
        "--samples",
        &samples,
        "--threads",
        &threads,
        "--out",
        out.to_str().unwrap(),
    ];
    let mut c = if ranks == 1 {
        Command::new(env!("CARGO_BIN_EXE_ppo-mpi"))
    } else {
        let mut c = Command::new("mpirun");
        c.args(["--allow-run-as-root", "--oversubscribe", "-n", &ranks.to_string()])
            .arg(env!("CARGO_BIN_EXE_ppo-mpi"));
        c
    };
    eprintln!("  {name}: {ranks} rank(s) × {threads} thread(s), {iterations} iterations …");
    let status = c
        .args(args)
        .stderr(std::process::Stdio::null())
        .status()
        .expect("run ppo");
    assert!(status.success(), "{name}: {status}");
    let m = csv(&out.join("metrics.csv"));
    let (samples, wall) = (column(&m, "samples"), column(&m, "wall_s"));
    let last = samples.len() - 1;
    let timed = |name: &str| mean(&column(&m, name)[WARMUP..]);
    Measured {
        samples_per_s: (samples[last] - samples[WARMUP - 1]) / (wall[last] - wall[WARMUP - 1]),
        sim_s: timed("sim_s"),
        inference_s: timed("inference_s"),
        learn_s: timed("learn_s"),
        out,
    }
}

/// Trainable parameters of the default walk networks (197 observations, 36 actions, [1024, 512]).
fn gradient_bytes() -> f64 {
    let layers = |sizes: &[usize]| sizes.windows(2).map(|w| w[0] * w[1] + w[1]).sum::<usize>();
    let params = layers(&[197, 1024, 512, 36]) + layers(&[197, 1024, 512, 1]);
    4.0 * params as f64
}

/// E[max of n independent standard normals] = ∫ x · n·φ(x)·Φ(x)^(n−1) dx, on a grid.
fn expected_max_of_normals(n: usize) -> f64 {
    let (h, lo) = (1e-3, -10.0);
    let phi = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let (mut cdf, mut e) = (0.0, 0.0);
    for i in 0..20_000 {
        let x = lo + (i as f64 + 0.5) * h;
        cdf += phi(x) * h;
        e += x * n as f64 * phi(x) * cdf.powi(n as i32 - 1) * h;
    }
    e
}

fn main() {
    let iterations: usize = std::env::var("MIMIC_SCALING_ITERATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24)
        .max(WARMUP + 2);
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    println!(
        "mpi_scaling: walk, default settings, {cores} cores ({cpu}), {iterations} iterations each, first {WARMUP} untimed"
    );
    let dir = std::env::temp_dir().join(format!("mimic-mpi-scaling-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    let one = train(&dir, "1x1", 1, 1, iterations, 16, 256);
    let threads = train(&dir, "1x2", 1, 2, iterations, 16, 256);
    let ranks = train(&dir, "2x1", 2, 1, iterations, 16, 256);
    // The single-process run's batch split over 2 ranks: 8 environments and 128-sample minibatches
    // each, so every update sees 4096 samples in 256-sample minibatches, as the 1-rank runs do.
    let split = train(&dir, "2x1-split", 2, 1, iterations, 8, 128);

    // Communication of the 2-rank run, per iteration and rank.
    let r = csv(&ranks.out.join("ranks.csv"));
    let timed: Vec<usize> = column(&r, "iteration")
        .iter()
        .enumerate()
        .filter(|(_, it)| **it > WARMUP as f64)
        .map(|(i, _)| i)
        .collect();
    let pick = |name: &str| {
        let c = column(&r, name);
        timed.iter().map(|&i| c[i]).collect::<Vec<f64>>()
    };
    let comm_mib = mean(&pick("comm_mib"));
    let comm_s = mean(&pick("comm_s"));
    let exchange_s = mean(&pick("gradient_exchange_s"));
    let allreduce_s = mean(&pick("gradient_allreduce_s"));
    let calls = mean(&pick("comm_calls"));
    // Waiting for the slower rank: collective time outside the gradient all-reduces (the small
    // reductions themselves take microseconds).
    let wait_s = (comm_s - allreduce_s).max(0.0);
    let compute_s = mean(&pick("sim_s")) + mean(&pick("inference_s")) + mean(&pick("learn_s")) - exchange_s;

    println!();
    println!("| configuration | samples/s | sim s/iter | inference s/iter | learn s/iter |");
    println!("|---|---|---|---|---|");
    for (name, m) in [
        ("1 rank × 1 thread, 16 envs", &one),
        ("1 rank × 2 threads, 16 envs", &threads),
        (
            "2 ranks × 1 thread (mpirun), 16 envs each: 8192 samples per update",
            &ranks,
        ),
        (
            "2 ranks × 1 thread (mpirun), 8 envs and 128-sample minibatches each: the 1-rank batch",
            &split,
        ),
    ] {
        println!(
            "| {name} | {:.0} | {:.3} | {:.3} | {:.3} |",
            m.samples_per_s, m.sim_s, m.inference_s, m.learn_s
        );
    }
    println!();
    println!(
        "2 ranks × 1 thread / 1 rank × 2 threads: {:.2}× (the 1-rank batch split over 2 ranks: {:.2}×); per rank and iteration: {comm_mib:.1} MiB in {calls:.0} collective calls, \
         {:.1} ms in them (waiting for the other rank included); averaging gradients {:.1} ms, of which {:.1} ms in MPI_Allreduce \
         and {:.1} ms copying gradients out of and into Burn's tensors",
        ranks.samples_per_s / threads.samples_per_s,
        split.samples_per_s / threads.samples_per_s,
        1e3 * comm_s,
        1e3 * exchange_s,
        1e3 * allreduce_s,
        1e3 * (exchange_s - allreduce_s)
    );

    // The model.
    let b = gradient_bytes();
    let g = (SAMPLES_PER_RANK_ITERATION / 256) as f64; // 1 epoch × 16 minibatches of 256
    // The calls inside the iteration (normaliser, advantages, the job's row) plus the stop flag and
    // the ranks.csv gather, which the loop makes outside it.
    let k = (calls - g).max(0.0) + 2.0;
    let copy_s = (exchange_s - allreduce_s) / g;
    // Every rank waits for the slowest: the mean wait is E[max] − mean of N iteration times, which
    // for normal spread is σ·e(N) (e(2) = 1/√π = 0.564, e(8) = 1.42, e(64) = 2.35, e(512) = 3.05).
    let model = |n: f64, alpha: f64, beta: f64| {
        let wait = wait_s * expected_max_of_normals(n as usize) / expected_max_of_normals(2);
        let allreduce = 2.0 * n.log2() * alpha + 2.0 * (n - 1.0) / n * b / beta;
        let comm = g * (copy_s + allreduce) + k * 2.0 * n.log2() * alpha;
        (compute_s + wait + comm, comm + wait)
    };
    println!(
        "model inputs (measured in the 2-rank run): compute {compute_s:.3} s per rank and iteration (1 thread), waiting for the \
         other rank {:.1} ms, G = {g:.0} gradient all-reduces of B = {:.2} MB (G·B = {:.1} MiB of the {comm_mib:.1} MiB \
         measured), each with {:.1} ms of copying and {:.1} ms in MPI over loopback, K = {k:.0} small reductions",
        1e3 * wait_s,
        b / 1e6,
        g * b / (1024.0 * 1024.0),
        1e3 * copy_s,
        1e3 * allreduce_s / g
    );
    let single_rank_sps = SAMPLES_PER_RANK_ITERATION as f64 / compute_s;
    println!();
    println!("| ranks | network | iteration s | of it communication and waiting | samples/s | efficiency |");
    println!("|---|---|---|---|---|---|");
    for (net, alpha, beta) in [("10 Gb/s TCP", 25e-6, 1.1e9), ("100 Gb/s RDMA", 2e-6, 11e9)] {
        for n in [2.0_f64, 8.0, 64.0, 512.0] {
            let (t, comm) = model(n, alpha, beta);
            let sps = n * SAMPLES_PER_RANK_ITERATION as f64 / t;
            println!(
                "| {n:.0} | {net} | {t:.3} | {:.1} % | {:.0} | {:.0} % |",
                100.0 * comm / t,
                sps,
                100.0 * sps / (n * single_rank_sps)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
