//! PPO on Burn for mimic's imitation environments.
//!
//! # Brief overview
//! - [`PpoConfig`]: every hyperparameter, DeepMimic's values in the docs.
//! - [`policy`]: actor and critic MLPs and the Gaussian log-density; [`inference`]: a frozen copy of
//!   a network for rollouts and evaluations, without Burn's tensors.
//! - [`gae`]: advantages with typed endings (falls are terminal, time limits bootstrap).
//! - [`update`]: clipped surrogate, value and bound losses, global gradient-norm clipping.
//! - [`normalizer`]: running observation statistics, frozen after a budget, phase kept fixed.
//! - [`rollout`]: collecting a rollout under a frozen policy; [`learn`]: the PPO update on one.
//! - [`collective`]: data-parallel training over N ranks (threads in tests, MPI in the `ppo-mpi`
//!   crate): averaged gradients, shared advantage and observation statistics; [`ranks`]: each
//!   rank's figures (`ranks.csv`).
//! - [`train`]: the loop, sequential or overlapped; [`checkpoint`]: everything needed to resume, written
//!   atomically; [`metrics`]: `metrics.csv` and SVG learning curves; [`evaluate`]: test episodes.
//! - [`policy_file`]: a trained policy to ship (mean network and normaliser, f16, with a card),
//!   written by `ppo export` and played by `ppo --eval NAME` and the viewer.
//! - [`app`]: the `ppo` command itself (parse, dispatch, stop on Ctrl-C), which the `ppo` and
//!   `ppo-mpi` programs share.
//!
//! # Backend
//! Burn 0.22 with the pure-Rust `flex` CPU backend (no system libraries; `ndarray` would double the
//! build and is slower at small batches, `../shared/docs/rust-stack.md` §3). Its matrix products
//! come from the `gemm` crate, built with its AVX-512 kernels (`x86-v4`; CPUs without AVX-512 get
//! the AVX2 ones). Rollouts and evaluations run the actor through [`inference::FrozenMlp`], the same
//! gemm kernel on plain buffers, bit-identical to Burn's forward: `cargo bench --bench
//! policy_forward` gives 258 µs against Burn's 379 µs for DeepMimic's 197-1024-512-36 actor at
//! batch 16 (one control step of the default 16 environments). The learner evaluates the critic
//! once per iteration in batches of 1024.
//!
//! # Differences from DeepMimic's learner, on purpose
//! Adam instead of momentum SGD by default (SGD is `optimizer = { kind = "sgd", momentum = 0.9 }`),
//! every step is stochastic (no exploration-rate anneal from 1 to 0.2), every iteration starts from
//! fresh resets (so resumed runs are exact; a segment still running at its end is bootstrapped), and
//! test returns never include the motion term.
//!
//! Not for: simulation (that is `sim`) or drawing characters (`viewer`).
#![deny(missing_docs)]

pub mod app;
pub mod checkpoint;
pub mod cli;
pub mod collective;
pub mod config;
pub mod envs;
pub mod evaluate;
pub mod experiment;
pub mod gae;
pub mod inference;
pub mod learn;
pub mod metrics;
pub mod normalizer;
pub mod policy;
pub mod policy_file;
pub mod ranks;
/// The experiment report and the `metrics.csv` format (the `report` crate, which trains nothing).
pub use report;
pub mod rollout;
pub mod run;
pub mod subnormals;
pub mod train;
pub mod update;

pub use config::{OptimizerConfig, PpoConfig};
pub use envs::{EpisodeStats, ImitationVecEnv, SegmentEnd, VecEnvironment};
pub use gae::{Ending, compute_gae};
pub use normalizer::Normalizer;
