//! Invariants of data-parallel training over MPI, through the real binary under
//! `mpirun --allow-run-as-root --oversubscribe -n 2` on loopback:
//!
//! - both ranks end with bit-identical parameters and normaliser (the state digests in the
//!   checkpoint), although they trained on different data (their own returns in `ranks.csv`
//!   differ at every iteration: the negative control, without which equal parameters would prove
//!   nothing);
//! - the run equals itself when repeated, and a run stopped and resumed with the same N equals the
//!   uninterrupted one;
//! - one rank under MPI is the single-process run, and two ranks are not; a 2-rank run's policy is
//!   evaluated by one process;
//! - a rank that dies (SIGKILL) or fails ends the job with a message instead of a hang, and a
//!   checkpoint is only resumed with the number of ranks that wrote it;
//! - SIGUSR1 to `mpirun` stops every rank after the same iteration, with a checkpoint.
//!
//! `ppo-mpi` started without a launcher (one process, as `ppo`) is the single-process run here.
//! Needs `--features mpi` and Open MPI's `mpirun` (`.ci/run` installs both):
//! `cargo test --release -p ppo-mpi --features mpi --test mpi`.
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use ppo::metrics::MetricsTable;

const CONFIG: &str = r#"
clip = "walk"
seed = 5
num_envs = 4
num_steps = 32
hidden = [64, 32]
minibatch_size = 32
threads = 1
test_every = 2
test_episodes = 2
test_episode_s = 0.5
final_episodes = 0
checkpoint_every = 1
normalizer_samples = 100000
"#;

/// Samples per iteration of a 2-rank run of [`CONFIG`] (4 environments × 32 steps × 2 ranks).
const PER_ITERATION: u64 = 256;

/// A fresh, empty directory under the system's temporary folder, unique to this process.
fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mimic-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `ppo-mpi` with `args`, started without an MPI launcher: one process, as `ppo`.
fn alone(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ppo-mpi"));
    c.args(args);
    c
}

fn mpirun(n: usize, args: &[&str]) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["--allow-run-as-root", "--oversubscribe", "-n", &n.to_string()])
        .arg(env!("CARGO_BIN_EXE_ppo-mpi"))
        .args(args);
    c
}

fn run(mut c: Command) -> Output {
    let out = c.output().unwrap_or_else(|e| {
        panic!("could not start {c:?}: {e} (install Open MPI: apt-get install openmpi-bin libopenmpi-dev)")
    });
    assert!(
        out.status.success(),
        "{c:?} failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn train(dir: &Path, name: &str, ranks: usize, samples: u64) -> std::path::PathBuf {
    let out = dir.join(name);
    let config = dir.join("config.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let samples = samples.to_string();
    let args = [
        "--config",
        config.to_str().unwrap(),
        "--samples",
        &samples,
        "--out",
        out.to_str().unwrap(),
    ];
    if ranks == 0 {
        run(alone(&args));
    } else {
        run(mpirun(ranks, &args));
    }
    out
}

fn header(run: &Path) -> ppo::checkpoint::Header {
    ppo::checkpoint::read(&run.join("checkpoint.mimic")).unwrap().0
}

/// The rows of `metrics.csv` as bits, without the columns that measure time (they differ between
/// any two processes).
fn metric_bits(run: &Path) -> Vec<Vec<u64>> {
    let t = MetricsTable::read(&run.join("metrics.csv")).unwrap();
    let keep: Vec<usize> = (0..t.columns.len())
        .filter(|&i| !ppo::metrics::TIMING_COLUMNS.contains(&t.columns[i].as_str()))
        .collect();
    t.rows
        .iter()
        .map(|r| keep.iter().map(|&i| r[i].to_bits()).collect())
        .collect()
}

/// `train_return` of each rank at each iteration of `ranks.csv`: `[(iteration, rank, return)]`.
fn rank_returns(run: &Path) -> Vec<(u64, usize, f64)> {
    let text = std::fs::read_to_string(run.join("ranks.csv")).unwrap();
    let mut lines = text.lines();
    let columns: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(columns, ppo::ranks::RANK_COLUMNS);
    let at = columns.iter().position(|&c| c == "train_return").unwrap();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            (
                cells[0].parse().unwrap(),
                cells[1].parse().unwrap(),
                cells[at].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn two_ranks_train_one_model_on_different_data_and_repeat_and_resume_exactly() {
    let dir = temp_dir("mpi-two-ranks");
    let a = train(&dir, "a", 2, 4 * PER_ITERATION);
    let h = header(&a);
    assert_eq!((h.samples, h.iteration), (4 * PER_ITERATION, 4));
    let ranks = h.ranks.clone().expect("a 2-rank checkpoint lists its ranks");
    assert_eq!(ranks.len(), 2);
    assert_eq!(
        ranks[0].state_digest, ranks[1].state_digest,
        "identical parameters on both ranks"
    );
    assert_eq!(
        ranks[0].rng_word_pos, h.rng_word_pos,
        "the header's positions are rank 0's"
    );
    // Negative control: the ranks stepped different environments with different noise (their
    // RNG positions count draws, which can coincide; their returns cannot).
    let returns = rank_returns(&a);
    assert_eq!(returns.len(), 8, "one row per rank per iteration");
    for pair in returns.chunks(2) {
        assert_eq!((pair[0].1, pair[1].1), (0, 1));
        assert_ne!(
            pair[0].2, pair[1].2,
            "iteration {}: the ranks' returns differ",
            pair[0].0
        );
    }
    // The job's row is the mean over both ranks' segments, so it lies between the ranks' own means.
    let table = ppo::metrics::MetricsTable::read(&a.join("metrics.csv")).unwrap();
    let job = table.rows[0][table.column_index("train_return").unwrap()];
    let (lo, hi) = (returns[0].2.min(returns[1].2), returns[0].2.max(returns[1].2));
    assert!(
        lo - 1e-4 <= job && job <= hi + 1e-4,
        "job {job} between ranks {lo} and {hi}"
    );

    // The same run again: the same bits.
    let b = train(&dir, "b", 2, 4 * PER_ITERATION);
    assert_eq!(header(&b).ranks, h.ranks);
    assert_eq!(metric_bits(&b), metric_bits(&a));

    // Stopped after 2 iterations and resumed with the same N: the uninterrupted run.
    let c = train(&dir, "c", 2, 2 * PER_ITERATION);
    let budget = (4 * PER_ITERATION).to_string();
    run(mpirun(2, &["--resume", c.to_str().unwrap(), "--samples", &budget]));
    assert_eq!(header(&c).ranks, h.ranks);
    assert_eq!(metric_bits(&c), metric_bits(&a));
    assert_eq!(rank_returns(&c).len(), 8, "ranks.csv continues without duplicates");

    // Resuming with another N is refused with the N that wrote it.
    let alone = alone(&["--resume", c.to_str().unwrap(), "--samples", "4096"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&alone.stderr);
    assert_eq!(alone.status.code(), Some(2), "{err}");
    assert!(
        err.contains("written by a run of 2 rank(s), this run has 1") && err.contains("mpirun -n 2"),
        "{err}"
    );
}

#[test]
fn one_rank_under_mpi_is_the_single_process_run_and_two_ranks_are_not() {
    let dir = temp_dir("mpi-one-rank");
    let plain = train(&dir, "plain", 0, 3 * PER_ITERATION / 2);
    let one = train(&dir, "one", 1, 3 * PER_ITERATION / 2);
    assert_eq!(metric_bits(&one), metric_bits(&plain));
    assert!(header(&one).ranks.is_none() && !one.join("ranks.csv").exists());
    let digest = |run: &Path| {
        let config = header(run).config;
        let (mut t, _, _) = ppo::run::build_trainer(&config).unwrap();
        ppo::checkpoint::restore(&mut t, &run.join("checkpoint.mimic")).unwrap();
        ppo::checkpoint::state_digest(&t)
    };
    assert_eq!(digest(&one), digest(&plain));
    // Two ranks for as many iterations as one process: rank 0 collects the same data in both
    // (its seed is the run seed), so rank 1's data is what changes the model.
    let plain2 = train(&dir, "plain2", 0, PER_ITERATION);
    let two = train(&dir, "two", 2, 2 * PER_ITERATION);
    let h = header(&two);
    assert_eq!((h.iteration, header(&plain2).iteration), (2, 2));
    assert_ne!(h.ranks.unwrap()[0].state_digest, format!("{:016x}", digest(&plain2)));
    // The trained policy of a 2-rank run is evaluated by one process (rank 0's state).
    let eval = run(alone(&["--eval", two.to_str().unwrap(), "--episodes", "2"]));
    let e: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    assert_eq!(e["episodes"], 2, "{e}");
}

/// The PIDs of `mpirun`'s children, by rank (Open MPI launches local ranks as its children and sets
/// `OMPI_COMM_WORLD_RANK` in their environment).
fn ranks_of(mpirun_pid: u32) -> Vec<(usize, u32)> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = entry.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        let after_name = stat.rsplit(')').next().unwrap_or_default();
        let ppid: u32 = after_name
            .split_whitespace()
            .nth(1)
            .and_then(|p| p.parse().ok())
            .unwrap_or(0);
        if ppid != mpirun_pid {
            continue;
        }
        if let Ok(env) = std::fs::read(format!("/proc/{pid}/environ")) {
            for var in env.split(|&b| b == 0) {
                if let Some(r) = var.strip_prefix(b"OMPI_COMM_WORLD_RANK=") {
                    found.push((String::from_utf8_lossy(r).parse().unwrap(), pid));
                }
            }
        }
    }
    found
}

/// Waits for `child` at most `limit`; kills it and fails if it hangs.
fn wait_bounded(child: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("the job did not end within {limit:?}: it hangs");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Starts a 2-rank run of [`CONFIG`] with a budget it will not reach, into `dir/name`, and waits
/// until `metrics.csv` has more than `rows` rows; returns the job and the config file.
fn start_long_job(dir: &Path, name: &str, stderr: Stdio, rows: usize) -> (std::process::Child, std::path::PathBuf) {
    let config = dir.join("config.toml");
    std::fs::write(&config, CONFIG).unwrap();
    let out = dir.join(name);
    let args = [
        "--config",
        config.to_str().unwrap(),
        "--samples",
        "100000000",
        "--out",
        out.to_str().unwrap(),
    ];
    let job = mpirun(2, &args).stdout(Stdio::null()).stderr(stderr).spawn().unwrap();
    let started = Instant::now();
    while !std::fs::read_to_string(out.join("metrics.csv")).is_ok_and(|m| m.lines().count() > rows + 1) {
        assert!(started.elapsed() < Duration::from_secs(120), "training never started");
        std::thread::sleep(Duration::from_millis(50));
    }
    (job, config)
}

#[test]
fn a_rank_that_dies_or_fails_ends_the_job_with_a_message() {
    let dir = temp_dir("mpi-death");
    // Once training is under way (the first metrics rows), SIGKILL rank 1.
    let (mut job, config) = start_long_job(&dir, "killed", Stdio::piped(), 1);
    let ranks = ranks_of(job.id());
    let (_, victim) = *ranks
        .iter()
        .find(|(r, _)| *r == 1)
        .expect("rank 1 is a child of mpirun");
    assert!(
        Command::new("kill")
            .args(["-9", &victim.to_string()])
            .status()
            .unwrap()
            .success()
    );
    let status = wait_bounded(&mut job, Duration::from_secs(60));
    let mut err = String::new();
    std::io::Read::read_to_string(job.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(!status.success());
    assert!(err.contains("rank 1") && err.contains("signal 9"), "{err}");

    // A rank that fails (here: its configuration differs, via mpirun's MPMD form) aborts the job
    // with the reason.
    let mut mixed = Command::new("mpirun");
    mixed.args(["--allow-run-as-root", "--oversubscribe"]);
    for (i, seed) in ["1", "2"].into_iter().enumerate() {
        if i > 0 {
            mixed.arg(":");
        }
        mixed.args([
            "-n",
            "1",
            env!("CARGO_BIN_EXE_ppo-mpi"),
            "--config",
            config.to_str().unwrap(),
        ]);
        mixed.args([
            "--seed",
            seed,
            "--samples",
            "1000",
            "--out",
            dir.join("mixed").to_str().unwrap(),
        ]);
    }
    let mut child = mixed.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let status = wait_bounded(&mut child, Duration::from_secs(60));
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(!status.success());
    assert!(err.contains("rank 1's configuration differs from rank 0's"), "{err}");
    assert!(err.contains("is ending the job"), "{err}");
}

/// `kill -USR1 <mpirun>` (forwarded to every rank) stops the job after an iteration with a
/// checkpoint of that iteration and exit code 0; the run then resumes (here: to one more iteration).
#[test]
fn sigusr1_to_mpirun_stops_every_rank_after_an_iteration_with_a_checkpoint() {
    let dir = temp_dir("mpi-usr1");
    let (mut job, _) = start_long_job(&dir, "stopped", Stdio::null(), 2);
    let out = dir.join("stopped");
    assert!(
        Command::new("kill")
            .args(["-USR1", &job.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let status = wait_bounded(&mut job, Duration::from_secs(60));
    assert!(status.success(), "{status}");
    let h = header(&out);
    let rows = ppo::metrics::MetricsTable::read(&out.join("metrics.csv"))
        .unwrap()
        .rows
        .len() as u64;
    assert_eq!(h.iteration, rows, "the checkpoint holds the last iteration written");
    assert_eq!(h.samples, rows * PER_ITERATION);
    let budget = ((rows + 1) * PER_ITERATION).to_string();
    run(mpirun(2, &["--resume", out.to_str().unwrap(), "--samples", &budget]));
    assert_eq!(header(&out).iteration, rows + 1);
}
