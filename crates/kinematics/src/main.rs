//! `kinematics check FILE…`: the clip checker; `kinematics import-bvh FILE --out CLIP`: BVH motion
//! capture retargeted onto humanoid3d, then checked.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use kinematics::bvh::{Bvh, JointMap, RetargetOptions, RetargetReport, retarget};
use kinematics::{CharacterFiles, ClipFile, LoopMode, check_clip, humanoid3d, load_character};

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
    /// Retarget a BVH file onto humanoid3d and write a clip (then check it).
    ImportBvh {
        /// The BVH file.
        file: PathBuf,
        /// The clip to write (DeepMimic JSON).
        #[arg(long)]
        out: PathBuf,
        /// A TOML joint map (`chest = "Spine1"`, …) instead of the built-in name families.
        #[arg(long)]
        map: Option<PathBuf>,
        /// Frame whose pose is the source's rest pose (for example 0 for cgspeed's T-pose frame);
        /// default: all channels zero.
        #[arg(long)]
        rest_frame: Option<usize>,
        /// Source frames to drop at the start (1 drops a T-pose frame).
        #[arg(long, default_value_t = 0)]
        skip: usize,
        /// One past the last source frame to use (default: the end).
        #[arg(long)]
        end: Option<usize>,
        /// Frame rate of the clip (Hz).
        #[arg(long, default_value_t = 30.0)]
        rate: f64,
        /// Loop mode of the clip: `none` (one-shot) or `wrap` (cyclic: pick a frame range that is
        /// one cycle).
        #[arg(long = "loop", default_value = "none")]
        loop_mode: String,
        /// Print the import and check reports as JSON.
        #[arg(long)]
        json: bool,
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
    let (files, json, character, controller, strict) = match cli.command {
        Command::Check {
            files,
            json,
            character,
            controller,
            strict,
        } => (files, json, character, controller, strict),
        Command::ImportBvh {
            file,
            out,
            map,
            rest_frame,
            skip,
            end,
            rate,
            loop_mode,
            json,
        } => {
            let loop_mode = match loop_mode.as_str() {
                "none" => LoopMode::None,
                "wrap" => LoopMode::Wrap,
                other => anyhow::bail!("--loop: expected none or wrap, found {other:?}"),
            };
            let options = RetargetOptions {
                rest_frame,
                first_frame: skip,
                end_frame: end,
                rate_hz: rate,
                loop_mode,
            };
            return import_bvh(&file, &out, map.as_deref(), &options, json);
        }
    };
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

fn import_bvh(
    file: &std::path::Path,
    out: &std::path::Path,
    map: Option<&std::path::Path>,
    options: &RetargetOptions,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let skeleton = humanoid3d();
    let bvh = Bvh::read(file)?;
    let map = match map {
        None => JointMap::detect(&bvh)?,
        Some(m) => {
            let text = std::fs::read_to_string(m).with_context(|| format!("reading {}", m.display()))?;
            JointMap::from_toml(&text, &m.display().to_string(), &bvh)?
        }
    };
    let result = retarget(&bvh, &map, &skeleton, options)?;
    let text = result.clip.to_text();
    std::fs::write(out, &text).with_context(|| format!("writing {}", out.display()))?;
    // Read back what was written, as training will, and check it.
    let written = ClipFile::read(out, &skeleton)?;
    let check = check_clip(&written, &skeleton);
    if json {
        println!("{}", serde_json::json!({ "import": result.report, "check": check }));
    } else {
        print!("{}", import_text(&result.report, file, out));
        print!("{}", check.to_text());
    }
    Ok(ExitCode::SUCCESS)
}

fn import_text(r: &RetargetReport, file: &std::path::Path, out: &std::path::Path) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "{} → {}", file.display(), out.display());
    let _ = writeln!(s, "  joint map: {}", r.family);
    for (t, src) in &r.mapping {
        let _ = writeln!(s, "    {t:<15} ← {src}");
    }
    let _ = writeln!(
        s,
        "  source frames {}..{} at {:.1} Hz → {} frames at {:.1} Hz",
        r.source_frames.0, r.source_frames.1, r.source_rate_hz, r.frames, r.rate_hz
    );
    let f = |v: [f64; 3]| format!("({:.2}, {:.2}, {:.2})", v[0], v[1], v[2]);
    let _ = writeln!(
        s,
        "  source axes: up {}, forward {}; leg {:.3} units → scale {:.5} m per unit",
        f(r.source_up),
        f(r.source_forward),
        r.source_leg_length,
        r.scale_m_per_unit
    );
    for ((name, mean, max), (_, lo, hi)) in r.hinge_dropped_deg.iter().zip(&r.hinge_range_deg) {
        let _ = writeln!(
            s,
            "  {name:<12} angle {lo:7.1}° to {hi:6.1}°; rotation off the hinge dropped: mean {mean:.1}°, max {max:.1}°"
        );
    }
    let _ = writeln!(
        s,
        "  ground: floor slope {:+.2} cm/m levelled, shifted {:+.3} m so the lowest body point touches it; median lowest point {:.3} m",
        r.floor_slope * 100.0,
        r.ground_shift_m,
        r.median_lowest_point_m
    );
    let _ = writeln!(
        s,
        "  mapped joints against the source with humanoid3d's bone lengths: mean {:.3} m, max {:.3} m",
        r.position_error_m.0, r.position_error_m.1
    );
    let per: Vec<String> = r
        .position_error_by_joint_m
        .iter()
        .skip(1)
        .map(|(name, e)| format!("{name} {:.0}", e * 1000.0))
        .collect();
    let _ = writeln!(s, "    per joint (mm): {}", per.join(", "));
    s
}
