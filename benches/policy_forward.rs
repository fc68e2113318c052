//! Policy inference at rollout batch sizes: Burn (flex backend) against [`FrozenMlp`], the copy of
//! the same weights that rollouts and evaluations run (`ppo::inference`: the same gemm kernel Burn
//! calls, without tensors, on one thread). The actor is DeepMimic's size, 197 → 1024 → 512 → 36;
//! batch 16 is one control step of the default 16 environments, 8 one of an 8-episode test, 1024 one
//! of the learner's batches when it values a rollout (`ppo::learn`).
//!
//! `cargo bench --bench policy_forward`
use std::hint::black_box;

use burn::tensor::{Device, Tensor, TensorData};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mimic::ppo::inference::{FrozenMlp, Scratch};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let device = Device::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let actor = mimic::ppo::policy::actor(197, 36, &[1024, 512], 0.05, false, &device, &mut rng);
    let frozen = FrozenMlp::of(&actor.mean);
    let mut g = c.benchmark_group("policy_forward");
    for batch in [1_usize, 8, 16, 64, 1024] {
        let x: Vec<f32> = (0..batch * 197).map(|i| ((i % 13) as f32 - 6.0) * 0.1).collect();
        g.throughput(Throughput::Elements(batch as u64));
        g.bench_function(format!("burn_batch_{batch}"), |b| {
            b.iter(|| {
                let t = Tensor::<2>::from_data(TensorData::new(x.clone(), [batch, 197]), &device);
                black_box(actor.mean.forward(t).into_data())
            });
        });
        let mut scratch = Scratch::default();
        g.bench_function(format!("frozen_batch_{batch}"), |b| {
            b.iter(|| black_box(frozen.forward(black_box(&x), batch, &mut scratch)[0]));
        });
        // Both paths give the same bits.
        let t = Tensor::<2>::from_data(TensorData::new(x.clone(), [batch, 197]), &device);
        let burn_out = actor.mean.forward(t).into_data().as_slice::<f32>().unwrap().to_vec();
        let ours = frozen.forward(&x, batch, &mut scratch);
        assert!(
            burn_out.iter().zip(ours).all(|(a, b)| a.to_bits() == b.to_bits()),
            "FrozenMlp disagrees with Burn at batch {batch}"
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
