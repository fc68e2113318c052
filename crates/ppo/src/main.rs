//! `ppo`: train, resume, evaluate and plot (see `ppo --help`). One process; `ppo-mpi`
//! (`crates/ppo-mpi`) is the same program as one rank of an MPI job.
use std::process::ExitCode;

fn main() -> ExitCode {
    ppo::app::main(&ppo::app::Launcher {
        program: "ppo",
        ranks: ppo::app::single_process,
        stop_signals: |_| Ok(()),
    })
}
