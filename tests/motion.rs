//! Invariants of the motion-encoding term: it is off until `t >= T`; it sees the direction of
//! movement that point-to-point losses cannot (the pendulum); batching gives the same numbers as
//! one-by-one evaluation.
use glam::{Quat, Vec3};
use kinematics::{CharacterState, Skeleton, humanoid3d};
use reward::{ImitationReward, Operator, RewardBatch, RewardConfig, keypoint_loss};

use crate::util::load;

/// The right shoulder swings the arm about z: θ(t) = A·sin(ωt). Root and everything else still.
fn pendulum(s: &Skeleton, theta: f32, rate: f32) -> CharacterState {
    let mut c = CharacterState::new(s);
    c.pose.root_pos_world_m = Vec3::new(0.0, 0.9, 0.0);
    c.pose.joint_rot_local[6] = Quat::from_rotation_z(theta);
    c.velocity.joint_angvel_local_rad_per_s[6] = Vec3::new(0.0, 0.0, rate);
    c.update_world();
    c
}

#[test]
fn pendulum_reversed_in_time_has_equal_lp_but_separated_lm() {
    let s = humanoid3d();
    let (amp, omega) = (1.0_f32, std::f32::consts::TAU); // one swing cycle per second
    let theta = |t: f64| amp * (omega * t as f32).sin();
    let rate = |t: f64| amp * omega * (omega * t as f32).cos();
    let t_cross = 1.0; // θ = 0, moving towards +θ at full speed
    for operator in [Operator::Displacement, Operator::Cross] {
        let mut config = RewardConfig::default().with_motion(true);
        config.motion.window_s = 0.25;
        config.motion.operator = operator;
        // Cross products are in m² and smaller than displacements: that operator needs a larger k_m.
        config.motion.scale = if operator == Operator::Cross { 200.0 } else { 10.0 };
        let reward = ImitationReward::new(&s, config).unwrap();
        let (mut ha, mut hb) = (reward.motion_history(1.0 / 30.0), reward.motion_history(1.0 / 30.0));
        let mut at_cross = None;
        for i in 0..=30 {
            let t = f64::from(i) / 30.0;
            let reference = pendulum(&s, theta(t), rate(t));
            let a = pendulum(&s, theta(t), rate(t));
            // B runs the same arc backwards in time around t_cross: θ_B(t) = θ(2·t_cross − t).
            let b = pendulum(&s, theta(2.0 * t_cross - t), -rate(2.0 * t_cross - t));
            let ra = reward.step(&mut ha, t, &a, &reference).unwrap();
            let rb = reward.step(&mut hb, t, &b, &reference).unwrap();
            if i == 30 {
                let lp = (
                    keypoint_loss(&a, &reference, &reward.motion().keypoints),
                    keypoint_loss(&b, &reference, &reward.motion().keypoints),
                );
                at_cross = Some((lp, ra, rb));
            }
        }
        let ((lp_a, lp_b), ra, rb) = at_cross.unwrap();
        // Same positions at the crossing: L_P is zero for both, and so is every positional term.
        assert!(lp_a < 1e-5 && lp_b < 1e-5, "{operator:?}: L_P {lp_a} {lp_b}");
        assert!(rb.pose > 0.99999 && rb.end_effector > 0.99999);
        // The motion term sees the direction: A matches, B is far off.
        let (lm_a, lm_b) = (ra.errors.motion.unwrap().l_m, rb.errors.motion.unwrap().l_m);
        assert!(lm_a < 1e-5, "{operator:?}: L_M(A) {lm_a}");
        // The hand moves ~0.5 m along the arc in T = 0.25 s; reversed, the displacement flips.
        let floor = if operator == Operator::Displacement { 0.5 } else { 0.1 };
        assert!(lm_b > floor, "{operator:?}: L_M(B) {lm_b}");
        assert_eq!(ra.motion, Some(1.0));
        assert!(rb.motion.unwrap() < 0.8, "{operator:?}: r_m(B) {:?}", rb.motion);
    }
}

#[test]
fn motion_term_switches_on_once_t_reaches_the_window() {
    let (s, clip) = load("walk");
    let (_, other) = load("run");
    let mut config = RewardConfig::default().with_motion(true);
    config.motion.window_s = 0.2;
    let reward = ImitationReward::new(&s, config.clone()).unwrap();
    let plain = ImitationReward::new(&s, config.with_motion(false)).unwrap();
    let mut history = reward.motion_history(1.0 / 30.0);
    let (mut sim, mut reference) = (CharacterState::new(&s), CharacterState::new(&s));
    for i in 0..12 {
        let t = 5.0 + f64::from(i) / 30.0; // episodes may start at any reference time
        sim.set_from_clip(&other, t, &s);
        reference.set_from_clip(&clip, t, &s);
        let r = reward.step(&mut history, t, &sim, &reference).unwrap();
        let p = plain.evaluate(&sim, &reference, None);
        if i < 6 {
            assert_eq!(r.motion, None, "step {i}");
            assert_eq!(r.total, p.total);
        } else {
            let m = r.motion.expect("active once t - t0 >= T");
            let expect = (0.2 * m + (p.total * 1.0)) / 1.2;
            assert!((r.total - expect).abs() < 1e-6, "step {i}");
        }
    }
    // A new episode forgets the past.
    history.clear();
    assert!(
        reward
            .step(&mut history, 9.0, &sim, &reference)
            .unwrap()
            .motion
            .is_none()
    );
    // Records closer than the history was sized for are an error, not silent truncation.
    assert!(reward.step(&mut history, 9.001, &sim, &reference).is_err());
}

#[test]
fn batch_matches_one_by_one_evaluation() {
    let (s, clip) = load("spinkick");
    let reward = ImitationReward::new(&s, RewardConfig::default().with_motion(true)).unwrap();
    let n = 8;
    let mut batch = RewardBatch::new(&s, &reward, n, 1.0 / 30.0);
    let mut singles: Vec<_> = (0..n).map(|_| reward.motion_history(1.0 / 30.0)).collect();
    for step in 0..20 {
        let times: Vec<f64> = (0..n).map(|i| f64::from(step) / 30.0 + 0.1 * i as f64).collect();
        for ((sim, reference), &t) in batch.sims.iter_mut().zip(batch.refs.iter_mut()).zip(&times) {
            clip.sample(t + 0.05, &s, &mut sim.pose, &mut sim.velocity);
            clip.sample(t, &s, &mut reference.pose, &mut reference.velocity);
        }
        batch.evaluate(&reward, &times).unwrap();
        for i in 0..n {
            let r = reward
                .step(&mut singles[i], times[i], &batch.sims[i], &batch.refs[i])
                .unwrap();
            assert_eq!(r, batch.terms[i]);
        }
    }
    assert!(batch.terms.iter().all(|t| t.motion.is_some() && t.total < 1.0));
}

#[test]
fn compare_of_a_clip_with_itself_is_perfect_and_with_another_is_not() {
    let (s, walk) = load("walk");
    let (_, run) = load("run");
    let reward = ImitationReward::new(&s, RewardConfig::default().with_motion(true)).unwrap();
    let same = reward::compare_clips(&s, &reward, &walk, &walk).unwrap();
    assert_eq!(same.mean.total, 1.0);
    assert_eq!(same.mean.lm, Some(0.0));
    assert_eq!(same.per_frame.len(), 39);
    assert!(same.per_frame[0].terms.motion.is_none() && same.per_frame[38].terms.motion.is_some());
    let diff = reward::compare_clips(&s, &reward, &run, &walk).unwrap();
    assert!(diff.mean.total < 0.5 && diff.mean.lp > 0.5 && diff.mean.lm.unwrap() > 1.0);
}
