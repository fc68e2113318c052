//! Invariants of the simulated humanoid and its PD servos at the default settings (120 Hz, 8 PGS
//! iterations): a held character settles on a walk frame within 3° in 0.5 s (measured 2.6°, right
//! shoulder); it tracks the walk and spinkick clips with a bounded mean joint error (measured 5.4° and
//! 17.1°; 5.2° and 15.7° at 600 Hz × 2, the rest is the servos' kd/kp = 0.1 s lag); joints stay within
//! 1 mm of their anchors under violent random targets (joint projection; 28.7 mm without it, see
//! docs/sim.md); a passive ragdoll comes to rest.
use std::sync::Arc;

use glam::Quat;
use kinematics::math::angle_between;
use kinematics::{Clip, Skeleton};
use sim::{EnvConfig, ImitationEnv};

use crate::util::load;

fn env_for(s: &Skeleton, clip: Clip, config: EnvConfig) -> ImitationEnv {
    ImitationEnv::new(Arc::new(s.clone()), Arc::new(clip), config, 7, 0).unwrap()
}

fn held_config() -> EnvConfig {
    EnvConfig {
        random_start: false,
        early_termination: false,
        ..EnvConfig::default()
    }
}

/// Per-joint angle between the simulated local rotation and the target (rad), actuated joints only.
fn joint_errors(s: &Skeleton, sim: &kinematics::Pose, target: &[Quat]) -> Vec<(String, f32)> {
    s.joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind.is_actuated())
        .map(|(i, j)| (j.name.clone(), angle_between(sim.joint_rot_local[i], target[i])))
        .collect()
}

#[test]
fn held_character_settles_on_a_walk_frame_within_3_degrees_in_half_a_second() {
    let (s, walk) = load("walk");
    let frame = walk.frame_pose(10).clone();
    let mut env = env_for(&s, walk, held_config());
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(0.0, &mut obs);
    // From the rest pose (arms down, legs straight) to the walk frame.
    env.hold_in_air(&kinematics::Pose::identity(s.num_joints()), 2.0);
    for _ in 0..15 {
        env.step_with_targets(&frame.joint_rot_local, &mut obs);
    }
    let errors = joint_errors(&s, &env.sim_state().pose, &frame.joint_rot_local);
    let worst = errors
        .iter()
        .cloned()
        .fold((String::new(), 0.0_f32), |a, b| if b.1 > a.1 { b } else { a });
    eprintln!(
        "settle after 0.5 s: worst {} {:.2}°, all {:?}",
        worst.0,
        worst.1.to_degrees(),
        errors
            .iter()
            .map(|(n, e)| format!("{n} {:.2}", e.to_degrees()))
            .collect::<Vec<_>>()
    );
    assert!(
        worst.1.to_degrees() < 3.0,
        "worst joint {} off by {:.2}°",
        worst.0,
        worst.1.to_degrees()
    );
}

/// Root held, PD targets following `clip` in time: mean and max joint angle error (rad).
fn tracking_error(name: &str) -> (f32, f32) {
    let (s, clip) = load(name);
    let clip_copy = clip.clone();
    let mut env = env_for(&s, clip, held_config());
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(0.0, &mut obs);
    env.hold_in_air(clip_copy.frame_pose(0), 2.0);
    let mut target = clip_copy.frame_pose(0).clone();
    let (mut sum, mut n, mut worst) = (0.0_f32, 0, 0.0_f32);
    let steps = (2.0 * clip_copy.duration_s() * 30.0) as usize;
    for i in 1..=steps {
        let t = i as f64 / 30.0;
        clip_copy.sample_pose(t, &s, &mut target);
        env.step_with_targets(&target.joint_rot_local, &mut obs);
        if t > 0.5 {
            for (_, e) in joint_errors(&s, &env.sim_state().pose, &target.joint_rot_local) {
                sum += e;
                n += 1;
                worst = worst.max(e);
            }
        }
    }
    (sum / n as f32, worst)
}

#[test]
fn held_character_tracks_walk_and_spinkick() {
    // Targets change every 1/30 s and PD servos lag (kd/kp = 0.1 s); the bound is on that lag.
    let (walk_mean, walk_max) = tracking_error("walk");
    let (kick_mean, kick_max) = tracking_error("spinkick");
    eprintln!(
        "tracking: walk mean {:.2}° max {:.1}°, spinkick mean {:.2}° max {:.1}°",
        walk_mean.to_degrees(),
        walk_max.to_degrees(),
        kick_mean.to_degrees(),
        kick_max.to_degrees()
    );
    assert!(walk_mean.to_degrees() < 6.5, "walk mean {:.2}°", walk_mean.to_degrees());
    assert!(
        kick_mean.to_degrees() < 20.0,
        "spinkick mean {:.2}°",
        kick_mean.to_degrees()
    );
}

/// Random full-range actions for `steps` control steps from walk at 0.3 s; returns the worst
/// persisting anchor separation and the worst per-step solver stretch before projection (mm).
fn flail(config: EnvConfig, steps: usize) -> (f32, f32) {
    let (s, walk) = load("walk");
    let mut env = env_for(&s, walk, config);
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(0.3, &mut obs);
    let mut action = vec![0.0_f32; env.action_len()];
    let mut state = 12345_u64;
    let (mut worst_mm, mut stretch_mm) = (0.0_f32, 0.0_f32);
    let space = env.action_space().clone();
    for _ in 0..steps {
        for (a, d) in action.iter_mut().zip(&space.dims) {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 40) as f32 / (1u64 << 24) as f32;
            *a = d.low + u * (d.high - d.low);
        }
        let r = env.step(&action, &mut obs).unwrap();
        assert_ne!(r.outcome, sim::StepOutcome::Diverged, "flailing blew the simulation up");
        // Parent-child anchor separation, from the bodies themselves.
        worst_mm = worst_mm.max(env.humanoid().max_joint_separation_m(env.world()) * 1000.0);
        stretch_mm = stretch_mm.max(env.solver_stretch_m() * 1000.0);
    }
    (worst_mm, stretch_mm)
}

#[test]
fn joint_separation_under_random_full_range_targets_stays_below_1_mm() {
    let config = EnvConfig {
        early_termination: false,
        ..held_config()
    };
    let (worst_mm, stretch_mm) = flail(config.clone(), 90);
    eprintln!("random targets: separation {worst_mm:.4} mm; solver stretch before projection {stretch_mm:.2} mm");
    assert!(worst_mm < 1.0, "joint separation {worst_mm:.3} mm");
    // Projection does real work here: without it the joints stretch by centimetres.
    let mut off = config;
    off.sim.joint_projection = false;
    let (unprojected_mm, _) = flail(off, 90);
    eprintln!("without projection: separation {unprojected_mm:.2} mm");
    assert!(unprojected_mm > 10.0, "{unprojected_mm} mm");
}

#[test]
fn passive_ragdoll_comes_to_rest_without_exploding() {
    let (mut s, walk) = load("walk");
    for j in &mut s.joints {
        j.gains.kp_nm_per_rad = 0.0;
        j.gains.kd_nm_s_per_rad = 0.0;
    }
    let mut env = env_for(&s, walk, held_config());
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(0.0, &mut obs);
    let targets = vec![Quat::IDENTITY; s.num_joints()];
    let (mut max_speed, mut max_spin) = (0.0_f32, 0.0_f32);
    for _ in 0..150 {
        let r = env.step_with_targets(&targets, &mut obs);
        assert_ne!(r.outcome, sim::StepOutcome::Diverged);
        let w = &env.sim_state().world;
        max_speed = w
            .body_linvel_world_m_per_s
            .iter()
            .map(|v| v.length())
            .fold(max_speed, f32::max);
        max_spin = w
            .joint_angvel_world_rad_per_s
            .iter()
            .map(|v| v.length())
            .fold(max_spin, f32::max);
    }
    let w = &env.sim_state().world;
    let final_speed = w
        .body_linvel_world_m_per_s
        .iter()
        .map(|v| v.length())
        .fold(0.0_f32, f32::max);
    let com_y = w.com_world_m.y;
    eprintln!(
        "ragdoll: fastest body {max_speed:.2} m/s, fastest spin {max_spin:.1} rad/s, final max body speed {final_speed:.3} m/s, COM height {com_y:.3} m"
    );
    // Nothing falls much faster than free fall from head height (√(2·9.8·1.7) ≈ 5.8 m/s); a blow-up
    // shows tens of m/s. Light hands whip round, but not at hundreds of rad/s.
    assert!(max_speed < 8.0, "ragdoll body reached {max_speed} m/s");
    assert!(max_spin < 50.0, "ragdoll body spun at {max_spin} rad/s");
    assert!(final_speed < 0.1, "ragdoll still moving at {final_speed} m/s after 5 s");
    assert!(com_y > 0.0 && com_y < 0.4, "COM at {com_y} m: lying on the ground");
}

/// The knee's hinge angle in the simulation (rad; negative is flexion, limits [−3.14, 0]).
fn knee_angle_rad(env: &ImitationEnv, knee: usize) -> f32 {
    kinematics::math::revolute_angle_rad(env.sim_state().pose.joint_rot_local[knee])
}

#[test]
fn a_knee_target_beyond_minus_pi_flexes_the_knee_and_its_wrapped_rotation_would_extend_it() {
    let (s, walk) = load("walk");
    let knee = s.joint_id("right_knee").expect("humanoid3d has a right knee").0;
    let rest = kinematics::Pose::identity(s.num_joints());
    let mut env = env_for(&s, walk.clone(), held_config());
    let mut obs = vec![0.0; env.observation_len()];
    let space = env.action_space().clone();
    let dim = space
        .dims
        .iter()
        .position(|d| d.joint == knee)
        .expect("the knee has an action dimension");
    // An action whose knee angle decodes to −4 rad (inside the action bounds, past the limit −π).
    let mut action = vec![0.0; space.len()];
    space.encode(&rest.joint_rot_local, &mut action);
    let d = &space.dims[dim];
    action[dim] = (-4.0 + d.offset) * d.scale;
    assert!(
        action[dim] > d.low && action[dim] < d.high,
        "−4 rad lies inside the action bounds"
    );
    let mut targets = vec![Quat::IDENTITY; s.num_joints()];
    space.decode(&action, &mut targets).unwrap();
    let decoded = kinematics::math::revolute_angle_rad(targets[knee]);
    assert!(
        (decoded + std::f32::consts::PI).abs() < 0.01,
        "decoded knee target {decoded} rad, expected −π"
    );

    // Through the action path: the straight knee flexes towards the −π limit.
    env.reset_at(0.0, &mut obs);
    env.hold_in_air(&rest, 2.0);
    for _ in 0..30 {
        env.step(&action, &mut obs).unwrap();
    }
    let flexed = knee_angle_rad(&env, knee);
    // Negative control: the same −4 rad handed over as a rotation wraps to +2.28 rad, which the
    // servo reads as "extend" (clamped to the 0 limit): the knee stays straight.
    let mut wrapped = targets.clone();
    wrapped[knee] = Quat::from_rotation_z(-4.0);
    env.reset_at(0.0, &mut obs);
    env.hold_in_air(&rest, 2.0);
    for _ in 0..30 {
        env.step_with_targets(&wrapped, &mut obs);
    }
    let straight = knee_angle_rad(&env, knee);
    eprintln!("knee after 1 s: clamped target {flexed:.3} rad, wrapped target {straight:.3} rad");
    assert!(
        flexed < -2.0,
        "a −4 rad knee target must flex the knee, got {flexed} rad"
    );
    assert!(
        straight > -0.3,
        "the wrapped rotation must not flex it (negative control), got {straight} rad"
    );
}

#[test]
fn a_hinge_without_limits_takes_any_target_without_a_panic() {
    // DeepMimic writes "no limit" as low > high (LimLow 1, LimHigh 0); a user's character file may.
    let (mut s, walk) = load("walk");
    let knee = s.joint_id("right_knee").unwrap().0;
    s.joints[knee].limits_rad[0] = kinematics::AxisLimit::NONE;
    let mut env = env_for(&s, walk, held_config());
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(0.0, &mut obs);
    let action = vec![0.3; env.action_len()];
    for _ in 0..5 {
        let r = env.step(&action, &mut obs).unwrap();
        assert!(r.reward.is_finite());
    }
    let mut targets = env.reference_state().pose.joint_rot_local.clone();
    targets[knee] = Quat::from_rotation_z(2.5);
    env.step_with_targets(&targets, &mut obs);
}
