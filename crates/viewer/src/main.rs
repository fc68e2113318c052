//! `viewer`: the mimic viewer. With no arguments it plays the shipped walk policy beside its
//! reference (the walk clip where no policy is shipped).

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Parser;
use viewer::screenshot::ScriptedApp;
use viewer::{Mode, ViewerApp, ViewerOptions};

/// Watch motion clips, trained policies and training curves.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Clip to play: a shipped name (walk, spinkick, …) or a clip file.
    #[arg(long)]
    clip: Option<String>,
    /// Run directory (or checkpoint file) to load: its policy plays in policy mode and its curves
    /// show in training mode. Repeat it to overlay several runs' curves (the first one's policy plays).
    #[arg(long)]
    run: Vec<PathBuf>,
    /// A shipped policy by name (walk, backflip, …: `policies/NAME.mimic`) or a policy file, played
    /// live beside its reference. With no --clip, --run or --policy, the walk policy plays.
    #[arg(long, conflicts_with = "run")]
    policy: Option<PathBuf>,
    /// Mode to open in (default: policy with --run or --policy, clip otherwise).
    #[arg(long, value_enum)]
    mode: Option<Mode>,
    /// Clip mode: start paused at this clip time (s). Policy mode: run the policy this long, then pause.
    #[arg(long)]
    time: Option<f64>,
    /// Policy mode: phase in [0, 1] that episodes start from.
    #[arg(long)]
    phase: Option<f64>,
    /// Policy mode: where the reference is drawn.
    #[arg(long, value_enum)]
    ghost: Option<viewer::policy_mode::GhostDisplay>,
    /// Folder whose run directories training mode lists.
    #[arg(long, default_value = "runs")]
    runs_dir: PathBuf,
    /// Render one frame into this PNG file and exit (under a display or `xvfb-run`).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// With --screenshot and a policy: save a strip of N pictures of the 3D view instead, the
    /// policy paused at N times spread over one clip length (the reference beside it, unless
    /// --ghost says otherwise).
    #[arg(long, value_name = "N", requires = "screenshot", conflicts_with = "phase", value_parser = clap::value_parser!(u32).range(1..=32))]
    filmstrip: Option<u32>,
    /// Play continuously for this many frames, print the frame rate, then exit (or take the
    /// screenshot).
    #[arg(long, value_name = "N")]
    measure_frames: Option<u32>,
    /// Window size in points, `WIDTHxHEIGHT`.
    #[arg(long, default_value = "1120x700")]
    size: String,
}

fn parse_size(s: &str) -> anyhow::Result<[f32; 2]> {
    let (w, h) = s
        .split_once('x')
        .with_context(|| format!("--size {s:?}: expected WIDTHxHEIGHT, e.g. 1280x800"))?;
    let (w, h): (f32, f32) = (w.trim().parse()?, h.trim().parse()?);
    if !(w >= 200.0 && h >= 150.0) {
        bail!("--size {s:?}: at least 200x150");
    }
    Ok([w, h])
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let size = parse_size(&args.size)?;
    if let Some(t) = args.time
        && !(t.is_finite() && (0.0..=3600.0).contains(&t))
    {
        // The policy runs this long before the window opens: a bound on the loop.
        bail!("--time {t}: expected 0 to 3600 seconds");
    }
    // With nothing named, open on the shipped walk policy (if this checkout has it), live.
    let policy = args.policy.or_else(|| {
        (args.clip.is_none() && args.run.is_empty() && ppo::run::shipped_policies().iter().any(|p| p == "walk"))
            .then(|| PathBuf::from("walk"))
    });
    let options = ViewerOptions {
        policy,
        clip: args.clip,
        runs: args.run,
        mode: args.mode,
        time_s: args.time,
        phase: args.phase,
        runs_root: Some(args.runs_dir),
        no_error_colours: false,
        ghost: args
            .ghost
            .or(args.filmstrip.map(|_| viewer::policy_mode::GhostDisplay::SideBySide)),
    };
    let app = ViewerApp::new(&options);
    if let Some(policy) = &options.policy
        && app.policy.is_none()
        && (args.screenshot.is_some() || args.measure_frames.is_some())
    {
        // A script (a CI screenshot) must not pass on a picture of the error.
        bail!("--policy {}: not loaded (the reason is above)", policy.display());
    }
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size(size)
            .with_title("mimic viewer"),
        renderer: eframe::Renderer::Glow,
        ..Default::default()
    };
    if args.screenshot.is_none() && args.measure_frames.is_none() {
        return eframe::run_native("mimic viewer", native, Box::new(|_cc| Ok(Box::new(app))))
            .map_err(|e| anyhow::anyhow!("cannot open a window: {e}"));
    }
    let mut scripted = ScriptedApp::new(app, args.screenshot.clone(), args.measure_frames.unwrap_or(0));
    if let Some(n) = args.filmstrip {
        scripted = scripted.with_filmstrip(n);
    }
    let outcome = scripted.outcome.clone();
    eframe::run_native("mimic viewer", native, Box::new(|_cc| Ok(Box::new(scripted))))
        .map_err(|e| anyhow::anyhow!("cannot open a window (without a display, run under `xvfb-run -a`): {e}"))?;
    let result = outcome.lock().ok().and_then(|mut o| o.take());
    match (result, args.screenshot) {
        (Some(Ok(())), Some(path)) => {
            eprintln!("viewer: wrote {}", path.display());
            Ok(())
        }
        (Some(Ok(())), None) => Ok(()),
        (Some(Err(e)), _) => bail!("screenshot: {e}"),
        (None, _) => bail!("the window closed before the script finished"),
    }
}
