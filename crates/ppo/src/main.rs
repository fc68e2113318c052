//! `ppo`: train, resume, evaluate and plot (see `ppo --help`).
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Parser;
use ppo::cli::{Cli, Command};
use ppo::collective::{Collective, Single};
use ppo::run::{evaluate_run, plot_runs, resume_config, train_run_on};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let comm = match ranks() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    match run(cli, comm.clone()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if comm.size() > 1 => {
            // The other ranks would wait in their next collective call forever: end the job.
            eprintln!(
                "error on rank {} of {}: {e:#}\nrank {} is ending the job (MPI_Abort)",
                comm.rank(),
                comm.size(),
                comm.rank()
            );
            comm.abort(2)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The ranks of this run: MPI's world when started by an MPI launcher (with the `mpi` feature),
/// else one process.
#[cfg(feature = "mpi")]
fn ranks() -> anyhow::Result<Arc<dyn Collective>> {
    if !ppo::collective::launched_by_mpi() {
        return Ok(Arc::new(Single));
    }
    let world = ppo::collective::mpi::MpiWorld::init().map_err(anyhow::Error::msg)?;
    if world.size() > 1 {
        // A panic on one rank (a bug) must not leave the others waiting: report it, end the job.
        let (rank, size) = (world.rank(), world.size());
        let default_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            default_hook(info);
            eprintln!("rank {rank} of {size} panicked; ending the job (MPI_Abort)");
            ppo::collective::mpi::abort_world(3);
        }));
        eprintln!("rank {rank} of {size} on {}", world.processor_name());
    }
    Ok(Arc::new(world))
}

/// The ranks of this run: one process (this binary was built without the `mpi` feature, so an MPI
/// launcher's N copies would each train alone into the same directory: refused).
#[cfg(not(feature = "mpi"))]
fn ranks() -> anyhow::Result<Arc<dyn Collective>> {
    if ppo::collective::launched_as_one_of_several() {
        anyhow::bail!(
            "started by mpirun with several ranks, but this ppo was built without MPI: \
             build it with `cargo build --release -p ppo --features mpi` (docs/scale-out.md)"
        );
    }
    Ok(Arc::new(Single))
}

fn run(cli: Cli, comm: Arc<dyn Collective>) -> anyhow::Result<()> {
    if comm.size() > 1 && (cli.command.is_some() || cli.eval.is_some()) {
        anyhow::bail!("under mpirun, ppo only trains: run plot, report, experiment and --eval without mpirun");
    }
    match &cli.command {
        Some(Command::Plot { runs, out, column }) => {
            plot_runs(runs, column, out)?;
            println!("wrote {}", out.display());
            return Ok(());
        }
        Some(Command::Report { dir }) => {
            let summary = ppo::report::write_report(dir)?;
            println!("wrote {}", summary.report.display());
            return Ok(());
        }
        Some(Command::Experiment { file, out }) => {
            let experiment = ppo::experiment::Experiment::load(file, out.as_deref())?;
            let stop = stop_on_ctrl_c()?;
            let states = experiment.run(&stop)?;
            let finished = states
                .iter()
                .filter(|(_, s)| {
                    matches!(
                        s,
                        ppo::experiment::RunState::Finished | ppo::experiment::RunState::Recorded
                    )
                })
                .count();
            eprintln!("{finished} of {} runs finished", states.len());
            let summary = ppo::report::write_report(&experiment.dir)?;
            println!("wrote {}", summary.report.display());
            return Ok(());
        }
        None => {}
    }
    if let Some(path) = &cli.eval {
        let e = evaluate_run(path, cli.episodes, cli.live)?;
        println!("{}", serde_json::to_string_pretty(&e)?);
        return Ok(());
    }
    cli.check_resume_flags()?;
    let (config, out, resume) = match &cli.resume {
        Some(dir) => {
            let mut c = resume_config(dir, cli.samples)?;
            if let Some(threads) = cli.threads {
                c.threads = threads;
            }
            (c, dir.clone(), true)
        }
        None => {
            let c = cli.resolve()?;
            let out = cli.out_dir(&c);
            (c, out, false)
        }
    };
    if config.threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(config.threads)
            .build_global()?;
    }
    let stop = stop_on_ctrl_c()?;
    #[cfg(feature = "mpi")]
    if comm.size() > 1 {
        // mpirun ends a job on Ctrl-C at once (SIGTERM, then SIGKILL); it forwards SIGUSR1, so
        // `kill -USR1 <mpirun>` stops every rank after the iteration, with a checkpoint. SIGTERM
        // (Slurm's time limit, `scancel`) asks the same, if the launcher leaves the time.
        for signal in [signal_hook::consts::SIGUSR1, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(signal, stop.clone())?;
        }
    }
    if comm.rank() == 0 {
        eprintln!("run directory: {}", out.display());
    }
    train_run_on(config, &out, resume, &stop, comm)
}

/// A flag raised by the first Ctrl-C (runs finish their iteration and checkpoint); a second quits.
fn stop_on_ctrl_c() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: finishing this iteration and saving a checkpoint (Ctrl-C again to quit at once)");
    })?;
    Ok(stop)
}
