//! Deterministic test episodes of a trained policy on the imitation environment.
//!
//! Each episode starts at a random phase (RSI, test seed) and runs the policy's mean action until it
//! falls or `test_episode_s` passes (DeepMimic tests for 20 s). Reported: return normalised by its
//! maximum (one per control step), mean joint-position error against the reference in mm (world
//! frame, with the reference re-anchored to the character each cycle, so root drift within a cycle
//! counts), time to the fall, and the fraction of episodes that did not fall.

use std::sync::Arc;

use kinematics::{Clip, Skeleton};
use serde::Serialize;
use sim::{EnvConfig, ImitationEnv, StepOutcome};

/// Results of an evaluation.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Evaluation {
    /// Episodes run.
    pub episodes: usize,
    /// Mean return.
    pub mean_return: f64,
    /// Mean return / maximum possible return (control steps of a full episode).
    pub normalized_return: f64,
    /// Mean over steps of the mean joint-position error against the reference (mm).
    pub joint_error_mm: f64,
    /// Mean time until the fall (s); episodes that did not fall count their full length.
    pub time_to_fall_s: f64,
    /// Fraction of episodes without a fall.
    pub no_fall_fraction: f64,
}

/// Runs `episodes` deterministic episodes with `policy` (normalised observations in, mean actions
/// out) on `clip`.
pub fn evaluate(
    skeleton: &Arc<Skeleton>,
    clip: &Arc<Clip>,
    env_config: &EnvConfig,
    episode_s: f64,
    episodes: usize,
    seed: u64,
    policy: &mut dyn FnMut(&[f32]) -> Vec<f32>,
) -> anyhow::Result<Evaluation> {
    let config = EnvConfig {
        time_limit_s: episode_s,
        ..env_config.clone()
    };
    let mut env = ImitationEnv::new(skeleton.clone(), clip.clone(), config, seed, 1 << 40)?;
    let mut obs = vec![0.0_f32; env.observation_len()];
    let max_steps = (episode_s * env.config().sim.control_hz).round();
    let (mut ret_sum, mut err_sum, mut err_n, mut fall_time, mut no_fall) = (0.0, 0.0, 0_u64, 0.0, 0);
    for _ in 0..episodes {
        env.reset(&mut obs);
        let mut ret = 0.0;
        loop {
            let action = policy(&obs);
            let r = env.step(&action, &mut obs)?;
            ret += f64::from(r.reward);
            let e = env
                .sim_state()
                .world
                .mean_joint_distance_m(&env.reference_state().world);
            err_sum += f64::from(e) * 1000.0;
            err_n += 1;
            if r.outcome.is_done() {
                let fell = matches!(r.outcome, StepOutcome::Fell | StepOutcome::Diverged);
                fall_time += env.episode_time_s();
                if !fell {
                    no_fall += 1;
                }
                break;
            }
        }
        ret_sum += ret;
    }
    let n = episodes.max(1) as f64;
    Ok(Evaluation {
        episodes,
        mean_return: ret_sum / n,
        normalized_return: ret_sum / n / max_steps,
        joint_error_mm: err_sum / err_n.max(1) as f64,
        time_to_fall_s: fall_time / n,
        no_fall_fraction: f64::from(no_fall) / n,
    })
}
