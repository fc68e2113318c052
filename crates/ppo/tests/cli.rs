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
