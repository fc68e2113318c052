//! Deterministic test episodes of a trained policy on the imitation environment.
//!
//! - **Starts**: `N` episodes start at phases `i / N` (`i = 0 … N−1`), spread evenly over the clip,
//!   with no randomness: every run, seed and arm of a comparison is tested from the same starts.
//! - **Episodes** run the policy's mean action until a fall, the clip's end (one-shot clips) or
//!   `test_episode_s` (DeepMimic tests for 20 s). All `N` run together: one batched policy forward
//!   per control step for the episodes still running, the physics stepped in parallel over the
//!   worker threads.
//! - **Reported**: each episode's return normalised by its maximum (one per control step it could
//!   have lasted: the time limit, or the rest of a one-shot clip), their mean, standard deviation and
//!   minimum; the mean joint-position error against the reference in mm (world frame, with the
//!   reference re-anchored to the character each cycle, so root drift within a cycle counts); time to
//!   the fall; and the fraction of episodes that did not fall.

use std::sync::Arc;

use kinematics::{Clip, LoopMode, Skeleton};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::{EnvConfig, ImitationEnv, StepOutcome};

/// Results of an evaluation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Episodes run.
    pub episodes: usize,
    /// Mean return.
    pub mean_return: f64,
    /// Mean over episodes of return / maximum possible return.
    pub normalized_return: f64,
    /// Standard deviation of the episodes' normalised returns (over episodes, `n − 1`; 0 for one).
    pub normalized_return_sd: f64,
    /// Lowest normalised return of any episode.
    pub normalized_return_min: f64,
    /// Mean over steps of the mean joint-position error against the reference (mm).
    pub joint_error_mm: f64,
    /// Mean time until the fall (s); episodes that did not fall count their full length.
    pub time_to_fall_s: f64,
    /// Fraction of episodes without a fall.
    pub no_fall_fraction: f64,
    /// Start phase of each episode, in `[0, 1)`.
    pub start_phases: Vec<f64>,
    /// Normalised return of each episode.
    pub episode_normalized_returns: Vec<f64>,
}

/// The start phases of an `n`-episode test: `i / n`.
#[must_use]
pub fn start_phases(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 / n as f64).collect()
}

/// One test episode in progress.
struct Episode {
    env: ImitationEnv,
    obs: Vec<f32>,
    action: Vec<f32>,
    ret: f64,
    max_steps: usize,
    err_sum_mm: f64,
    steps: usize,
    fell: bool,
    done: bool,
}

/// Runs `episodes` deterministic episodes with `policy` (raw observations in, `[rows, d_obs]`;
/// mean actions out, `[rows, d_act]`) on `clip`, from [`start_phases`].
pub fn evaluate(
    skeleton: &Arc<Skeleton>,
    clip: &Arc<Clip>,
    env_config: &EnvConfig,
    episode_s: f64,
    episodes: usize,
    policy: &mut dyn FnMut(&[f32]) -> Vec<f32>,
) -> anyhow::Result<Evaluation> {
    let config = EnvConfig {
        time_limit_s: episode_s,
        ..env_config.clone()
    };
    let phases = start_phases(episodes);
    let hz = config.sim.control_hz;
    // The environment ends an episode at its first step with t ≥ limit (to within 1e-9).
    let limit_steps = ((episode_s * hz) - 1e-9).ceil().max(1.0) as usize;
    let duration = clip.duration_s();
    let mut running: Vec<Episode> = phases
        .iter()
        .enumerate()
        .map(|(i, &phase)| {
            let mut env = ImitationEnv::new(skeleton.clone(), clip.clone(), config.clone(), 0, i as u64)?;
            let mut obs = vec![0.0_f32; env.observation_len()];
            let t0 = phase * duration;
            env.reset_at(t0, &mut obs);
            // A one-shot clip ends the episode once the reference runs past its end.
            let clip_steps = ((duration + 1e-9 - t0) * hz).floor() as usize + 1;
            let max_steps = if clip.loop_mode() == LoopMode::None {
                clip_steps.min(limit_steps)
            } else {
                limit_steps
            };
            let action = vec![0.0; env.action_len()];
            Ok(Episode {
                env,
                obs,
                action,
                ret: 0.0,
                max_steps: max_steps.max(1),
                err_sum_mm: 0.0,
                steps: 0,
                fell: false,
                done: false,
            })
        })
        .collect::<anyhow::Result<_>>()?;
    let d_obs = running.first().map_or(0, |e| e.obs.len());
    let mut batch = Vec::with_capacity(episodes * d_obs);
    loop {
        let active: Vec<usize> = (0..running.len()).filter(|&i| !running[i].done).collect();
        if active.is_empty() {
            break;
        }
        batch.clear();
        for &i in &active {
            batch.extend_from_slice(&running[i].obs);
        }
        let actions = policy(&batch);
        let d_act = actions.len() / active.len();
        for (k, &i) in active.iter().enumerate() {
            running[i].action.copy_from_slice(&actions[k * d_act..(k + 1) * d_act]);
        }
        running
            .par_iter_mut()
            .filter(|e| !e.done)
            .try_for_each(|e| -> anyhow::Result<()> {
                let r = e.env.step(&e.action, &mut e.obs)?;
                e.ret += f64::from(r.reward);
                e.steps += 1;
                e.err_sum_mm += f64::from(
                    e.env
                        .sim_state()
                        .world
                        .mean_joint_distance_m(&e.env.reference_state().world),
                ) * 1000.0;
                if r.outcome.is_done() {
                    e.fell = matches!(r.outcome, StepOutcome::Fell | StepOutcome::Diverged);
                    e.done = true;
                }
                Ok(())
            })?;
    }
    let n = episodes.max(1) as f64;
    let normalized: Vec<f64> = running.iter().map(|e| e.ret / e.max_steps as f64).collect();
    let mean = normalized.iter().sum::<f64>() / n;
    let sd = crate::report::stats::sample_sd(&normalized).unwrap_or(0.0);
    let steps: usize = running.iter().map(|e| e.steps).sum();
    Ok(Evaluation {
        episodes,
        mean_return: running.iter().map(|e| e.ret).sum::<f64>() / n,
        normalized_return: mean,
        normalized_return_sd: sd,
        normalized_return_min: if normalized.is_empty() {
            f64::NAN
        } else {
            normalized.iter().copied().fold(f64::INFINITY, f64::min)
        },
        joint_error_mm: running.iter().map(|e| e.err_sum_mm).sum::<f64>() / steps.max(1) as f64,
        time_to_fall_s: running.iter().map(|e| e.env.episode_time_s()).sum::<f64>() / n,
        no_fall_fraction: running.iter().filter(|e| !e.fell).count() as f64 / n,
        start_phases: phases,
        episode_normalized_returns: normalized,
    })
}
