//! PPO on Burn for mimic's imitation environments.
//!
//! # Brief overview
//! - [`PpoConfig`]: every hyperparameter, DeepMimic's values in the docs.
//! - [`policy`]: actor and critic MLPs and the Gaussian log-density.
//! - [`gae`]: advantages with typed endings (falls are terminal, time limits bootstrap).
//! - [`update`]: clipped surrogate, value and bound losses, global gradient-norm clipping.
//! - [`normalizer`]: running observation statistics, frozen after a budget, phase kept fixed.
//! - [`rollout`]: collecting a rollout under a frozen policy; [`learn`]: the PPO update on one.
//! - [`collective`]: data-parallel training over N ranks (threads in tests, MPI with the `mpi`
//!   feature): averaged gradients, shared advantage and observation statistics; [`ranks`]: each
//!   rank's figures (`ranks.csv`).
//! - [`train`]: the loop, sequential or overlapped; [`checkpoint`]: everything needed to resume, written
//!   atomically; [`metrics`]: `metrics.csv` and SVG learning curves; [`evaluate`]: test episodes.
//!
//! # Backend
//! Burn 0.22 with the pure-Rust `flex` CPU backend (no system libraries; `ndarray` would double the
//! build and is slower at small batches, `../shared/docs/rust-stack.md` §3). Rollouts use it too:
//! `cargo bench --bench policy_forward` on this project's 2-core machine gives, for DeepMimic's
//! 197-1024-512-36 actor, Burn 74 µs vs a plain f32 forward 61 µs at batch 1, but 556 µs vs 940 µs at
//! batch 16 (one control step of the default 16 environments) and 1.76 ms vs 4.46 ms at batch 64. The
//! rollout makes one batched actor forward per control step and evaluates the critic once per
//! iteration in batches of 1024.
//!
//! # Differences from DeepMimic's learner, on purpose
//! Adam instead of momentum SGD by default (SGD is `optimizer = { kind = "sgd", momentum = 0.9 }`),
//! every step is stochastic (no exploration-rate anneal from 1 to 0.2), every iteration starts from
//! fresh resets (so resumed runs are exact; a segment still running at its end is bootstrapped), and
//! test returns never include the motion term.
//!
//! Not for: simulation (that is `sim`) or drawing characters (`viewer`).
#![deny(missing_docs)]

pub mod checkpoint;
pub mod cli;
pub mod collective;
pub mod config;
pub mod envs;
pub mod evaluate;
pub mod experiment;
pub mod gae;
pub mod learn;
pub mod metrics;
pub mod normalizer;
pub mod policy;
pub mod ranks;
pub mod report;
pub mod rollout;
pub mod run;
pub mod subnormals;
pub mod train;
pub mod update;

pub use config::{OptimizerConfig, PpoConfig};
pub use envs::{EpisodeStats, ImitationVecEnv, SegmentEnd, VecEnvironment};
pub use gae::{Ending, compute_gae};
pub use normalizer::Normalizer;
