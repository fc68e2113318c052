//! The short hostile soak over every shipped clip (it drives `mimic::soak`, the root crate's soak
//! harness, so it lives here rather than with sim's tests in `crates/sim/tests`).
use std::sync::Arc;

/// The short hostile soak (CI's variant of `cargo run --release --example hostile_soak`): every
/// shipped clip, without and with the motion term, 300 control steps each of random, extreme
/// (±1e30, ±f32::MAX), bang-bang and non-finite actions and random pushes of up to 300 N·s. No panic,
/// no contract violation (finite observations, rewards in [0, 1], rejected actions change nothing,
/// non-finite ones are always rejected), and the counts show the hostile inputs really happened:
/// about one action in ten rejected, pushes applied, and episodes ended by falls.
#[test]
fn fifteen_clips_survive_hostile_actions_and_pushes_with_typed_endings() {
    let skeleton = Arc::new(kinematics::humanoid3d());
    let clips: Vec<(String, Arc<kinematics::Clip>)> = ppo::run::shipped_clips()
        .into_iter()
        .map(|n| {
            let c = ppo::run::resolve_clip(&n)
                .unwrap()
                .load(&skeleton, kinematics::ClipOptions::default())
                .unwrap();
            (n, Arc::new(c))
        })
        .collect();
    assert_eq!(clips.len(), 15, "all shipped clips");
    let r = mimic::soak::soak_clips(&skeleton, &clips, 300, 5, &|_, _, _| {});
    eprintln!("{r:?}");
    assert!(r.violations.is_empty(), "{:#?}", r.violations);
    assert_eq!(r.steps, 30 * 300);
    let attempts = (r.steps + r.rejected) as f64;
    assert!(
        (0.05..0.15).contains(&(r.rejected as f64 / attempts)),
        "rejected {}",
        r.rejected
    );
    assert!(
        r.pushes > 200 && r.ignored_pushes > 10,
        "pushes {} / {}",
        r.pushes,
        r.ignored_pushes
    );
    assert!(r.fell > 30, "hostile actions topple the character: {} falls", r.fell);
}
