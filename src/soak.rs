//! The hostile-action soak: every shipped clip's environment driven by random, extreme and
//! non-finite actions and random pushes, checking after every step that nothing panicked, every
//! accepted step produced finite observations and a reward in [0, 1], every rejected action left the
//! environment untouched, and every episode ended with a typed [`StepOutcome`].
//!
//! `cargo run --release --example hostile_soak -- --steps 10000000` runs the long version (figures in
//! `docs/reliability.md`); `tests/soak.rs` runs a short one in CI.

use std::sync::Arc;

use glam::Vec3;
use kinematics::{Clip, Skeleton};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sim::{EnvConfig, ImitationEnv, StepOutcome};

/// Counts of one soak.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SoakReport {
    /// Control steps taken (accepted actions).
    pub steps: u64,
    /// Actions rejected as non-finite (nothing moved).
    pub rejected: u64,
    /// Pushes applied (finite impulses; non-finite ones are ignored by the environment and counted
    /// in `ignored_pushes`).
    pub pushes: u64,
    /// Non-finite pushes offered.
    pub ignored_pushes: u64,
    /// Episodes ended by a fall.
    pub fell: u64,
    /// Episodes ended by divergence.
    pub diverged: u64,
    /// Episodes ended by a one-shot clip's end.
    pub clip_ended: u64,
    /// Episodes ended by the time limit.
    pub time_limit: u64,
    /// Contract violations found (empty is a pass): clip, step and what was wrong.
    pub violations: Vec<String>,
}

impl SoakReport {
    fn add(&mut self, o: &SoakReport) {
        self.steps += o.steps;
        self.rejected += o.rejected;
        self.pushes += o.pushes;
        self.ignored_pushes += o.ignored_pushes;
        self.fell += o.fell;
        self.diverged += o.diverged;
        self.clip_ended += o.clip_ended;
        self.time_limit += o.time_limit;
        self.violations.extend(o.violations.iter().cloned());
    }

    /// Episodes ended, of every kind.
    #[must_use]
    pub fn episodes(&self) -> u64 {
        self.fell + self.diverged + self.clip_ended + self.time_limit
    }
}

/// The kinds of action the soak sends, drawn per step.
fn hostile_action(rng: &mut ChaCha8Rng, env: &ImitationEnv, action: &mut [f32]) -> bool {
    let dims = &env.action_space().dims;
    let kind = rng.random_range(0..100);
    match kind {
        // Uniform inside the bounds.
        0..40 => {
            for (a, d) in action.iter_mut().zip(dims) {
                *a = rng.random_range(d.low..=d.high);
            }
        }
        // Extreme but finite: far past the bounds, up to f32::MAX.
        40..65 => {
            const EXTREME: [f32; 6] = [1e3, -1e3, 1e30, -1e30, f32::MAX, f32::MIN];
            for a in action.iter_mut() {
                *a = EXTREME[rng.random_range(0..EXTREME.len())];
            }
        }
        // Bang-bang at the bounds.
        65..80 => {
            for (a, d) in action.iter_mut().zip(dims) {
                *a = if rng.random::<bool>() { d.low } else { d.high };
            }
        }
        // One non-finite entry in an otherwise good action: must be rejected.
        80..90 => {
            for (a, d) in action.iter_mut().zip(dims) {
                *a = rng.random_range(d.low..=d.high);
            }
            let i = rng.random_range(0..action.len());
            action[i] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][rng.random_range(0..3)];
            return false;
        }
        // The previous action again (sustained effort).
        _ => {}
    }
    true
}

/// Soaks one clip for `steps` control steps (with the motion term on when `motion`).
#[must_use]
pub fn soak_clip(
    skeleton: &Arc<Skeleton>,
    clip: &Arc<Clip>,
    name: &str,
    motion: bool,
    steps: u64,
    seed: u64,
) -> SoakReport {
    let mut config = EnvConfig::default();
    config.reward = config.reward.with_motion(motion);
    let mut env = match ImitationEnv::new(skeleton.clone(), clip.clone(), config, seed, 0) {
        Ok(e) => e,
        Err(e) => {
            return SoakReport {
                violations: vec![format!("{name}: could not build the environment: {e}")],
                ..SoakReport::default()
            };
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut report = SoakReport::default();
    let mut obs = vec![0.0_f32; env.observation_len()];
    let mut before = obs.clone();
    let mut action = vec![0.0_f32; env.action_space().dims.len()];
    env.reset(&mut obs);
    let num_bodies = skeleton.num_joints();
    let violation = |report: &mut SoakReport, step: u64, what: String| {
        if report.violations.len() < 20 {
            report.violations.push(format!("{name}: step {step}: {what}"));
        }
    };
    while report.steps < steps {
        let step = report.steps;
        if rng.random_range(0..100) < 5 {
            let body = rng.random_range(0..num_bodies + 2); // sometimes out of range: ignored
            let dir = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if rng.random_range(0..10) == 0 {
                env.apply_impulse(body, Vec3::new(f32::NAN, 0.0, f32::INFINITY));
                report.ignored_pushes += 1;
            } else {
                // Up to 300 N·s: a 45 kg character flung at several metres per second.
                env.apply_impulse(body, dir * rng.random_range(0.0..300.0_f32));
                report.pushes += 1;
            }
        }
        let finite = hostile_action(&mut rng, &env, &mut action);
        before.copy_from_slice(&obs);
        match env.step(&action, &mut obs) {
            Err(e) => {
                if finite {
                    violation(&mut report, step, format!("a finite action was rejected: {e}"));
                }
                if obs != before {
                    violation(&mut report, step, "a rejected action changed the observation".into());
                }
                report.rejected += 1;
                // Make the next action a fresh one (the rejected one is not "previous").
                action.fill(0.0);
            }
            Ok(r) => {
                if !finite {
                    violation(&mut report, step, "a non-finite action was accepted".into());
                }
                if let Some(i) = obs.iter().position(|x| !x.is_finite()) {
                    violation(&mut report, step, format!("observation {i} is {}", obs[i]));
                }
                if !(r.reward.is_finite() && (0.0..=1.0 + 1e-6).contains(&r.reward)) {
                    violation(&mut report, step, format!("reward {} outside [0, 1]", r.reward));
                }
                report.steps += 1;
                let ended = match r.outcome {
                    StepOutcome::Running => false,
                    StepOutcome::Fell => {
                        report.fell += 1;
                        true
                    }
                    StepOutcome::Diverged => {
                        report.diverged += 1;
                        true
                    }
                    StepOutcome::ClipEnded => {
                        report.clip_ended += 1;
                        true
                    }
                    StepOutcome::TimeLimit => {
                        report.time_limit += 1;
                        true
                    }
                };
                if ended {
                    env.reset(&mut obs);
                    if let Some(i) = obs.iter().position(|x| !x.is_finite()) {
                        violation(&mut report, step, format!("after reset, observation {i} is {}", obs[i]));
                    }
                }
            }
        }
    }
    report
}

/// Soaks every `(name, clip)` for `steps_per_run` steps, in parallel over the clips, each clip
/// once without and once with the motion term (so each gets `2 × steps_per_run` in all).
/// `on_done(name, motion, report)` is called as each of those runs finishes.
#[must_use]
pub fn soak_clips(
    skeleton: &Arc<Skeleton>,
    clips: &[(String, Arc<Clip>)],
    steps_per_run: u64,
    seed: u64,
    on_done: &(dyn Fn(&str, bool, &SoakReport) + Sync),
) -> SoakReport {
    let jobs: Vec<(usize, bool)> = (0..clips.len()).flat_map(|i| [(i, false), (i, true)]).collect();
    let parts: Vec<SoakReport> = jobs
        .par_iter()
        .map(|&(i, motion)| {
            let (name, clip) = &clips[i];
            let r = soak_clip(
                skeleton,
                clip,
                name,
                motion,
                steps_per_run,
                seed ^ ((i as u64) << 1 | u64::from(motion)),
            );
            on_done(name, motion, &r);
            r
        })
        .collect();
    let mut total = SoakReport::default();
    for p in &parts {
        total.add(p);
    }
    total
}
