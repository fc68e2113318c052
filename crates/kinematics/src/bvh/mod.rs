//! BVH motion capture: the parser ([`Bvh`]), the joint map from a source skeleton to humanoid3d
//! ([`JointMap`], with built-in naming families and TOML map files) and retargeting by rotations
//! ([`retarget`]), behind `kinematics import-bvh`; and humanoid3d poses written as BVH
//! ([`humanoid3d_to_bvh`]).
//!
//! The parser is mimic's own (about 450 lines) rather than a crate: `bvh_anim` 0.4 calls itself
//! alpha quality and has 2019-era dependencies, `bvh_anim_parser` pulls in the `cargo` crate, and
//! neither names the line and token of an error; this one is fuzzed with the other parsers
//! (`tests/fuzz.rs`).

pub mod export;
pub mod map;
pub mod parse;
pub mod retarget;

pub use export::humanoid3d_to_bvh;
pub use map::{JointMap, MapError};
pub use parse::{Bvh, BvhError, BvhJoint, Channel};
pub use retarget::{RetargetError, RetargetOptions, RetargetReport, Retargeted, retarget};
