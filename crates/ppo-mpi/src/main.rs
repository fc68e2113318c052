//! `ppo-mpi`: `ppo` as one rank of an MPI job (`mpirun -n N ppo-mpi …`; see `ppo-mpi --help`, which
//! is `ppo`'s). Started without an MPI launcher it trains alone, as `ppo` does.
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use ppo::collective::{Collective, Single};
use ppo_mpi::{MpiWorld, abort_world};

fn main() -> ExitCode {
    ppo::app::main(&ppo::app::Launcher {
        program: "ppo-mpi",
        ranks,
        stop_signals,
    })
}

/// MPI's world when started by an MPI launcher, else one process.
fn ranks() -> anyhow::Result<Arc<dyn Collective>> {
    if !ppo::collective::launched_by_mpi() {
        return Ok(Arc::new(Single));
    }
    let world = MpiWorld::init().map_err(anyhow::Error::msg)?;
    if world.size() > 1 {
        // A panic on one rank (a bug) must not leave the others waiting: report it, end the job.
        let (rank, size) = (world.rank(), world.size());
        let default_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            default_hook(info);
            eprintln!("rank {rank} of {size} panicked; ending the job (MPI_Abort)");
            abort_world(3);
        }));
        eprintln!("rank {rank} of {size} on {}", world.processor_name());
    }
    Ok(Arc::new(world))
}

/// mpirun ends a job on Ctrl-C at once (SIGTERM, then SIGKILL); it forwards SIGUSR1, so
/// `kill -USR1 <mpirun>` stops every rank after the iteration, with a checkpoint. SIGTERM (Slurm's
/// time limit, `scancel`) asks the same, if the launcher leaves the time.
fn stop_signals(stop: &Arc<AtomicBool>) -> anyhow::Result<()> {
    for signal in [signal_hook::consts::SIGUSR1, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone())?;
    }
    Ok(())
}
