//! mimic: a Rust-native DeepMimic. This facade re-exports the workspace crates for the integration
//! tests in `tests/` and the benchmarks in `benches/`.
//!
//! - [`kinematics`]: skeletons, clips, forward kinematics.
//! - [`reward`]: the imitation reward, the motion-encoding term, clip metrics.
pub use kinematics;
pub use reward;
