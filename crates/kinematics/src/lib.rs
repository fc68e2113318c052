//! Skeletons, motion clips and forward kinematics for DeepMimic-style characters.
//!
//! # Brief overview
//! - [`Skeleton`] describes a character (joints, bodies, gains, limits, reward weights);
//!   [`humanoid3d()`] is DeepMimic's humanoid and [`load_character`] reads DeepMimic's JSON.
//! - [`ClipFile`] parses DeepMimic's motion files; [`Clip`] samples them at any time into a
//!   [`Pose`] and [`PoseVelocity`], handling loops and reference velocities.
//! - [`WorldPose`] is forward kinematics (joints, bodies, COM, heading), and [`CharacterState`]
//!   bundles the three: it is what the reward crate compares.
//! - [`math`] is the one home of quaternion and heading conventions (y-up, w-first files).
//! - [`catalogue`] holds the shipped clips' training settings (`motions/clips.toml`, compiled in):
//!   which bodies end an episode on ground contact, and the longest training episode.
//! - [`check_clip`] is the clip checker behind `cargo run -p kinematics -- check FILE`.
//! - [`bvh`] reads BVH motion capture and retargets it onto humanoid3d
//!   (`cargo run -p kinematics -- import-bvh FILE`).
//!
//! Not for: physics (that is `sim`), rewards (`reward`), or rendering.
//!
//! ```
//! use kinematics::{humanoid3d, CharacterState, Clip, ClipFile, ClipOptions};
//! let skeleton = humanoid3d();
//! let text = r#"{"Loop": "wrap", "Frames": [
//!   [0.5, 0,0.9,0, 1,0,0,0, 1,0,0,0, 1,0,0,0, 1,0,0,0, 0, 1,0,0,0, 1,0,0,0, 0, 1,0,0,0, 0, 1,0,0,0, 1,0,0,0, 0],
//!   [0.0, 1,0.9,0, 1,0,0,0, 1,0,0,0, 1,0,0,0, 1,0,0,0, 0, 1,0,0,0, 1,0,0,0, 0, 1,0,0,0, 0, 1,0,0,0, 1,0,0,0, 0]]}"#;
//! let file = ClipFile::parse(text, "inline.txt".as_ref(), &skeleton).unwrap();
//! let clip = Clip::from_file(&file, &skeleton, ClipOptions::default());
//! let mut state = CharacterState::new(&skeleton);
//! state.set_from_clip(&clip, 0.25, &skeleton);
//! assert!((state.pose.root_pos_world_m.x - 0.5).abs() < 1e-6);
//! assert!((state.velocity.root_linvel_world_m_per_s.x - 2.0).abs() < 1e-5);
//! ```
#![deny(missing_docs)]

pub mod bvh;
pub mod catalogue;
pub mod character_file;
pub mod check;
pub mod clip;
pub mod clip_file;
pub mod fk;
pub mod humanoid3d;
pub mod math;
pub mod pose;
pub mod skeleton;
pub mod velocity;

pub use character_file::{CharacterFileError, CharacterFiles, load_character};
pub use check::{ClipReport, check_clip};
pub use clip::{Clip, ClipOptions, ClipTime, CycleOffset, VelocityFilter};
pub use clip_file::{ClipFile, ClipFileError, LoopMode};
pub use fk::{CharacterState, WorldPose};
pub use humanoid3d::humanoid3d;
pub use pose::{Pose, PoseVelocity};
pub use skeleton::{AxisLimit, Body, Joint, JointId, JointKind, PdGains, Shape, Skeleton, SkeletonError};
