//! Invariants of the imitation environment: reset reproduces the reference (reward ≈ 1, no ground
//! penetration); open-loop replay keeps the character up for a measurable time; bad actions are
//! rejected without panicking; endings are typed; runs are bit-identical for the same seed and
//! independent of the thread count.
use std::sync::Arc;

use kinematics::Skeleton;
use sim::{ActionError, EnvConfig, ImitationEnv, StepOutcome, VecEnv, VecEnvError};

use crate::util::load;

fn env(name: &str, config: EnvConfig) -> (Skeleton, ImitationEnv) {
    let (s, clip) = load(name);
    let e = ImitationEnv::new(Arc::new(s.clone()), Arc::new(clip), config, 11, 0).unwrap();
    (s, e)
}

#[test]
fn reset_matches_the_reference_and_clears_the_ground() {
    let (s, mut e) = env("spinkick", EnvConfig::default());
    let mut obs = vec![0.0; e.observation_len()];
    assert_eq!((e.observation_len(), e.action_len()), (197, 36));
    for _ in 0..10 {
        e.reset(&mut obs);
        // Spinkick leaves the ground mid-kick, so only penetration is bounded here.
        let lowest = e.sim_state().world.lowest_point_m(&s);
        assert!(lowest >= -1e-4, "lowest point {lowest}");
        let gap = (e.sim_state().world.lowest_point_m(&s) - e.reference_state().world.lowest_point_m(&s)).abs();
        assert!(gap < 1e-5, "simulation and reference differ at reset by {gap} m");
        let root = e.sim_state().pose.root_pos_world_m;
        assert!(root.x.abs() < 1e-6 && root.z.abs() < 1e-6);
        assert!(obs.iter().all(|v| v.is_finite()));
        assert!((0.0..1.0).contains(&obs[0]));
    }
    // Walk always has a foot down: after the lift the lowest point is the 1 mm clearance or above.
    let (s, mut e) = env("walk", EnvConfig::default());
    for _ in 0..10 {
        e.reset(&mut obs);
        let lowest = e.sim_state().world.lowest_point_m(&s);
        assert!((-1e-4..0.03).contains(&lowest), "walk lowest point {lowest}");
    }
}

/// Open-loop replay from phase 0: PD targets = the reference pose one control step ahead.
fn replay_seconds(name: &str) -> f64 {
    let (s, mut e) = env(
        name,
        EnvConfig {
            random_start: false,
            ..EnvConfig::default()
        },
    );
    let clip = e.clip().clone();
    let mut obs = vec![0.0; e.observation_len()];
    e.reset_at(0.0, &mut obs);
    let mut target = clip.frame_pose(0).clone();
    for _ in 0..600 {
        clip.sample_pose(e.reference_time_s() + 1.0 / 30.0, &s, &mut target);
        let r = e.step_with_targets(&target.joint_rot_local, &mut obs);
        if r.outcome.is_done() {
            assert_eq!(r.outcome, StepOutcome::Fell, "{name}");
            return e.episode_time_s();
        }
    }
    e.episode_time_s()
}

#[test]
fn open_loop_replay_keeps_the_reference_for_a_while_then_falls() {
    let walk = replay_seconds("walk");
    let spinkick = replay_seconds("spinkick");
    eprintln!("open-loop replay before falling: walk {walk:.2} s, spinkick {spinkick:.2} s");
    // Without feedback the character cannot balance for long, but the servos must follow the first
    // part of the motion rather than collapse at once.
    assert!((0.3..20.0).contains(&walk), "walk {walk}");
    assert!(spinkick >= 0.3, "spinkick {spinkick}");
}

#[test]
fn first_steps_of_replay_score_a_high_reward() {
    let (s, mut e) = env(
        "walk",
        EnvConfig {
            random_start: false,
            ..EnvConfig::default()
        },
    );
    let clip = e.clip().clone();
    let mut obs = vec![0.0; e.observation_len()];
    e.reset_at(0.2, &mut obs);
    let mut target = clip.frame_pose(0).clone();
    clip.sample_pose(e.reference_time_s() + 1.0 / 30.0, &s, &mut target);
    let r = e.step_with_targets(&target.joint_rot_local, &mut obs);
    assert!(r.reward > 0.7, "first replay step reward {} ({:?})", r.reward, r.terms);
}

#[test]
fn bad_actions_are_rejected_and_huge_ones_clamped() {
    let (_, mut e) = env("walk", EnvConfig::default());
    let mut obs = vec![0.0; e.observation_len()];
    e.reset(&mut obs);
    let mut a = vec![0.0_f32; e.action_len()];
    a[12] = f32::NAN;
    let err = e.step(&a, &mut obs).unwrap_err();
    assert!(matches!(err, ActionError::NonFinite { index: 12, .. }), "{err}");
    assert!(err.to_string().contains("right_knee angle"), "{err}");
    assert!(matches!(
        e.step(&a[..5], &mut obs),
        Err(ActionError::Length { found: 5, expected: 36 })
    ));
    a[12] = 1e30;
    a[0] = -1e30;
    let r = e.step(&a, &mut obs).unwrap();
    assert_ne!(r.outcome, StepOutcome::Diverged);
    assert!(obs.iter().all(|v| v.is_finite()));
}

#[test]
fn time_limit_is_its_own_outcome() {
    let (_, mut e) = env(
        "walk",
        EnvConfig {
            time_limit_s: 0.2,
            early_termination: false,
            ..EnvConfig::default()
        },
    );
    let mut obs = vec![0.0; e.observation_len()];
    e.reset(&mut obs);
    let a = vec![0.0_f32; e.action_len()];
    let outcomes: Vec<StepOutcome> = (0..6).map(|_| e.step(&a, &mut obs).unwrap().outcome).collect();
    assert_eq!(outcomes[..5], [StepOutcome::Running; 5]);
    assert_eq!(outcomes[5], StepOutcome::TimeLimit);
    assert_eq!(e.counts().time_limit, 1);
}

#[test]
fn one_shot_clip_ends_with_clip_ended() {
    let (_, mut e) = env(
        "kick",
        EnvConfig {
            random_start: false,
            early_termination: false,
            ..EnvConfig::default()
        },
    );
    let mut obs = vec![0.0; e.observation_len()];
    e.reset_at(1.4, &mut obs);
    let a = vec![0.0_f32; e.action_len()];
    let mut last = StepOutcome::Running;
    for _ in 0..10 {
        last = e.step(&a, &mut obs).unwrap().outcome;
        if last.is_done() {
            break;
        }
    }
    assert_eq!(last, StepOutcome::ClipEnded);
}

#[test]
fn zero_action_falls_and_scores_zero() {
    let (_, mut e) = env("walk", EnvConfig::default());
    let mut obs = vec![0.0; e.observation_len()];
    e.reset(&mut obs);
    let a = vec![0.0_f32; e.action_len()];
    let mut fell = None;
    for _ in 0..300 {
        let r = e.step(&a, &mut obs).unwrap();
        if r.outcome.is_done() {
            fell = Some(r);
            break;
        }
    }
    let r = fell.expect("a character with bent knees and no balance falls within 10 s");
    assert_eq!(r.outcome, StepOutcome::Fell);
    assert_eq!(r.reward, 0.0);
}

fn rollout(num_envs: usize, threads: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
    let (s, clip) = load("spinkick");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut v = VecEnv::new(Arc::new(s), Arc::new(clip), &EnvConfig::default(), num_envs, seed).unwrap();
        let mut rewards = Vec::new();
        let mut actions = vec![0.0_f32; num_envs * v.action_len()];
        for step in 0..40 {
            for (i, a) in actions.iter_mut().enumerate() {
                *a = (((i * 7 + step * 13) % 17) as f32 / 17.0 - 0.5) * 0.4;
            }
            v.step(&actions).unwrap();
            rewards.extend_from_slice(&v.rewards);
        }
        (v.observations.clone(), rewards)
    })
}

#[test]
fn same_seed_is_bit_identical_whatever_the_thread_count() {
    let (obs1, r1) = rollout(6, 1, 5);
    let (obs2, r2) = rollout(6, 2, 5);
    let (obs3, r3) = rollout(6, 2, 5);
    assert!(obs1.iter().zip(&obs2).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(r1.iter().zip(&r2).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(obs2.iter().zip(&obs3).all(|(a, b)| a.to_bits() == b.to_bits()) && r2 == r3);
    let (obs4, _) = rollout(6, 2, 6);
    assert_ne!(obs1, obs4, "another seed gives other starts");
}

#[test]
fn vec_env_rejects_bad_batches() {
    let (s, clip) = load("walk");
    let mut v = VecEnv::new(Arc::new(s), Arc::new(clip), &EnvConfig::default(), 3, 1).unwrap();
    assert!(matches!(
        v.step(&[0.0; 10]),
        Err(VecEnvError::Shape {
            found: 10,
            expected: 108
        })
    ));
    let mut a = vec![0.0; 108];
    a[40] = f32::INFINITY;
    assert!(matches!(v.step(&a), Err(VecEnvError::Action { env: 1, .. })));
}
