//! `kinematics check FILE…`: the clip checker.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use kinematics::{CharacterFiles, ClipFile, check_clip, humanoid3d, load_character};

#[derive(Parser)]
#[command(name = "kinematics", about = "Inspect DeepMimic-format motion clips")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check clip files: timing, quaternions, ground penetration, drift, loop closure.
    Check {
        /// Clip files (DeepMimic JSON).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print one JSON report per file instead of text.
        #[arg(long)]
        json: bool,
        /// DeepMimic character file to check against (default: built-in humanoid3d).
        #[arg(long)]
        character: Option<PathBuf>,
        /// DeepMimic controller file for that character (gains; not needed for checking).
        #[arg(long, requires = "character")]
        controller: Option<PathBuf>,
        /// Exit with status 1 when a clip has warnings, not only when it is malformed.
        #[arg(long)]
        strict: bool,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let Command::Check {
        files,
        json,
        character,
        controller,
        strict,
    } = cli.command;
    let skeleton = match &character {
        Some(c) => load_character(&CharacterFiles {
            character: c,
            controller: controller.as_deref(),
            fall_contact_bodies: None,
        })
        .context("loading the character")?,
        None => humanoid3d(),
    };
    let mut failed = false;
    let mut warned = false;
    for path in &files {
        match ClipFile::read(path, &skeleton) {
            Ok(file) => {
                let report = check_clip(&file, &skeleton);
                warned |= !report.warnings.is_empty();
                if json {
                    println!("{}", serde_json::to_string(&report)?);
                } else {
                    print!("{}", report.to_text());
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                failed = true;
            }
        }
    }
    Ok(if failed {
        ExitCode::from(2)
    } else if strict && warned {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
