//! `ppo`: train, resume, evaluate and plot (see `ppo --help`).
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Parser;
use ppo::cli::{Cli, Command};
use ppo::run::{evaluate_run, plot_runs, resume_config, train_run};

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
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
                .filter(|(_, s)| *s == ppo::experiment::RunState::Finished)
                .count();
            eprintln!("{finished} of {} runs finished", states.len());
            let summary = ppo::report::write_report(&experiment.dir)?;
            println!("wrote {}", summary.report.display());
            return Ok(());
        }
        None => {}
    }
    if let Some(path) = &cli.eval {
        let e = evaluate_run(path, cli.episodes)?;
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
    eprintln!("run directory: {}", out.display());
    train_run(config, &out, resume, &stop)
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
