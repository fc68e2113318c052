//! DeepMimic's imitation reward, the motion-encoding term, and clip-to-clip metrics.
//!
//! # Brief overview
//! - [`RewardConfig`] holds every weight and scale; [`Preset`] gives DeepMimic's code
//!   (0.5/0.05/0.15/0.2/0.1) and the paper's printed formula (0.65/0.1/0.15/0.1).
//! - [`ImitationReward::evaluate`] compares two [`kinematics::CharacterState`]s and returns
//!   [`RewardTerms`] with every term and its error; [`ImitationReward::step`] also feeds the
//!   motion-encoding histories ([`MotionHistory`]) and adds the motion term once `t >= T`.
//! - [`terms`] holds one pure function per error; [`metrics`] the `L_P` / `L_R` losses
//!   (`L_M` comes from [`MotionEncoding::error`]).
//! - [`RewardBatch`] evaluates N pairs into preallocated output; [`compare_clips`] runs the
//!   `compare A B` command.
//!
//! Not for: physics, simulation state readout, or learning. This crate sees glam and kinematics only.
//!
//! ```
//! use kinematics::{humanoid3d, CharacterState};
//! use reward::{ImitationReward, RewardConfig};
//! let skeleton = humanoid3d();
//! let reward = ImitationReward::new(&skeleton, RewardConfig::default()).unwrap();
//! let a = CharacterState::new(&skeleton);
//! let terms = reward.evaluate(&a, &a.clone(), None);
//! assert_eq!(terms.total, 1.0);
//! ```
#![deny(missing_docs)]

pub mod batch;
pub mod compare;
pub mod config;
pub mod imitation;
pub mod metrics;
pub mod motion_encoding;
pub mod terms;

pub use batch::RewardBatch;
pub use compare::{ComparedTerms, Comparison, FrameComparison, compare_clips};
pub use config::{
    ComQuantity, EndEffectorAggregation, JointAggregation, Keypoints, MotionEncodingConfig, Operator, Preset,
    RewardConfig, RootErrorWeights, TermScales, TermWeights,
};
pub use imitation::{ImitationReward, RewardError, RewardTerms, TermErrors};
pub use metrics::{keypoint_loss, rotation_loss};
pub use motion_encoding::{KeypointHistory, MotionEncoding, MotionEncodingError, MotionError, MotionHistory};
