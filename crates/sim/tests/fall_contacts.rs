//! Per-clip fall contacts (`EnvConfig::fall_contact_bodies`, from `motions/clips.toml`): a clip
//! whose character is meant to touch the ground with its back, hands or knees is not ended by that
//! contact under its own settings, and is under walk's (the negative control each time).
use std::sync::Arc;

use kinematics::{Clip, Skeleton};
use sim::{EnvConfig, EnvError, ImitationEnv, StepOutcome};

fn load(name: &str) -> (Arc<Skeleton>, Arc<Clip>) {
    let (skeleton, clip) = crate::util::load(name);
    (Arc::new(skeleton), Arc::new(clip))
}

/// The fall-contact bodies of a shipped clip's entry in the catalogue.
fn settings_of(name: &str) -> Vec<String> {
    kinematics::catalogue::shipped()
        .settings(name)
        .expect("a shipped clip")
        .fall_contact_bodies
        .clone()
}

/// What happened when `clip` was replayed open loop (PD targets one control step ahead on the
/// reference) from `t0_s` for up to `steps` control steps with these fall-contact bodies.
struct Replay {
    /// The outcome of each step taken (the last is the ending, if any).
    outcomes: Vec<StepOutcome>,
    /// Every body that touched the ground (within 1 mm) after some step, by name.
    touched: std::collections::BTreeSet<String>,
}

fn replay(clip_name: &str, fall_bodies: Vec<String>, t0_s: f64, steps: usize) -> Replay {
    let (skeleton, clip) = load(clip_name);
    let config = EnvConfig {
        fall_contact_bodies: Some(fall_bodies),
        ..EnvConfig::default()
    };
    let mut env = ImitationEnv::new(skeleton.clone(), clip.clone(), config, 3, 0).expect("env builds");
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(t0_s, &mut obs);
    let mut target = clip.frame_pose(0).clone();
    let mut contacts = Vec::new();
    let mut replay = Replay {
        outcomes: Vec::new(),
        touched: Default::default(),
    };
    for _ in 0..steps {
        clip.sample_pose(env.reference_time_s() + 1.0 / 30.0, &skeleton, &mut target);
        let r = env.step_with_targets(&target.joint_rot_local, &mut obs);
        replay.outcomes.push(r.outcome);
        env.humanoid().ground_contacts(env.world(), 0.001, &mut contacts);
        replay
            .touched
            .extend(contacts.iter().map(|&b| skeleton.bodies[b].name.clone()));
        if r.outcome.is_done() {
            break;
        }
    }
    replay
}

#[test]
fn a_getup_that_starts_lying_is_not_ended_by_contact_and_is_with_walks_settings() {
    for clip in ["getup_faceup", "getup_facedown"] {
        // One second from the clip's first frame, lying on the ground.
        let own = replay(clip, settings_of(clip), 0.0, 30);
        assert!(
            own.outcomes.iter().all(|&o| o == StepOutcome::Running),
            "{clip}: {:?}",
            own.outcomes
        );
        // It really lies there: its back or front is on the ground, not only its feet.
        assert!(
            own.touched.contains("root") || own.touched.contains("chest"),
            "{clip} touched only {:?}",
            own.touched
        );
        // Control: walk's settings end the same start at once, as a fall, on the first of its
        // fall-contact bodies to land (a shoulder or the back, never only the feet).
        let walk_bodies = settings_of("walk");
        let walks = replay(clip, walk_bodies.clone(), 0.0, 30);
        assert_eq!(walks.outcomes, [StepOutcome::Fell], "{clip} with walk's settings");
        assert!(
            walks.touched.iter().any(|b| walk_bodies.contains(b)),
            "{:?}",
            walks.touched
        );
        // And the trunk alone (crawl's root, chest and neck, all in walk's list too) on the ground
        // ends it: the back lands within the second.
        let trunk = replay(clip, settings_of("crawl"), 0.0, 30);
        assert_eq!(
            trunk.outcomes.last(),
            Some(&StepOutcome::Fell),
            "{clip}: {:?}",
            trunk.outcomes
        );
        assert!(
            trunk.touched.contains("root") || trunk.touched.contains("chest"),
            "{:?}",
            trunk.touched
        );
    }
}

#[test]
fn crawls_hands_and_knees_on_the_ground_do_not_end_it() {
    // Half a second of crawling from the clip's start.
    let own = replay("crawl", settings_of("crawl"), 0.0, 15);
    assert!(
        own.outcomes.iter().all(|&o| o == StepOutcome::Running),
        "{:?}",
        own.outcomes
    );
    let limbs: Vec<&String> = own
        .touched
        .iter()
        .filter(|b| b.ends_with("_wrist") || b.ends_with("_knee") || b.ends_with("_elbow"))
        .collect();
    assert!(!limbs.is_empty(), "crawl touched only {:?}", own.touched);
    assert!(
        !own.touched.contains("chest") && !own.touched.contains("root"),
        "{:?}",
        own.touched
    );
    // Control: with walk's settings the same contact is a fall.
    let walks = replay("crawl", settings_of("walk"), 0.0, 15);
    assert_eq!(walks.outcomes.last(), Some(&StepOutcome::Fell), "{:?}", walks.outcomes);
}

#[test]
fn an_unknown_fall_body_is_an_error_that_lists_the_bodies() {
    let (skeleton, clip) = load("walk");
    let config = EnvConfig {
        fall_contact_bodies: Some(vec!["root".into(), "pelvis".into()]),
        ..EnvConfig::default()
    };
    let Err(EnvError::UnknownBody(e)) = ImitationEnv::new(skeleton.clone(), clip.clone(), config, 0, 0) else {
        panic!("an unknown body name must be refused");
    };
    let msg = e.to_string();
    assert!(
        msg.contains("\"pelvis\"") && msg.contains("left_wrist") && msg.contains("right_ankle"),
        "{msg}"
    );
    // Control: the character file's own flags (None) and an explicit list both build.
    let env = ImitationEnv::new(skeleton.clone(), clip.clone(), EnvConfig::default(), 0, 0).unwrap();
    assert_eq!(env.fall_contact_flags().iter().filter(|&&f| f).count(), 13);
    let config = EnvConfig {
        fall_contact_bodies: Some(vec!["root".into()]),
        ..EnvConfig::default()
    };
    let env = ImitationEnv::new(skeleton, clip, config, 0, 0).unwrap();
    assert_eq!(env.fall_contact_flags().iter().filter(|&&f| f).count(), 1);
}
