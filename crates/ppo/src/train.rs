//! The training loop, top to bottom: rollout, bootstrap, GAE, then epochs × minibatches of the
//! clipped-surrogate actor update and the critic update.
//!
//! Every iteration starts every environment from a fresh reset (reference-state initialisation), so
//! an iteration is a function of the networks, the normaliser and the RNG states only: that is what
//! lets a resumed run follow the uninterrupted one exactly. A segment that is still running when the
//! iteration ends is bootstrapped like a time limit.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer, SgdConfig, momentum::MomentumConfig};
use burn::tensor::Device;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::{OptimizerConfig, PpoConfig};
use crate::envs::{EpisodeStats, SegmentEnd, VecEnvironment};
use crate::gae::{Ending, compute_gae};
use crate::normalizer::Normalizer;
use crate::policy::{Actor, Critic, actor, critic, log_prob};
use crate::update::{bound_loss, clip_global_norm, clipped_surrogate, tensor1, tensor2, to_vec, value_loss};

/// Values are `VALUE_OFFSET + VALUE_SCALE · v_n`: DeepMimic's normalisation for rewards in [0, 1]
/// and γ = 0.95 (bounds [0, 20]). Recomputed from γ in [`Trainer::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValueScale {
    /// Offset.
    pub offset: f32,
    /// Scale.
    pub scale: f32,
}

/// One iteration's figures (a row of `metrics.csv`).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct IterationStats {
    /// Iteration index (from 1).
    pub iteration: u64,
    /// Samples so far.
    pub samples: u64,
    /// Training segments this iteration: episodes that ended in it plus those still running when
    /// its rollout ended (each environment's rollout is one or more segments).
    pub segments: usize,
    /// Mean return of those segments.
    pub train_return: f32,
    /// Mean length (steps) of those segments.
    pub episode_length: f32,
    /// Mean simulated time of those segments (s): how long the character stayed up, censored at
    /// the rollout's end.
    pub survival_s: f32,
    /// Fraction of segments that ended in a fall.
    pub fall_fraction: f32,
    /// Fraction that ended with the simulation blowing up.
    pub diverged_fraction: f32,
    /// Fraction that ended with a one-shot clip.
    pub clip_end_fraction: f32,
    /// Fraction that reached the episode time limit.
    pub time_limit_fraction: f32,
    /// Fraction still running when the rollout ended.
    pub truncated_fraction: f32,
    /// Mean per-step reward.
    pub mean_reward: f32,
    /// Mean policy loss over minibatches.
    pub policy_loss: f32,
    /// Mean value loss over minibatches.
    pub value_loss: f32,
    /// Mean approximate KL (`(ρ − 1) − ln ρ`).
    pub approx_kl: f32,
    /// Fraction of samples whose ratio was clipped.
    pub clip_fraction: f32,
    /// Mean policy std (normalised action units).
    pub action_std: f32,
    /// Seconds spent simulating (rollout, excluding inference).
    pub sim_s: f64,
    /// Seconds spent in policy/critic inference during the rollout.
    pub inference_s: f64,
    /// Seconds spent learning.
    pub learn_s: f64,
}

/// All state of a run that a checkpoint must carry.
pub struct Trainer<E: VecEnvironment> {
    /// The configuration.
    pub config: PpoConfig,
    /// The environments.
    pub envs: E,
    /// Device for learning (autodiff).
    pub device: Device,
    /// The policy (on the autodiff device).
    pub actor: Actor,
    /// The critic (on the autodiff device).
    pub critic: Critic,
    /// Actor optimiser.
    pub actor_opt: ModuleOptimizer,
    /// Critic optimiser.
    pub critic_opt: ModuleOptimizer,
    /// Observation normaliser.
    pub normalizer: Normalizer,
    /// Action-noise and shuffling RNG.
    pub rng: ChaCha8Rng,
    /// Samples so far.
    pub samples: u64,
    /// Iterations so far.
    pub iteration: u64,
    /// Value normalisation.
    pub value: ValueScale,
    low: Vec<f32>,
    high: Vec<f32>,
}

fn optimizer(kind: OptimizerConfig) -> ModuleOptimizer {
    match kind {
        OptimizerConfig::Adam => AdamConfig::new().with_epsilon(1e-5).init(),
        OptimizerConfig::Sgd { momentum } => SgdConfig::new()
            .with_momentum(Some(MomentumConfig::new().with_momentum(momentum).with_nesterov(false)))
            .init(),
    }
}

impl<E: VecEnvironment> Trainer<E> {
    /// A fresh run.
    pub fn new(config: PpoConfig, envs: E) -> Self {
        let device = Device::default().autodiff();
        device.seed(config.seed);
        let (d_obs, d_act) = (envs.observation_len(), envs.action_len());
        // Parameters are drawn from the run seed by mimic itself, so a run is reproducible.
        let mut init_rng = ChaCha8Rng::seed_from_u64(config.seed);
        init_rng.set_stream(u64::MAX - 1);
        let actor = actor(
            d_obs,
            d_act,
            &config.hidden,
            config.action_std,
            config.learn_log_std,
            &device,
            &mut init_rng,
        );
        let critic = critic(d_obs, &config.hidden, &device, &mut init_rng);
        let normalizer = Normalizer::new(d_obs, config.normalizer_samples, envs.fixed_normalization());
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        rng.set_stream(u64::MAX);
        let (low, high) = envs.action_bounds();
        let v_max = 1.0 / (1.0 - config.gamma);
        Trainer {
            actor_opt: optimizer(config.optimizer),
            critic_opt: optimizer(config.optimizer),
            config,
            envs,
            device,
            actor,
            critic,
            normalizer,
            rng,
            samples: 0,
            iteration: 0,
            value: ValueScale {
                offset: 0.5 * v_max,
                scale: 0.5 * v_max,
            },
            low,
            high,
        }
    }

    /// One iteration: rollout of `num_steps × num_envs` samples, then the PPO update.
    pub fn iteration(&mut self) -> anyhow::Result<(IterationStats, Vec<EpisodeStats>)> {
        let c = self.config.clone();
        let (n, t_max) = (self.envs.num_envs(), c.num_steps);
        let (d_obs, d_act) = (self.envs.observation_len(), self.envs.action_len());
        let total = n * t_max;
        let inference = Device::default();
        let actor_inf = self.actor.valid();
        let critic_inf = self.critic.valid();
        let log_std: Vec<f32> = to_vec(actor_inf.log_std.val());
        let std: Vec<f32> = log_std.iter().map(|l| l.exp()).collect();
        let log_norm_const: f32 = log_std.iter().sum::<f32>() + 0.5 * d_act as f32 * (2.0 * std::f32::consts::PI).ln();

        // ── Rollout ───────────────────────────────────────────────────────────────────────────
        let mut obs_raw = vec![0.0_f32; total * d_obs];
        let mut obs = vec![0.0_f32; total * d_obs];
        let mut actions = vec![0.0_f32; total * d_act];
        let mut logp = vec![0.0_f32; total];
        let mut rewards = vec![0.0_f32; total];
        let mut values = vec![0.0_f32; total];
        let mut next_values = vec![0.0_f32; total];
        let mut endings = vec![Ending::None; total];
        let mut truncated_obs: Vec<f32> = Vec::new();
        let mut truncated_at: Vec<usize> = Vec::new();
        let (mut sim_s, mut inference_s) = (0.0, 0.0);
        let started = std::time::Instant::now();
        self.envs.reset_all();
        sim_s += started.elapsed().as_secs_f64();
        let mut step_actions = vec![0.0_f32; n * d_act];
        for t in 0..t_max {
            let rows = t * n..(t + 1) * n;
            let tick = std::time::Instant::now();
            obs_raw[rows.start * d_obs..rows.end * d_obs].copy_from_slice(self.envs.observations());
            let o = &mut obs[rows.start * d_obs..rows.end * d_obs];
            o.copy_from_slice(self.envs.observations());
            self.normalizer.apply(o);
            let mu = to_vec(actor_inf.mean.forward(tensor2(o, n, d_obs, &inference)));
            for i in 0..n {
                let mut sq = 0.0_f32;
                for k in 0..d_act {
                    let xi: f32 = standard_normal(&mut self.rng);
                    sq += xi * xi;
                    step_actions[i * d_act + k] = mu[i * d_act + k] + std[k] * xi;
                }
                logp[rows.start + i] = -0.5 * sq - log_norm_const;
            }
            actions[rows.start * d_act..rows.end * d_act].copy_from_slice(&step_actions);
            inference_s += tick.elapsed().as_secs_f64();
            let tick = std::time::Instant::now();
            self.envs.step(&step_actions)?;
            sim_s += tick.elapsed().as_secs_f64();
            for i in 0..n {
                let idx = rows.start + i;
                rewards[idx] = self.envs.rewards()[i];
                let mut e = self.envs.endings()[i];
                if t + 1 == t_max && e == Ending::None {
                    // The segment ends here: bootstrap from the current observation.
                    e = Ending::Truncated;
                    truncated_obs.extend_from_slice(&self.envs.observations()[i * d_obs..(i + 1) * d_obs]);
                    truncated_at.push(idx);
                } else if e == Ending::Truncated {
                    truncated_obs.extend_from_slice(&self.envs.final_observations()[i * d_obs..(i + 1) * d_obs]);
                    truncated_at.push(idx);
                }
                endings[idx] = e;
            }
        }
        // ── Values and bootstrap ──────────────────────────────────────────────────────────────
        // The critic runs once over the whole rollout in large batches (3× the throughput of one
        // small batch per step, see the policy_forward benchmark), not inside the step loop.
        let tick = std::time::Instant::now();
        const VALUE_BATCH: usize = 1024;
        for start in (0..total).step_by(VALUE_BATCH) {
            let end = (start + VALUE_BATCH).min(total);
            let x = tensor2(&obs[start * d_obs..end * d_obs], end - start, d_obs, &inference);
            for (v, vi) in values[start..end].iter_mut().zip(to_vec(critic_inf.forward(x))) {
                *v = self.value.offset + self.value.scale * vi;
            }
        }
        for t in 0..t_max.saturating_sub(1) {
            for i in 0..n {
                next_values[t * n + i] = values[(t + 1) * n + i];
            }
        }
        if !truncated_at.is_empty() {
            self.normalizer.apply(&mut truncated_obs);
            let v = to_vec(critic_inf.forward(tensor2(&truncated_obs, truncated_at.len(), d_obs, &inference)));
            for (&idx, vi) in truncated_at.iter().zip(v) {
                next_values[idx] = self.value.offset + self.value.scale * vi;
            }
        }
        inference_s += tick.elapsed().as_secs_f64();
        self.normalizer.update(&obs_raw);

        // ── GAE ───────────────────────────────────────────────────────────────────────────────
        let learn_start = std::time::Instant::now();
        let mut adv = vec![0.0_f32; total];
        let mut ret = vec![0.0_f32; total];
        compute_gae(
            t_max,
            n,
            &rewards,
            &values,
            &next_values,
            &endings,
            c.gamma,
            c.gae_lambda,
            &mut adv,
            &mut ret,
        );
        let mean = adv.iter().sum::<f32>() / total as f32;
        let var = adv.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / total as f32;
        let inv = 1.0 / (var.sqrt() + 1e-5);
        let adv_n: Vec<f32> = adv
            .iter()
            .map(|a| ((a - mean) * inv).clamp(-c.norm_adv_clip, c.norm_adv_clip))
            .collect();
        let v_max = 1.0 / (1.0 - c.gamma);
        let ret_n: Vec<f32> = ret
            .iter()
            .map(|g| (g.clamp(0.0, v_max) - self.value.offset) / self.value.scale)
            .collect();

        // ── Epochs × minibatches ──────────────────────────────────────────────────────────────
        let low = tensor1(&self.low, &self.device);
        let high = tensor1(&self.high, &self.device);
        let mut order: Vec<usize> = (0..total).collect();
        let (mut pl_sum, mut vl_sum, mut kl_sum, mut cf_sum, mut batches) = (0.0, 0.0, 0.0, 0.0, 0);
        let mb = c.minibatch_size;
        let (mut b_obs, mut b_act, mut b_logp, mut b_adv, mut b_ret) = (
            Vec::with_capacity(mb * d_obs),
            Vec::with_capacity(mb * d_act),
            Vec::new(),
            Vec::new(),
            Vec::new(),
        );
        for _ in 0..c.update_epochs {
            for i in (1..total).rev() {
                let j = self.rng.random_range(0..=i);
                order.swap(i, j);
            }
            for chunk in order.chunks(mb) {
                if chunk.len() < mb / 2 {
                    continue;
                }
                let m = chunk.len();
                b_obs.clear();
                b_act.clear();
                b_logp.clear();
                b_adv.clear();
                b_ret.clear();
                for &k in chunk {
                    b_obs.extend_from_slice(&obs[k * d_obs..(k + 1) * d_obs]);
                    b_act.extend_from_slice(&actions[k * d_act..(k + 1) * d_act]);
                    b_logp.push(logp[k]);
                    b_adv.push(adv_n[k]);
                    b_ret.push(ret_n[k]);
                }
                let x = tensor2(&b_obs, m, d_obs, &self.device);
                // Actor.
                let mu = self.actor.mean.forward(x.clone());
                let lp = log_prob(
                    mu.clone(),
                    self.actor.log_std.val(),
                    tensor2(&b_act, m, d_act, &self.device),
                );
                let (surrogate, ratio) = clipped_surrogate(
                    lp,
                    tensor1(&b_logp, &self.device),
                    tensor1(&b_adv, &self.device),
                    c.clip_coef,
                );
                let loss = surrogate.clone() + bound_loss(mu, low.clone(), high.clone()) * c.bound_loss_coef;
                let mut grads = GradientsParams::from_grads(loss.backward(), &self.actor);
                clip_global_norm(&self.actor, &mut grads, c.max_grad_norm);
                self.actor = self.actor_opt.step(c.actor_lr, self.actor.clone(), grads);
                // Critic.
                let v = self.critic.forward(x);
                let vl = value_loss(v, tensor1(&b_ret, &self.device));
                let mut grads = GradientsParams::from_grads(vl.backward(), &self.critic);
                clip_global_norm(&self.critic, &mut grads, c.max_grad_norm);
                self.critic = self.critic_opt.step(c.critic_lr, self.critic.clone(), grads);
                // Diagnostics.
                let r = to_vec(ratio.inner());
                kl_sum += r.iter().map(|&x| (x - 1.0) - x.ln()).sum::<f32>() / m as f32;
                cf_sum += r.iter().filter(|&&x| (x - 1.0).abs() > c.clip_coef).count() as f32 / m as f32;
                pl_sum += to_vec(surrogate.inner())[0];
                vl_sum += to_vec(vl.inner())[0];
                batches += 1;
            }
        }
        let learn_s = learn_start.elapsed().as_secs_f64();

        self.samples += total as u64;
        self.iteration += 1;
        let mut episodes = self.envs.drain_episodes();
        episodes.extend(self.envs.close_segments());
        let ne = episodes.len().max(1) as f32;
        let fraction = |end: SegmentEnd| episodes.iter().filter(|e| e.end == end).count() as f32 / ne;
        let mean_length = episodes.iter().map(|e| e.length as f32).sum::<f32>() / ne;
        let b = batches.max(1) as f32;
        let stats = IterationStats {
            iteration: self.iteration,
            samples: self.samples,
            segments: episodes.len(),
            train_return: episodes.iter().map(|e| e.return_).sum::<f32>() / ne,
            episode_length: mean_length,
            survival_s: mean_length * self.envs.control_period_s() as f32,
            fall_fraction: fraction(SegmentEnd::Fell),
            diverged_fraction: fraction(SegmentEnd::Diverged),
            clip_end_fraction: fraction(SegmentEnd::ClipEnded),
            time_limit_fraction: fraction(SegmentEnd::TimeLimit),
            truncated_fraction: fraction(SegmentEnd::Truncated),
            mean_reward: rewards.iter().sum::<f32>() / total as f32,
            policy_loss: pl_sum / b,
            value_loss: vl_sum / b,
            approx_kl: kl_sum / b,
            clip_fraction: cf_sum / b,
            action_std: std.iter().sum::<f32>() / d_act as f32,
            sim_s,
            inference_s,
            learn_s,
        };
        Ok((stats, episodes))
    }

    /// Mean actions for `obs_raw` (`[rows, d_obs]`, unnormalised): the deterministic policy.
    #[must_use]
    pub fn act_deterministic(&self, obs_raw: &[f32]) -> Vec<f32> {
        let d_obs = self.envs.observation_len();
        let mut o = obs_raw.to_vec();
        self.normalizer.apply(&mut o);
        let actor = self.actor.valid();
        to_vec(
            actor
                .mean
                .forward(tensor2(&o, o.len() / d_obs, d_obs, &Device::default())),
        )
    }
}

/// A standard normal sample (Box–Muller on two uniforms).
fn standard_normal(rng: &mut ChaCha8Rng) -> f32 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}
