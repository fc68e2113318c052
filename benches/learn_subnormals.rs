//! Does the learner slow down late in a run because of subnormal floats, and does flushing them
//! (MXCSR flush-to-zero and denormals-are-zero) recover the time? Times the PPO update alone on one
//! fixed rollout, one thread, from the state of a late checkpoint and of a fresh trainer, with the
//! flush off and on in alternating order.
//!
//! `MIMIC_BENCH_RUN=<run dir> cargo bench --bench learn_subnormals` (a run trained for a while, e.g.
//! `ppo --clip walk --samples 3300000 --out runs/walk`; `MIMIC_BENCH_REPS` repeats, default 5).
#![allow(unsafe_code)]
use std::path::PathBuf;

use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::Tensor;
use mimic::ppo::run::{build_trainer, load_run};

struct Subnormals(usize, usize);
impl ModuleVisitor for Subnormals {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        for v in p.val().into_data().as_slice::<f32>().unwrap() {
            self.1 += 1;
            self.0 += usize::from(v.is_subnormal());
        }
    }
}

fn subnormal_words(bytes: &[u8]) -> (usize, usize) {
    let n = bytes
        .chunks_exact(4)
        .filter(|w| f32::from_le_bytes((*w).try_into().unwrap()).is_subnormal())
        .count();
    (n, bytes.len() / 4)
}

#[allow(deprecated)]
fn flush(bits: u32) {
    use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
    let set = move || {
        // SAFETY: writes only the FTZ (bit 15) and DAZ (bit 6) flags of this thread's MXCSR.
        unsafe {
            let c = _mm_getcsr();
            _mm_setcsr((c & !0x8040) | bits);
        }
    };
    set();
    rayon::broadcast(|_| set());
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    rayon::ThreadPoolBuilder::new().num_threads(1).build_global()?;
    let reps: usize = std::env::var("MIMIC_BENCH_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    let Some(run) = std::env::var_os("MIMIC_BENCH_RUN").map(PathBuf::from) else {
        anyhow::bail!("set MIMIC_BENCH_RUN to a run directory with a checkpoint (see the file's doc)");
    };
    let mut late = load_run(&run)?.trainer;
    let mut cfg = late.config.clone();
    cfg.test_every = 0;
    let rollout = late.collect_rollout()?;
    println!(
        "rollout of {} samples from {} (iteration {})",
        rollout.len(),
        run.display(),
        late.iteration
    );
    for name in ["late", "fresh"] {
        let make = || -> anyhow::Result<_> {
            Ok(if name == "late" {
                load_run(&run)?.trainer
            } else {
                build_trainer(&cfg)?.0
            })
        };
        let t = make()?;
        let mut p = Subnormals(0, 0);
        t.actor.visit(&mut p);
        t.critic.visit(&mut p);
        let (a, aw) = subnormal_words(&t.actor_opt.into_bytes().unwrap());
        let (c, cw) = subnormal_words(&t.critic_opt.into_bytes().unwrap());
        println!(
            "{name}: subnormal parameters {} of {}; Adam-state words subnormal: actor {a} of {aw}, critic {c} of {cw}",
            p.0, p.1
        );
        let modes = [("off", 0u32), ("ftz", 0x8000), ("ftz+daz", 0x8040)];
        let mut times = vec![Vec::new(); 3];
        let mut collect = vec![Vec::new(); 3];
        for rep in 0..reps {
            for k in 0..3 {
                let m = (k + rep) % 3;
                let mut t = make()?;
                flush(modes[m].1);
                t.learn_on(&rollout); // the first update after loading allocates
                let s = [t.learn_on(&rollout).learn_s, t.learn_on(&rollout).learn_s];
                times[m].push((s[0] + s[1]) / 2.0);
                let r = t.collect_rollout()?;
                collect[m].push(r.sim_s + r.inference_s);
                flush(0);
            }
        }
        for (m, (label, _)) in modes.iter().enumerate() {
            println!(
                "learn_subnormals/{name}/{label}: update of {} samples {:.3} s (median of {reps}; {:?}); collecting {:.3} s",
                rollout.len(),
                median(times[m].clone()),
                times[m]
                    .iter()
                    .map(|x| (x * 1000.0).round() / 1000.0)
                    .collect::<Vec<_>>(),
                median(collect[m].clone()),
            );
        }
    }
    Ok(())
}
