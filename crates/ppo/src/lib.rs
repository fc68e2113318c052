//! PPO on Burn for mimic's imitation environments.
//!
//! # Brief overview
//! - [`PpoConfig`]: every hyperparameter, DeepMimic's values in the docs.
//! - [`policy`]: actor and critic MLPs and the Gaussian log-density.
//! - [`gae`]: advantages with typed endings (falls are terminal, time limits bootstrap).
//! - [`update`]: clipped surrogate, value and bound losses, global gradient-norm clipping.
//! - [`normalizer`]: running observation statistics, frozen after a budget, phase kept fixed.
//! - [`train`]: the loop, top to bottom; [`checkpoint`]: everything needed to resume, written
//!   atomically; [`metrics`]: `metrics.csv` and SVG learning curves; [`evaluate`]: test episodes.
//!
//! Not for: simulation (that is `sim`) or drawing characters (`viewer`).
#![deny(missing_docs)]

pub mod checkpoint;
pub mod cli;
pub mod config;
pub mod envs;
pub mod evaluate;
pub mod gae;
pub mod metrics;
pub mod normalizer;
pub mod policy;
pub mod run;
pub mod train;
pub mod update;

pub use config::{OptimizerConfig, PpoConfig};
pub use envs::{EpisodeStats, ImitationVecEnv, VecEnvironment};
pub use gae::{Ending, compute_gae};
pub use normalizer::Normalizer;
