//! Shared helpers: shipped clips, from the compiled-in catalogue.
use kinematics::catalogue::ClipSource;
use kinematics::{Clip, ClipOptions, Skeleton, humanoid3d};

/// humanoid3d and a shipped clip.
pub fn load(name: &str) -> (Skeleton, Clip) {
    let s = humanoid3d();
    let c = ClipSource::resolve(name)
        .expect("a shipped clip")
        .load(&s, ClipOptions::default())
        .expect("shipped clip loads");
    (s, c)
}
