//! Policy inference for rollout-sized batches: Burn (flex backend) against a plain f32 forward over
//! the same weights (row-major loops the compiler vectorises). The actor is DeepMimic's size,
//! 197 → 1024 → 512 → 36.
//!
//! `cargo bench --bench policy_forward`
use std::hint::black_box;

use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::{Device, Tensor, TensorData};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Weights and biases of each linear layer, in order: `[d_in, d_out]` row-major and `[d_out]`.
struct Collect(Vec<(Vec<f32>, Vec<usize>)>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        let t = p.val();
        let dims = t.dims().to_vec();
        self.0.push((t.into_data().as_slice::<f32>().unwrap().to_vec(), dims));
    }
}

/// A plain MLP forward: `relu(x·W + b)` per hidden layer, linear head; `scratch` buffers are reused.
fn plain_forward(
    layers: &[(Vec<f32>, Vec<f32>, usize, usize)],
    x: &[f32],
    batch: usize,
    out: &mut Vec<f32>,
    scratch: &mut [Vec<f32>; 2],
) {
    let (a, b) = scratch.split_at_mut(1);
    let (mut src, mut dst) = (&mut a[0], &mut b[0]);
    src.clear();
    src.extend_from_slice(x);
    for (li, (w, bias, d_in, d_out)) in layers.iter().enumerate() {
        dst.clear();
        dst.resize(batch * d_out, 0.0);
        for r in 0..batch {
            let row = &mut dst[r * d_out..(r + 1) * d_out];
            row.copy_from_slice(bias);
            for (k, &xv) in src[r * d_in..(r + 1) * d_in].iter().enumerate() {
                for (o, &wv) in row.iter_mut().zip(&w[k * d_out..(k + 1) * d_out]) {
                    *o += xv * wv;
                }
            }
            if li + 1 < layers.len() {
                row.iter_mut().for_each(|v| *v = v.max(0.0));
            }
        }
        std::mem::swap(&mut src, &mut dst);
    }
    out.clear();
    out.extend_from_slice(src);
}

fn bench(c: &mut Criterion) {
    let device = Device::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let actor = mimic::ppo::policy::actor(197, 36, &[1024, 512], 0.05, false, &device, &mut rng);
    let mut params = Collect(Vec::new());
    actor.mean.visit(&mut params);
    // Visiting order: layer weight, layer bias, …, head weight, head bias.
    let layers: Vec<(Vec<f32>, Vec<f32>, usize, usize)> = params
        .0
        .chunks(2)
        .map(|wb| (wb[0].0.clone(), wb[1].0.clone(), wb[0].1[0], wb[0].1[1]))
        .collect();
    let mut g = c.benchmark_group("policy_forward");
    for batch in [1_usize, 16, 64] {
        let x: Vec<f32> = (0..batch * 197).map(|i| ((i % 13) as f32 - 6.0) * 0.1).collect();
        g.throughput(Throughput::Elements(batch as u64));
        g.bench_function(format!("burn_batch_{batch}"), |b| {
            b.iter(|| {
                let t = Tensor::<2>::from_data(TensorData::new(x.clone(), [batch, 197]), &device);
                black_box(actor.mean.forward(t).into_data())
            });
        });
        let mut out = Vec::new();
        let mut scratch = [Vec::new(), Vec::new()];
        g.bench_function(format!("plain_f32_batch_{batch}"), |b| {
            b.iter(|| {
                plain_forward(&layers, black_box(&x), batch, &mut out, &mut scratch);
                black_box(out[0])
            });
        });
        // Same numbers from both paths.
        let t = Tensor::<2>::from_data(TensorData::new(x.clone(), [batch, 197]), &device);
        let burn_out = actor.mean.forward(t).into_data().as_slice::<f32>().unwrap().to_vec();
        plain_forward(&layers, &x, batch, &mut out, &mut scratch);
        let diff = burn_out
            .iter()
            .zip(&out)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0_f32, f32::max);
        assert!(diff < 1e-4, "plain forward disagrees with Burn by {diff}");
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
