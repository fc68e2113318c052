//! What prefilling the motion history at reset changes: the reward per step since reset, with and
//! without [`reward::MotionEncodingConfig::prefill_history`].
//!
//! `cargo run --release -p sim --example motion_prefill -- walk 64`
//!
//! Each of N episodes starts at phase `i / N` (reference-state initialisation) and is driven open
//! loop by the PD servos towards the reference's next pose, a stand-in for a policy that tracks the
//! clip imperfectly (the character drifts and, on hard clips, falls). Printed per step since reset:
//! the mean total reward with and without prefill, and how many episodes had the motion term.
//! Without prefill the term is absent for the first `T` seconds and the total is renormalised over
//! the other terms, so the reward of a state depends on how long ago the episode began, which the
//! policy does not observe.
use std::sync::Arc;

use kinematics::{Clip, ClipOptions, humanoid3d};
use sim::{EnvConfig, ImitationEnv};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "walk".into());
    let episodes: usize = args.next().map_or(64, |s| s.parse().expect("episodes: a number"));
    let steps = 20;
    let s = Arc::new(humanoid3d());
    let path = format!("{}/../../motions/humanoid3d_{name}.txt", env!("CARGO_MANIFEST_DIR"));
    let clip = Arc::new(Clip::load(path.as_ref(), &s, ClipOptions::default()).expect("a shipped clip"));
    // sums[prefill][step] = (total reward, motion term, episodes with the term, episodes alive)
    let mut sums = [[(0.0_f64, 0.0_f64, 0_usize, 0_usize); 20]; 2];
    for (k, prefill) in [false, true].into_iter().enumerate() {
        let mut config = EnvConfig::default();
        config.reward = config.reward.with_motion(true);
        config.reward.motion.prefill_history = prefill;
        let mut env = ImitationEnv::new(s.clone(), clip.clone(), config, 1, 0).expect("an environment");
        let mut obs = vec![0.0; env.observation_len()];
        let mut target = clip.frame_pose(0).clone();
        for e in 0..episodes {
            let t0 = e as f64 / episodes as f64 * clip.duration_s();
            env.reset_at(t0, &mut obs);
            for (i, slot) in sums[k].iter_mut().enumerate().take(steps) {
                clip.sample_pose(t0 + (i + 1) as f64 / 30.0, &s, &mut target);
                let r = env.step_with_targets(&target.joint_rot_local, &mut obs);
                slot.0 += f64::from(r.reward);
                slot.3 += 1;
                if let Some(m) = r.terms.motion {
                    slot.1 += f64::from(m);
                    slot.2 += 1;
                }
                if r.outcome.is_done() {
                    break;
                }
            }
        }
    }
    println!("{name}: {episodes} episodes from evenly spread phases, open-loop PD tracking of the reference");
    println!(
        "step  time_s  reward(no prefill)  reward(prefill)  motion term(prefill)  with term (no prefill / prefill)"
    );
    for (i, (&a, &b)) in sums[0].iter().zip(&sums[1]).enumerate().take(steps) {
        let mean = |x: f64, n: usize| if n > 0 { x / n as f64 } else { f64::NAN };
        println!(
            "{:4}  {:6.3}  {:18.4}  {:15.4}  {:20.4}  {:3} / {:3} of {}",
            i + 1,
            (i + 1) as f64 / 30.0,
            mean(a.0, a.3),
            mean(b.0, b.3),
            mean(b.1, b.2),
            a.2,
            b.2,
            b.3
        );
    }
}
