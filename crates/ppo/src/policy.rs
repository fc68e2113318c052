//! Actor and critic MLPs (module + config pairs) and the Gaussian policy head.
//!
//! Both networks: `Linear → ReLU` per hidden layer, then a linear head. DeepMimic's sizes are
//! 1024-512. The actor's head is initialised uniformly in ±0.01 with zero bias (DeepMimic's
//! `ActorInitOutputScale`), so a new policy outputs mean actions near 0 (which decode to identity
//! spherical targets and mid-range knees and elbows). The critic outputs a normalised value
//! `v_n`; the value is `value_offset + value_scale · v_n` (DeepMimic: 10 + 10·v_n for rewards in
//! [0, 1] and γ = 0.95).

use burn::module::{Module, Param};
use burn::nn::{Initializer, Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

/// An MLP: hidden layers with ReLU, then a linear output.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
    head: Linear,
}

/// Sizes of an [`Mlp`].
#[derive(Clone, Debug)]
pub struct MlpConfig {
    /// Input width (`d_obs`).
    pub d_input: usize,
    /// Hidden widths.
    pub hidden: Vec<usize>,
    /// Output width.
    pub d_output: usize,
    /// Uniform half-range of the output layer's initial weights; `None` keeps Burn's default.
    pub head_init_scale: Option<f64>,
}

impl MlpConfig {
    /// Builds the network on `device`.
    #[must_use]
    pub fn init(&self, device: &Device) -> Mlp {
        let mut layers = Vec::new();
        let mut d = self.d_input;
        for &h in &self.hidden {
            layers.push(
                LinearConfig::new(d, h)
                    .with_initializer(Initializer::XavierUniform { gain: 1.0 })
                    .init(device),
            );
            d = h;
        }
        let mut head = LinearConfig::new(d, self.d_output);
        if let Some(s) = self.head_init_scale {
            head = head.with_initializer(Initializer::Uniform { min: -s, max: s });
        }
        let mut head = head.init(device);
        if self.head_init_scale.is_some()
            && let Some(b) = head.bias.take()
        {
            head.bias = Some(Param::from_tensor(b.val().zeros_like()));
        }
        Mlp { layers, head }
    }
}

impl Mlp {
    /// # Shapes
    /// - input: `[batch, d_input]`
    /// - output: `[batch, d_output]`
    #[must_use]
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let mut h = x;
        for l in &self.layers {
            h = relu(l.forward(h));
        }
        self.head.forward(h)
    }
}

/// The policy: mean network plus log standard deviation (normalised action units).
#[derive(Module, Debug)]
pub struct Actor {
    /// Mean network `[batch, d_obs] → [batch, d_act]`.
    pub mean: Mlp,
    /// Log standard deviation per action dimension, `[d_act]`.
    pub log_std: Param<Tensor<1>>,
}

/// The value function.
#[derive(Module, Debug)]
pub struct Critic {
    /// Normalised value network `[batch, d_obs] → [batch, 1]`.
    pub net: Mlp,
}

/// Builds an actor with `log_std = ln(action_std)`; frozen unless `learn_log_std`.
#[must_use]
pub fn actor(
    d_obs: usize,
    d_act: usize,
    hidden: &[usize],
    action_std: f32,
    learn_log_std: bool,
    device: &Device,
) -> Actor {
    let mean = MlpConfig {
        d_input: d_obs,
        hidden: hidden.to_vec(),
        d_output: d_act,
        head_init_scale: Some(0.01),
    }
    .init(device);
    let log_std = Tensor::<1>::full([d_act], action_std.ln(), device);
    let log_std = if learn_log_std {
        Param::from_tensor(log_std)
    } else {
        Param::from_tensor(log_std).set_require_grad(false)
    };
    Actor { mean, log_std }
}

/// Builds a critic.
#[must_use]
pub fn critic(d_obs: usize, hidden: &[usize], device: &Device) -> Critic {
    Critic {
        net: MlpConfig {
            d_input: d_obs,
            hidden: hidden.to_vec(),
            d_output: 1,
            head_init_scale: None,
        }
        .init(device),
    }
}

impl Critic {
    /// # Shapes
    /// - obs: `[batch, d_obs]` → `[batch]` normalised values.
    #[must_use]
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<1> {
        self.net.forward(obs).squeeze_dim::<1>(1)
    }
}

/// Diagonal Gaussian log-density of `actions` under mean `mu` and log-std `log_std`.
///
/// # Shapes
/// - mu, actions: `[batch, d_act]`; log_std: `[d_act]` → `[batch]`.
#[must_use]
pub fn log_prob(mu: Tensor<2>, log_std: Tensor<1>, actions: Tensor<2>) -> Tensor<1> {
    let k = mu.dims()[1] as f32;
    let ls = log_std.unsqueeze_dim::<2>(0);
    let z = (actions - mu) / ls.clone().exp();
    (z.square().sum_dim(1).squeeze_dim::<1>(1) * -0.5)
        - ls.sum()
        - 0.5 * k * (2.0 * std::f32::consts::PI).ln()
}
