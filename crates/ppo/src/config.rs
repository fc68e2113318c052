//! [`PpoConfig`]: every hyperparameter of a run, with its default and DeepMimic's value.
//!
//! Loadable from TOML or JSON (`--config FILE`, unknown keys rejected), overridden by flags, and
//! written resolved into each run directory as `config.json`.

use serde::{Deserialize, Serialize};

/// Which optimiser updates the networks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum OptimizerConfig {
    /// Adam (default): β = (0.9, 0.999), ε = 1e-5.
    Adam,
    /// SGD with (non-Nesterov) momentum, as DeepMimic (momentum 0.9, actor lr 2.5e-6, critic lr 0.01).
    Sgd {
        /// Momentum coefficient.
        momentum: f64,
    },
}

/// Every setting of a PPO run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Clip to imitate: a shipped name (`walk`, `spinkick`, …) or a file path.
    pub clip: String,
    /// Total environment samples (control steps) to train for.
    pub samples: u64,
    /// Run seed: environments, action noise and network initialisation derive from it.
    pub seed: u64,
    /// Parallel environments. Rollouts are `[num_steps, num_envs]`.
    pub num_envs: usize,
    /// Control steps per environment per iteration; every iteration starts from fresh resets, so this
    /// is also the longest training episode (128 steps = 4.3 s at 30 Hz). Default 128 since
    /// 2026-12-16 (256, DeepMimic's 4096 samples per update, before): with one epoch, the policy
    /// moves half as far from the one that collected a rollout by its last minibatch, and spinkick
    /// reached 0.7 after 0.67× the samples and walk held 0.8 after 0.80× (2 and 3 seeds,
    /// `docs/experiments/spinkick-steps-128`, `walk-steps-128`).
    pub num_steps: usize,
    /// Worker threads for the environments (0 = all cores).
    pub threads: usize,
    /// Overlap the phases: learn on the last rollout while the next is collected (on a second
    /// thread), so the policy lags one update behind the data; off, each iteration collects and
    /// then learns, as DeepMimic. Needs `threads` ≥ 2 (or 0 on a machine with 2 or more cores) to
    /// gain anything; the result does not depend on the thread count. Its recorded gains were
    /// measured with `actor_lr` 3e-5; with 1e-4 it lost on spinkick (`docs/experiments/spinkick-lr`),
    /// so pass `actor_lr = 3e-5` with it.
    pub overlap: bool,
    /// With `overlap`, the decoupled PPO objective (Hilton et al. 2021, "Batch size-invariance for
    /// policy optimization"): the ratio is clipped around the *proximal* policy (the policy as it
    /// was before this update) and each sample's term is weighted by
    /// `min(π_prox / π_behaviour, behaviour_ratio_clip)`, which corrects for the data coming from
    /// the policy one update older. Off, the ratio is taken against that older behaviour policy, so
    /// the update starts one update's KL away from it: on walk that clipped 75–84 % of samples and
    /// learned far slower (`docs/experiments/walk-overlap`). No effect without `overlap`, where the
    /// two policies are the same.
    pub proximal_clip: bool,
    /// Truncation `c̄` of the behaviour weight `min(π_prox / π_behaviour, c̄)` of `proximal_clip`:
    /// 1 truncates as V-trace does (Espeholt et al. 2018), trading a little bias for bounded
    /// variance; a large value keeps the estimate unbiased.
    pub behaviour_ratio_clip: f32,
    /// Flush subnormal floats to zero (x86's FTZ) on every thread that trains or tests the run
    /// ([`crate::subnormals`]): late in a walk run the update then costs 0.83× as much and training
    /// runs at 1.13× the samples per second (`cargo bench --bench learn_subnormals`). Changes only
    /// results smaller than 1.2e-38 (walk seed 1 trained bit for bit the same run), but they may
    /// change a run's bits, so runs saved before the field existed read it as `false`.
    pub flush_subnormals: bool,
    /// Hidden layer sizes of the actor, and of the critic unless `critic_hidden` is set.
    /// DeepMimic: [1024, 512] for both.
    pub hidden: Vec<usize>,
    /// Hidden layer sizes of the critic (the value network), where they differ from the actor's;
    /// `None` (the default, and what every run saved before the field had): the same as `hidden`.
    /// The critic costs as much as the actor in each update, and the rollouts do not run it.
    pub critic_hidden: Option<Vec<usize>>,
    /// Discount γ. DeepMimic: 0.95.
    pub gamma: f32,
    /// GAE λ. DeepMimic (TD(λ)): 0.95.
    pub gae_lambda: f32,
    /// PPO ratio clip ε. DeepMimic: 0.2.
    pub clip_coef: f32,
    /// Normalised advantages are clipped to ±this. DeepMimic `NormAdvClip`: 4.
    pub norm_adv_clip: f32,
    /// Passes over each batch. DeepMimic: 1.
    pub update_epochs: usize,
    /// Samples per minibatch. DeepMimic: 256.
    pub minibatch_size: usize,
    /// Actor learning rate. Default 1e-4 (Adam): walk holds normalised test return 0.8 after 0.69×
    /// the samples of 3e-5 over 3 seeds, and on spinkick it does not lose over 2 seeds, trained
    /// sequentially (`docs/training.md`); runs before 2026-12-16 used 3e-5. DeepMimic (SGD): 2.5e-6
    /// in the code, 5e-5 in the paper.
    pub actor_lr: f64,
    /// Critic learning rate. DeepMimic (SGD): 0.01.
    pub critic_lr: f64,
    /// Optimiser.
    pub optimizer: OptimizerConfig,
    /// Global gradient-norm clip per network (0 = off).
    pub max_grad_norm: f32,
    /// Weight of the action bound loss: `0.5 · mean Σ violation²` of the mean action outside its
    /// normalised bounds. DeepMimic: 1 (2021: 10).
    pub bound_loss_coef: f32,
    /// Standard deviation of the Gaussian policy in normalised action units. DeepMimic: 0.05, fixed.
    pub action_std: f32,
    /// Learn the log-std (starting at `action_std`) instead of keeping it fixed.
    pub learn_log_std: bool,
    /// Observation normaliser: statistics frozen after this many samples. DeepMimic: 1,000,000.
    pub normalizer_samples: u64,
    /// Episode-length curriculum (DeepMimic: 0.5 s → the episode limit, 20 s for most clips, as
    /// (N / 32 M)⁴); off by default.
    pub curriculum: bool,
    /// Samples over which the curriculum reaches its end. DeepMimic: 32,000,000.
    pub curriculum_samples: u64,
    /// The motion-encoding reward term: `motion = true` switches it on with its defaults; a
    /// `[motion]` table sets any of its fields (`enabled`, `weight`, `window_s`, `scale`,
    /// `operator` = `displacement` | `cross`, `keypoints` = `all_joints` | `end_effectors` |
    /// `{ named = [..] }`, `prefill_history`), unknown keys rejected. Saved as a table.
    #[serde(deserialize_with = "motion_bool_or_table")]
    pub motion: reward::MotionEncodingConfig,
    /// Reward preset: `code` (DeepMimic 2018 code) or `paper`.
    pub reward_preset: reward::Preset,
    /// Write a checkpoint every this many iterations (and at the end). Default 20: every 41k samples.
    pub checkpoint_every: usize,
    /// Run deterministic test episodes every this many iterations (0 = never during training).
    /// Default 40: every 82k samples.
    pub test_every: usize,
    /// Test episodes per periodic test (each up to `test_episode_s`), from start phases spread
    /// evenly over the clip (`i / N`), the same for every run.
    pub test_episodes: usize,
    /// Episodes of the final evaluation when a run reaches its sample budget (written to
    /// `evaluation.json`; 0 = none).
    pub final_episodes: usize,
    /// Length of a test episode (s). DeepMimic: 20.
    pub test_episode_s: f64,
    /// The policy that is tested, evaluated, checkpointed for `--eval` and shown in the viewer: an
    /// exponential moving (Polyak) average of the actor's mean-network parameters with a time
    /// constant of this many samples. After an iteration of `n` samples the average moves
    /// `1 − e^(−n / policy_average_samples)` of the way to the live parameters
    /// ([`crate::train::Trainer::averaged_mean`]); 0 (the default) tests the live policy, the last
    /// iterate. Rollouts and updates always use the live policy, so the setting changes no training
    /// bit, only what is measured and kept; each periodic test then also tests the live policy
    /// (`live_normalized_test_return` in `metrics.csv`; twice the test time). Why: late in a walk
    /// run the live policy's test return moves from one iteration to the next (0.72–0.94 over 150
    /// iterations with 64-step rollouts, `docs/experiments/walk-steps-64`), so one test or final
    /// evaluation reads one draw of that spread. With 32,768 on walk (3 seeds,
    /// `docs/experiments/walk-average`) late tests moved half as much and scored a little higher,
    /// finals were 0.933 against 0.923, and 0.8 was held no sooner; on spinkick (2 seeds) tests were
    /// steadier but both finals lower.
    pub policy_average_samples: u64,
    /// The bodies whose contact with the ground ends an episode as a fall, by name (`root`, `chest`,
    /// …, `left_wrist`; empty: none). Unset, the clip's entry in `motions/clips.toml` (DeepMimic's
    /// per-clip `--fall_contact_bodies`: all but the feet; cartwheel also lets the wrists touch;
    /// crawl ends only on root, chest or neck contact; the getups and roll on none), or its
    /// `[defaults]` for a clip file of the user's own. A run saves the resolved list.
    pub fall_contact_bodies: Option<Vec<String>>,
    /// The longest training episode (s), and the end of the curriculum's schedule. Unset, the clip's
    /// entry in `motions/clips.toml` (DeepMimic's `--time_end_lim_max`: kick and punch 4, the rest
    /// 20). A one-shot clip's episodes end at its end first. Tests run `test_episode_s`.
    pub episode_time_limit_s: Option<f64>,
    /// Physics of the environments (rate, solver, joint projection, friction, control rate): saved
    /// with the run so that evaluation and the viewer use what training used. Runs saved before this
    /// field existed read as the current defaults.
    pub sim: sim::SimConfig,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            clip: "walk".into(),
            samples: 20_000_000,
            seed: 1,
            num_envs: 16,
            num_steps: 128,
            threads: 0,
            overlap: false,
            proximal_clip: true,
            behaviour_ratio_clip: 1.0,
            flush_subnormals: true,
            hidden: vec![1024, 512],
            critic_hidden: None,
            gamma: 0.95,
            gae_lambda: 0.95,
            clip_coef: 0.2,
            norm_adv_clip: 4.0,
            update_epochs: 1,
            minibatch_size: 256,
            actor_lr: 1e-4,
            critic_lr: 3e-4,
            optimizer: OptimizerConfig::Adam,
            max_grad_norm: 1.0,
            bound_loss_coef: 1.0,
            action_std: 0.05,
            learn_log_std: false,
            normalizer_samples: 1_000_000,
            curriculum: false,
            curriculum_samples: 32_000_000,
            motion: reward::MotionEncodingConfig::default(),
            reward_preset: reward::Preset::DeepMimic2018Code,
            checkpoint_every: 20,
            test_every: 40,
            test_episodes: 8,
            final_episodes: 32,
            test_episode_s: 20.0,
            policy_average_samples: 0,
            fall_contact_bodies: None,
            episode_time_limit_s: None,
            sim: sim::SimConfig::default(),
        }
    }
}

impl PpoConfig {
    /// Reads a configuration a run saved (`config.json`, a checkpoint's header) as what that run
    /// trained with: fields added since it was written read as the older behaviour
    /// ([`CHANGED_DEFAULTS`]), not as today's defaults.
    pub fn from_saved_json(text: &str) -> Result<PpoConfig, serde_json::Error> {
        Ok(PpoConfig::from_saved_json_noting(text)?.0)
    }

    /// [`PpoConfig::from_saved_json`], with the fields it filled in as older runs had them
    /// (`name = value`), for a caller to tell the user.
    pub fn from_saved_json_noting(text: &str) -> Result<(PpoConfig, Vec<String>), serde_json::Error> {
        let mut value: serde_json::Value = serde_json::from_str(text)?;
        let filled = match value.as_object_mut() {
            Some(map) => upgrade_saved(map),
            None => Vec::new(),
        };
        Ok((serde_json::from_value(value)?, filled))
    }
}

/// Fields added to [`PpoConfig`] whose default is not what older runs did. A saved configuration
/// that lacks one reads it as `false`, what those runs did, where the predicate (on the saved
/// configuration) says the field mattered to them:
/// - `proximal_clip`: an overlapped run from before it trained with the ratio against the behaviour
///   policy (without overlap the field has no effect and keeps its default, so such runs still
///   equal fresh ones);
/// - `flush_subnormals`: every run from before it kept IEEE subnormals.
pub const CHANGED_DEFAULTS: [ChangedDefault; 2] = [
    ChangedDefault {
        field: "proximal_clip",
        mattered: |c| c.get("overlap") == Some(&serde_json::Value::Bool(true)),
    },
    ChangedDefault {
        field: "flush_subnormals",
        mattered: |_| true,
    },
];

/// A field of [`CHANGED_DEFAULTS`].
pub struct ChangedDefault {
    /// The field's name.
    pub field: &'static str,
    /// Whether a run saved without the field ran as if it were `false` (given its saved
    /// configuration).
    pub mattered: fn(&serde_json::Map<String, serde_json::Value>) -> bool,
}

/// Sets each of [`CHANGED_DEFAULTS`] that a saved configuration lacks to what its run did, and the
/// clip settings of a run saved before they existed to what every such run trained with; returns
/// the fields it filled in, as `name = value`.
pub(crate) fn upgrade_saved(config: &mut serde_json::Map<String, serde_json::Value>) -> Vec<String> {
    let mut filled = Vec::new();
    for ChangedDefault { field, mattered } in CHANGED_DEFAULTS {
        if !config.contains_key(field) && mattered(config) {
            config.insert(field.into(), serde_json::Value::Bool(false));
            filled.push(format!("{field} = false"));
        }
    }
    // Before the per-clip settings (motions/clips.toml) every run, whatever its clip, ended
    // episodes on the contact of every body but the feet, and trained episodes of up to 20 s (the
    // curriculum ran to `test_episode_s`).
    if !config.contains_key("fall_contact_bodies") {
        let bodies = kinematics::catalogue::shipped().defaults().fall_contact_bodies.clone();
        filled.push(format!("fall_contact_bodies = {bodies:?}"));
        config.insert("fall_contact_bodies".into(), bodies.into());
    }
    if !config.contains_key("episode_time_limit_s") {
        let curriculum = config.get("curriculum") == Some(&serde_json::Value::Bool(true));
        let limit = match config.get("test_episode_s") {
            Some(v) if curriculum => v.clone(),
            _ => 20.0.into(),
        };
        filled.push(format!("episode_time_limit_s = {limit}"));
        config.insert("episode_time_limit_s".into(), limit);
    }
    filled
}

/// Reads `motion` as either a bool (the term on or off, other fields at their defaults) or a full
/// [`reward::MotionEncodingConfig`] table.
fn motion_bool_or_table<'de, D: serde::Deserializer<'de>>(d: D) -> Result<reward::MotionEncodingConfig, D::Error> {
    struct V;
    impl<'de> serde::de::Visitor<'de> for V {
        type Value = reward::MotionEncodingConfig;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("true, false, or a table of motion-term settings")
        }
        fn visit_bool<E: serde::de::Error>(self, on: bool) -> Result<Self::Value, E> {
            Ok(reward::MotionEncodingConfig::default().with_enabled(on))
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
            reward::MotionEncodingConfig::deserialize(serde::de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_any(V)
}

/// The most worker threads per core a configuration may ask for ([`PpoConfig::validate`]).
pub const MAX_THREADS_PER_CORE: usize = 4;

/// The longest episode (training or test) a configuration may ask for (s): an hour of simulated
/// time, 108,000 control steps, bounds every episode loop.
pub const MAX_EPISODE_S: f64 = 3600.0;

impl PpoConfig {
    /// The critic's hidden layer sizes: `critic_hidden`, or the actor's `hidden` where it is unset.
    #[must_use]
    pub fn critic_layers(&self) -> &[usize] {
        self.critic_hidden.as_deref().unwrap_or(&self.hidden)
    }

    /// The clip's settings this configuration trains with: each field set here, else the clip's
    /// entry in the shipped catalogue ([`kinematics::catalogue`]; `motions/clips.toml`), else (a clip
    /// file of the user's own) the catalogue's defaults.
    #[must_use]
    pub fn clip_settings(&self) -> kinematics::catalogue::ClipSettings {
        let catalogue = kinematics::catalogue::shipped();
        // Resolved as `--clip` is: a file first (its own clip: the defaults), then a shipped name.
        let from = match kinematics::catalogue::ClipSource::resolve(&self.clip) {
            Ok(kinematics::catalogue::ClipSource::Shipped(name)) => catalogue.settings_or_defaults(name),
            _ => catalogue.defaults(),
        };
        kinematics::catalogue::ClipSettings {
            fall_contact_bodies: self
                .fall_contact_bodies
                .clone()
                .unwrap_or_else(|| from.fall_contact_bodies.clone()),
            time_limit_s: self.episode_time_limit_s.unwrap_or(from.time_limit_s),
        }
    }

    /// This configuration with the clip's settings ([`PpoConfig::clip_settings`]) written into it,
    /// as a run saves it in `config.json`.
    #[must_use]
    pub fn with_clip_settings(mut self) -> Self {
        let s = self.clip_settings();
        self.fall_contact_bodies = Some(s.fall_contact_bodies);
        self.episode_time_limit_s = Some(s.time_limit_s);
        self
    }

    /// Samples per iteration (`num_envs × num_steps`).
    #[must_use]
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.num_steps
    }

    /// Checks ranges; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        fn check(name: &str, ok: bool, expected: &str, found: impl std::fmt::Display) -> Result<(), String> {
            if ok {
                Ok(())
            } else {
                Err(format!("{name}: expected {expected}, found {found}"))
            }
        }
        let positive = "a positive integer";
        check(
            "samples",
            self.samples > 0,
            "a positive number of samples to train for",
            self.samples,
        )?;
        check("num_envs", self.num_envs > 0, positive, self.num_envs)?;
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        check(
            "threads",
            self.threads <= MAX_THREADS_PER_CORE * cores,
            &format!(
                "0 (all cores) or at most {} ({MAX_THREADS_PER_CORE} per core on this machine's {cores}): rayon's \
                 idle workers spin before they sleep, so threads beyond the cores only take turns with the working \
                 ones (docs/reliability.md)",
                MAX_THREADS_PER_CORE * cores
            ),
            self.threads,
        )?;
        check("num_steps", self.num_steps > 0, positive, self.num_steps)?;
        check(
            "minibatch_size",
            self.minibatch_size > 0 && self.minibatch_size <= self.batch_size(),
            &format!("1 to num_envs × num_steps = {}", self.batch_size()),
            self.minibatch_size,
        )?;
        check("update_epochs", self.update_epochs > 0, positive, self.update_epochs)?;
        let layer_sizes = |layers: &[usize]| !layers.is_empty() && layers.iter().all(|&h| h > 0);
        check(
            "hidden",
            layer_sizes(&self.hidden),
            "one or more positive layer sizes",
            format!("{:?}", self.hidden),
        )?;
        if let Some(layers) = &self.critic_hidden {
            check(
                "critic_hidden",
                layer_sizes(layers),
                "one or more positive layer sizes (or no entry: the actor's)",
                format!("{layers:?}"),
            )?;
        }
        let f = |x: f32| f64::from(x);
        let unit_open = |x: f64| x.is_finite() && (0.0..1.0).contains(&x);
        let pos_f = |x: f64| x.is_finite() && x > 0.0;
        let nonneg_f = |x: f64| x.is_finite() && x >= 0.0;
        check("gamma", unit_open(f(self.gamma)), "a number in [0, 1)", self.gamma)?;
        check(
            "gae_lambda",
            f(self.gae_lambda).is_finite() && (0.0..=1.0).contains(&self.gae_lambda),
            "a number in [0, 1]",
            self.gae_lambda,
        )?;
        check(
            "clip_coef",
            pos_f(f(self.clip_coef)),
            "a positive number",
            self.clip_coef,
        )?;
        check(
            "behaviour_ratio_clip",
            pos_f(f(self.behaviour_ratio_clip)),
            "a positive number (the behaviour weight is truncated at it)",
            self.behaviour_ratio_clip,
        )?;
        check(
            "norm_adv_clip",
            pos_f(f(self.norm_adv_clip)),
            "a positive number (normalised advantages are clipped to ±it)",
            self.norm_adv_clip,
        )?;
        check(
            "max_grad_norm",
            nonneg_f(f(self.max_grad_norm)),
            "a non-negative number (0 = no clipping)",
            self.max_grad_norm,
        )?;
        check(
            "bound_loss_coef",
            nonneg_f(f(self.bound_loss_coef)),
            "a non-negative number",
            self.bound_loss_coef,
        )?;
        check(
            "action_std",
            pos_f(f(self.action_std)),
            "a positive number",
            self.action_std,
        )?;
        check("actor_lr", pos_f(self.actor_lr), "a positive number", self.actor_lr)?;
        check("critic_lr", pos_f(self.critic_lr), "a positive number", self.critic_lr)?;
        if let OptimizerConfig::Sgd { momentum } = self.optimizer {
            check(
                "optimizer.momentum",
                momentum.is_finite() && (0.0..1.0).contains(&momentum),
                "a number in [0, 1)",
                momentum,
            )?;
        }
        check(
            "checkpoint_every",
            self.checkpoint_every > 0,
            positive,
            self.checkpoint_every,
        )?;
        check("test_episodes", self.test_episodes > 0, positive, self.test_episodes)?;
        check(
            "test_episode_s",
            pos_f(self.test_episode_s) && self.test_episode_s <= MAX_EPISODE_S,
            &format!("a positive number of seconds, at most {MAX_EPISODE_S}"),
            self.test_episode_s,
        )?;
        check(
            "curriculum_samples",
            !self.curriculum || self.curriculum_samples > 0,
            "a positive number of samples with the curriculum on",
            self.curriculum_samples,
        )?;
        if let Some(names) = &self.fall_contact_bodies {
            kinematics::catalogue::body_indices(&kinematics::humanoid3d(), names, "fall_contact_bodies")
                .map_err(|e| e.to_string())?;
        }
        if let Some(limit) = self.episode_time_limit_s {
            check(
                "episode_time_limit_s",
                pos_f(limit) && limit <= MAX_EPISODE_S,
                &format!("a positive number of seconds, at most {MAX_EPISODE_S}"),
                limit,
            )?;
        }
        let m = &self.motion;
        if !(m.window_s.is_finite() && m.window_s > 0.0 && m.window_s <= 10.0) {
            return Err(format!(
                "motion.window_s: expected a window in (0, 10] seconds, found {}",
                m.window_s
            ));
        }
        for (name, v) in [("motion.weight", m.weight), ("motion.scale", m.scale)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name}: expected a finite non-negative number, found {v}"));
            }
        }
        Ok(())
    }
}
