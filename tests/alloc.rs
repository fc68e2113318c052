//! Invariant: the hot paths allocate nothing per step: clip sampling, FK, the reward with its motion
//! history, and the batched evaluation. A counting global allocator (per thread, so parallel tests do
//! not disturb each other) checks it.
#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition; it only forwards to System.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use kinematics::CharacterState;
use reward::{ImitationReward, RewardBatch, RewardConfig};

use crate::util::load;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static LIVE_BYTES: Cell<i64> = const { Cell::new(0) };
    static PEAK_BYTES: Cell<i64> = const { Cell::new(0) };
}

fn track(delta: i64) {
    let live = LIVE_BYTES.with(|l| {
        l.set(l.get() + delta);
        l.get()
    });
    PEAK_BYTES.with(|p| p.set(p.get().max(live)));
}

// SAFETY: every call forwards to the system allocator unchanged; the counter is a plain thread-local
// `Cell` with const initialisation, which never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        track(layout.size() as i64);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        track(-(layout.size() as i64));
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        track(new_size as i64 - layout.size() as i64);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` and returns its result with the most bytes it held live at once on this thread (beyond
/// what was live when it started).
pub fn peak_live_bytes_during<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let start = LIVE_BYTES.with(Cell::get);
    PEAK_BYTES.with(|p| p.set(start));
    let r = f();
    let peak = PEAK_BYTES.with(Cell::get);
    (r, (peak - start).max(0) as u64)
}

fn allocations_during(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn reward_step_fk_and_sampling_allocate_nothing() {
    // The counter itself works.
    assert_eq!(allocations_during(|| drop(std::hint::black_box(vec![1_u8; 8]))), 1);
    let (s, walk) = load("walk");
    let (_, spinkick) = load("spinkick");
    let reward = ImitationReward::new(&s, RewardConfig::default().with_motion(true)).unwrap();
    let mut history = reward.motion_history(1.0 / 30.0);
    let (mut sim, mut reference) = (CharacterState::new(&s), CharacterState::new(&s));
    let mut total = 0.0;
    let n = allocations_during(|| {
        for i in 0..100 {
            let t = f64::from(i) / 30.0;
            sim.set_from_clip(&walk, t, &s);
            reference.set_from_clip(&spinkick, t, &s);
            total += reward.step(&mut history, t, &sim, &reference).unwrap().total;
        }
    });
    assert_eq!(n, 0, "allocations in 100 reward steps");
    assert!(total > 0.0);

    let mut batch = RewardBatch::new(&s, &reward, 16, 1.0 / 30.0);
    let mut times = vec![0.0; 16];
    let n = allocations_during(|| {
        for _ in 0..20 {
            times.iter_mut().for_each(|t| *t += 1.0 / 30.0);
            batch.evaluate(&reward, &times).unwrap();
        }
    });
    assert_eq!(n, 0, "allocations in 20 batched evaluations");
}

#[test]
fn environment_step_work_outside_rapier_allocates_nothing() {
    // Rapier's own step allocates a few times per physics step (islands, contact manifolds; about 7,
    // docs/sim.md); everything mimic does around it must not.
    let (s, walk) = load("walk");
    let clip = std::sync::Arc::new(walk);
    let mut env = sim::ImitationEnv::new(
        std::sync::Arc::new(s.clone()),
        clip.clone(),
        sim::EnvConfig::default(),
        1,
        0,
    )
    .unwrap();
    let mut obs = vec![0.0; env.observation_len()];
    env.reset_at(0.0, &mut obs);
    let mut target = clip.frame_pose(0).clone();
    for _ in 0..10 {
        clip.sample_pose(env.reference_time_s() + 1.0 / 30.0, &s, &mut target);
        env.step_with_targets(&target.joint_rot_local, &mut obs);
    }
    let reward = ImitationReward::new(&s, RewardConfig::default().with_motion(true)).unwrap();
    let mut history = reward.motion_history(1.0 / 30.0);
    let space = env.action_space().clone();
    let action = vec![0.1_f32; space.len()];
    let mut targets = target.joint_rot_local.clone();
    let mut state = CharacterState::new(&s);
    let reference = CharacterState::new(&s);
    let mut contacts = Vec::with_capacity(64);
    let mut t = 0.0;
    let mut counts = [0_u64; 8];
    for _ in 0..20 {
        counts[0] += allocations_during(|| space.decode(&action, &mut targets).unwrap());
        let (world, humanoid) = env.world_mut();
        // Rapier's step (not counted) also clears its list of joints modified since the last step.
        world.step();
        counts[1] += allocations_during(|| sim::pd_servo::set_targets(world, humanoid, &s, &targets));
        counts[2] += allocations_during(|| humanoid.read(world, &mut state.pose, &mut state.velocity));
        counts[3] += allocations_during(|| humanoid.ground_contacts(world, 0.001, &mut contacts));
        counts[4] += allocations_during(|| {
            std::hint::black_box(humanoid.max_body_speed(world));
        });
        counts[5] += allocations_during(|| state.update_world());
        counts[6] += allocations_during(|| sim::write_observation(&state.world, 0.5, &mut obs));
        t += 1.0 / 30.0;
        counts[7] += allocations_during(|| {
            std::hint::black_box(reward.step(&mut history, t, &state, &reference).unwrap());
        });
    }
    let n: u64 = counts.iter().sum();
    eprintln!("allocations by stage over 20 steps: {counts:?}");
    assert_eq!(n, 0, "allocations in 20 steps of mimic's per-step work");
}
