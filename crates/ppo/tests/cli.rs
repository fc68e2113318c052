//! The `ppo` program's launch: it trains alone, so an MPI launcher's copies are refused with a
//! message that names `ppo-mpi` (the program that runs as one rank of an MPI job), before any of
//! them could train into the same directory.
mod common;
use common::{ppo, temp_dir};

#[test]
fn ppo_started_as_one_of_several_mpi_ranks_refuses_and_names_ppo_mpi() {
    let dir = temp_dir("cli-mpi-refusal");
    let out = dir.join("run");
    let args = [
        "--clip",
        "no-such-clip",
        "--samples",
        "100",
        "--out",
        out.to_str().unwrap(),
    ];
    // Rank 1 of 2 under Open MPI's mpirun.
    let refused = ppo(&args)
        .env("OMPI_COMM_WORLD_SIZE", "2")
        .env("OMPI_COMM_WORLD_RANK", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(err.contains("ppo-mpi") && err.contains("several ranks"), "{err}");
    assert!(!out.exists(), "a refused rank wrote {}", out.display());
    // Control: the same command as the only rank gets past the launch check and fails on the clip.
    let alone = ppo(&args).env("OMPI_COMM_WORLD_SIZE", "1").output().unwrap();
    let err = String::from_utf8_lossy(&alone.stderr);
    assert_eq!(alone.status.code(), Some(2), "{err}");
    assert!(!err.contains("several ranks") && err.contains("no-such-clip"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_zero_budget_and_far_more_threads_than_cores_are_refused_before_anything_runs() {
    let dir = temp_dir("cli-refusals");
    for (args, needle) in [
        (vec!["--samples", "0"], "samples: expected a positive number"),
        (
            vec!["--samples", "4096", "--threads", "999"],
            "threads: expected 0 (all cores) or at most",
        ),
    ] {
        let out = dir.join("run");
        let mut all = vec!["--clip", "walk", "--out", out.to_str().unwrap()];
        all.extend(args.iter().copied());
        let started = std::time::Instant::now();
        let run = ppo(&all).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
        eprintln!("{args:?} refused in {:.2} s", started.elapsed().as_secs_f64());
    }
    // Control: as many threads as the cap allows get past the check (and fail on the clip).
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let at_cap = (ppo::config::MAX_THREADS_PER_CORE * cores).to_string();
    let out = dir.join("control");
    let out = out.to_str().unwrap();
    let run = ppo(&[
        "--clip",
        "no-such-clip",
        "--samples",
        "4096",
        "--threads",
        &at_cap,
        "--out",
        out,
    ])
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!err.contains("threads:") && err.contains("no-such-clip"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An installed `ppo` (`cargo install --path crates/ppo`) trains a shipped clip from any directory:
/// the clips and their settings are compiled in. Here the binary is copied out of the build tree
/// and run from an empty directory. Control: a clip name that is not shipped is refused there,
/// listing the shipped ones.
#[test]
fn a_copied_binary_trains_a_shipped_clip_from_another_directory() {
    let dir = temp_dir("cli-installed");
    let bin = dir.join("ppo");
    std::fs::copy(env!("CARGO_BIN_EXE_ppo"), &bin).unwrap();
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::write(
        elsewhere.join("tiny.toml"),
        "num_envs = 2\nnum_steps = 128\nhidden = [8]\nminibatch_size = 128\nthreads = 1\ntest_every = 0\nfinal_episodes = 0\n",
    )
    .unwrap();
    // Another test's child, forked while the copy was open for writing, can hold the file open
    // until it execs: Linux then refuses to run it ("text file busy") for a moment.
    let output = |args: &[&str]| {
        for _ in 0..100 {
            match std::process::Command::new(&bin)
                .current_dir(&elsewhere)
                .args(args)
                .output()
            {
                Err(e) if e.kind() == std::io::ErrorKind::ExecutableFileBusy => {
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
                other => return other.unwrap(),
            }
        }
        panic!("{} stayed busy for 2 s", bin.display());
    };
    let run = output(&[
        "--clip",
        "walk",
        "--samples",
        "256",
        "--config",
        "tiny.toml",
        "--out",
        "run",
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(elsewhere.join("run/metrics.csv").is_file());
    let run = output(&["--clip", "moonwalk", "--samples", "256", "--out", "other"]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("moonwalk") && err.contains("spinkick, walk"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--eval NAME` where NAME is also a directory here evaluates that directory (a run), never the
/// shipped policy of the same name. Control: from a directory without it, the name is the shipped
/// policy.
#[test]
fn a_run_directory_is_not_shadowed_by_a_shipped_policy_of_its_name() {
    let dir = temp_dir("cli-eval-shadow");
    std::fs::create_dir_all(dir.join("walk")).unwrap();
    let run = ppo(&["--eval", "walk", "--episodes", "1"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("no checkpoint there"), "{err}");
    let elsewhere = dir.join("empty");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let run = ppo(&["--eval", "walk", "--episodes", "1"])
        .current_dir(&elsewhere)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}
