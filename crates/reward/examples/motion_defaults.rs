//! The measurement behind the motion-encoding defaults (window `T`, scale `k_m`).
//!
//! For each clip and window, a candidate plays the reference late by `lag` seconds (the typical error
//! of an under-trained policy) and another stands frozen in the pose it had at the start. Both are
//! stepped at 30 Hz for two cycles; the table prints, averaged over the active steps:
//! - `|e|`: RMS keypoint movement of the reference over the window (the signal the term compares;
//!   it is the square root of the frozen candidate's error);
//! - `err(lag)`: the motion error `(1/K)Σ‖ê−e‖²` of the lagging candidate, and `r_m` at the default
//!   `k_m`; the pose reward of that candidate for scale;
//! - `err(frozen)`: the same for the frozen candidate.
//!
//! `cargo run --release -p reward --example motion_defaults`
use std::path::PathBuf;

use kinematics::{CharacterState, Clip, ClipOptions, humanoid3d};
use reward::{ImitationReward, RewardConfig};

fn main() -> anyhow::Result<()> {
    let s = humanoid3d();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../motions");
    let dt = 1.0 / 30.0;
    println!("clip      T[s]   |e|[m]  err(lag 0.1s)  r_m(lag)  pose(lag)  err(lag 1/30s)  err(frozen)  r_m(frozen)");
    for name in ["walk", "spinkick", "run", "backflip"] {
        let clip = Clip::load(&root.join(format!("humanoid3d_{name}.txt")), &s, ClipOptions::default())?;
        for window in [0.1, 0.2, 0.3, 0.5, 0.75, 1.0] {
            let mut config = RewardConfig::default().with_motion(true);
            config.motion.window_s = window;
            let reward = ImitationReward::new(&s, config)?;
            let run = |candidate: &dyn Fn(f64) -> f64| -> anyhow::Result<(f64, f64)> {
                let mut h = reward.motion_history(dt);
                let (mut a, mut b) = (CharacterState::new(&s), CharacterState::new(&s));
                let (mut err, mut pose, mut n) = (0.0, 0.0, 0);
                let steps = (2.0 * clip.duration_s() / dt) as usize;
                for i in 0..steps {
                    let t = 1.0 + i as f64 * dt;
                    a.set_from_clip(&clip, candidate(t), &s);
                    b.set_from_clip(&clip, t, &s);
                    let r = reward.step(&mut h, t, &a, &b)?;
                    if let Some(m) = r.errors.motion {
                        err += f64::from(m.mean_squared);
                        pose += f64::from(r.pose);
                        n += 1;
                    }
                }
                Ok((err / n as f64, pose / n as f64))
            };
            let (lag, pose_lag) = run(&|t| t - 0.1)?;
            let (lag1, _) = run(&|t| t - dt)?;
            let (frozen, _) = run(&|_| 1.0)?;
            // The frozen candidate's error is the reference's own mean squared movement.
            let k = reward.config().motion.scale as f64;
            println!(
                "{name:<9} {window:>4.2}  {:>7.3}  {lag:>13.4}  {:>8.3}  {pose_lag:>9.3}  {lag1:>14.4}  {frozen:>11.4}  {:>11.3}",
                frozen.sqrt(),
                (-k * lag).exp(),
                (-k * frozen).exp()
            );
        }
    }
    Ok(())
}
