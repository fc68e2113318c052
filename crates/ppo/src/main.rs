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
    if let Some(Command::Plot { runs, out, column }) = &cli.command {
        plot_runs(runs, column, out)?;
        println!("wrote {}", out.display());
        return Ok(());
    }
    if let Some(path) = &cli.eval {
        let e = evaluate_run(path, cli.episodes)?;
        println!("{}", serde_json::to_string_pretty(&e)?);
        return Ok(());
    }
    let (config, out, resume) = match &cli.resume {
        Some(dir) => (resume_config(dir, cli.samples)?, dir.clone(), true),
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
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: finishing this iteration and saving a checkpoint (Ctrl-C again to quit at once)");
    })?;
    eprintln!("run directory: {}", out.display());
    train_run(config, &out, resume, &stop)
}
