//! Parameter storage (one flat tensor per network, with Adam's moments beside it) and the
//! multi-layer perceptrons of SAC with hand-written backward passes.
//!
//! A network of `K` identical-shape blocks (the actor: 1; the twin critics: 2) keeps every
//! parameter as a view into one `[3, n]` tensor: row 0 the values, rows 1 and 2 Adam's first
//! and second moments. One fused Adam step then updates a whole network at once, Polyak
//! averaging is one pass over row 0, and a twin-critic layer is one batched product.

use candle_core::{DType, Device, Tensor};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::error::{Result, RlError};
use super::kernels::{self, Kernels};

/// How a parameter starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Init {
    /// PyTorch's `nn.Linear`: U(−1/√fan_in, 1/√fan_in), `fan_in` the layer's inputs.
    Uniform { fan_in: usize },
    /// Every entry this value (a LayerNorm's gain 1 and bias 0); draws nothing from the RNG.
    Const(f32),
}

/// One named parameter tensor inside a group.
#[derive(Debug, Clone)]
pub struct ParamSpec {
    pub name: String,
    pub shape: Vec<usize>,
    pub offset: usize,
    pub init: Init,
}

impl ParamSpec {
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }
}

/// Parameters plus Adam state of one network.
pub struct ParamGroup {
    pub specs: Vec<ParamSpec>,
    pub n: usize,
    /// `[3, n]`: values, first moments, second moments.
    pub state: Tensor,
    /// `[n]`: the gradient of the last backward pass.
    pub grad: Tensor,
    /// Adam's step count (bias correction).
    pub adam_t: u64,
    /// Views of row 0, one per spec.
    pub values: Vec<Tensor>,
    /// Views of `grad`, one per spec.
    pub grads: Vec<Tensor>,
}

fn views(flat: &Tensor, specs: &[ParamSpec]) -> Result<Vec<Tensor>> {
    specs
        .iter()
        .map(|s| {
            Ok(flat
                .narrow(0, s.offset, s.len())?
                .reshape(s.shape.as_slice())?)
        })
        .collect()
}

impl ParamGroup {
    pub fn new(shapes: Vec<(String, Vec<usize>, Init)>, device: &Device) -> Result<Self> {
        let mut specs = Vec::with_capacity(shapes.len());
        let mut n = 0;
        for (name, shape, init) in shapes {
            let s = ParamSpec {
                name,
                shape,
                offset: n,
                init,
            };
            n += s.len();
            specs.push(s);
        }
        let state = Tensor::zeros((3, n), DType::F32, device)?;
        let grad = Tensor::zeros(n, DType::F32, device)?;
        let values = views(&state.get(0)?, &specs)?;
        let grads = views(&grad, &specs)?;
        Ok(ParamGroup {
            specs,
            n,
            state,
            grad,
            adam_t: 0,
            values,
            grads,
        })
    }

    /// Row 0 (all values) as one `[n]` view.
    pub fn flat_values(&self) -> Result<Tensor> {
        Ok(self.state.get(0)?)
    }

    /// Views of another `[n]` tensor laid out like this group (the target critics).
    pub fn views_of(&self, flat: &Tensor) -> Result<Vec<Tensor>> {
        views(flat, &self.specs)
    }

    /// PyTorch's default `nn.Linear` initialisation, U(−1/√fan_in, 1/√fan_in) for weights and
    /// biases, drawn from `rng` in spec order (constants, e.g. LayerNorm gains, draw nothing);
    /// Adam state cleared.
    pub fn init_uniform(&mut self, mode: Kernels, rng: &mut ChaCha8Rng) -> Result<()> {
        let mut host = vec![0f32; 3 * self.n];
        for s in &self.specs {
            let dst = &mut host[s.offset..s.offset + s.len()];
            match s.init {
                Init::Uniform { fan_in } => {
                    let bound = 1.0 / (fan_in as f32).sqrt();
                    for v in dst {
                        *v = rng.random_range(-bound..bound);
                    }
                }
                Init::Const(c) => dst.fill(c),
            }
        }
        kernels::write_host(mode, &self.state, |d| d.copy_from_slice(&host))?;
        self.adam_t = 0;
        Ok(())
    }

    /// Forget Adam's moments and step count (a fresh optimiser).
    pub fn reset_moments(&mut self, mode: Kernels) -> Result<()> {
        let values = kernels::to_host(&self.flat_values()?)?;
        kernels::write_host(mode, &self.state, |d| {
            d.fill(0.0);
            d[..values.len()].copy_from_slice(&values);
        })?;
        self.adam_t = 0;
        Ok(())
    }

    pub fn adam_step(&mut self, mode: Kernels, lr: f64) -> Result<()> {
        self.adam_t += 1;
        kernels::adam(
            mode,
            &self.state,
            &self.grad,
            kernels::AdamStep {
                lr,
                beta1: 0.9,
                beta2: 0.999,
                eps: 1e-8,
                t: self.adam_t,
            },
        )
    }
}

/// The shape of a block MLP: shared input parts → hidden layers (ReLU, optionally after a
/// LayerNorm) → linear output.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpShape {
    pub name: &'static str,
    pub blocks: usize,
    /// Widths and names of the input parts every block reads (e.g. obs, act).
    pub inputs: Vec<(&'static str, usize)>,
    pub hidden: Vec<usize>,
    pub out: usize,
    /// Every hidden layer is Linear → LayerNorm (learned gain and bias, over the layer's
    /// width) → ReLU (RLPD's critics); the output layer stays linear.
    pub layer_norm: bool,
}

/// Where one layer's parameters sit among a network's specs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct LayerIndex {
    /// The first weight (one per input part in layer 0).
    w0: usize,
    bias: usize,
    /// The LayerNorm gain; its bias follows it.
    ln: Option<usize>,
}

impl MlpShape {
    pub fn layers(&self) -> usize {
        self.hidden.len() + 1
    }

    /// Output width of layer `l`.
    pub fn width(&self, l: usize) -> usize {
        if l < self.hidden.len() {
            self.hidden[l]
        } else {
            self.out
        }
    }

    fn in_width(&self) -> usize {
        self.inputs.iter().map(|(_, w)| w).sum()
    }

    /// Whether layer `l` has a LayerNorm (hidden layers of a normalised network).
    fn normalised(&self, l: usize) -> bool {
        self.layer_norm && l + 1 < self.layers()
    }

    fn weights_in(&self, l: usize) -> usize {
        if l == 0 {
            self.inputs.len()
        } else {
            1
        }
    }

    /// Parameter specs in a fixed order: per layer the weight(s), the bias, then (with
    /// LayerNorm) its gain and bias.
    pub fn param_shapes(&self) -> Vec<(String, Vec<usize>, Init)> {
        let k = self.blocks;
        let mut v = Vec::new();
        for l in 0..self.layers() {
            let o = self.width(l);
            if l == 0 {
                let fan_in = Init::Uniform {
                    fan_in: self.in_width(),
                };
                for (part, w) in &self.inputs {
                    let name = if self.inputs.len() == 1 {
                        format!("{}.l0.weight", self.name)
                    } else {
                        format!("{}.l0.weight_{part}", self.name)
                    };
                    v.push((name, vec![k, o, *w], fan_in));
                }
                v.push((format!("{}.l0.bias", self.name), vec![k, o], fan_in));
            } else {
                let i = self.width(l - 1);
                let fan_in = Init::Uniform { fan_in: i };
                v.push((format!("{}.l{l}.weight", self.name), vec![k, o, i], fan_in));
                v.push((format!("{}.l{l}.bias", self.name), vec![k, o], fan_in));
            }
            if self.normalised(l) {
                let (name, ko) = (self.name, vec![k, o]);
                v.push((
                    format!("{name}.l{l}.ln.weight"),
                    ko.clone(),
                    Init::Const(1.0),
                ));
                v.push((format!("{name}.l{l}.ln.bias"), ko, Init::Const(0.0)));
            }
        }
        v
    }

    /// Indices of layer `l`'s parameters among the specs.
    fn index(&self, l: usize) -> LayerIndex {
        let per_layer = |j: usize| self.weights_in(j) + 1 + 2 * usize::from(self.normalised(j));
        let w0: usize = (0..l).map(per_layer).sum();
        let bias = w0 + self.weights_in(l);
        LayerIndex {
            w0,
            bias,
            ln: self.normalised(l).then_some(bias + 1),
        }
    }

    /// Activations (one per layer, `[K, rows, width]`) for `rows` rows.
    pub fn activations(&self, rows: usize, device: &Device) -> Result<Vec<Tensor>> {
        (0..self.layers())
            .map(|l| {
                Ok(Tensor::zeros(
                    (self.blocks, rows, self.width(l)),
                    DType::F32,
                    device,
                )?)
            })
            .collect()
    }

    /// With LayerNorm: the hidden layers' pre-normalisation values (`[K, rows, width]`, one
    /// per hidden layer) that the backward pass needs; none without.
    pub fn pre_activations(&self, rows: usize, device: &Device) -> Result<Vec<Tensor>> {
        if !self.layer_norm {
            return Ok(Vec::new());
        }
        (0..self.hidden.len())
            .map(|l| {
                Ok(Tensor::zeros(
                    (self.blocks, rows, self.width(l)),
                    DType::F32,
                    device,
                )?)
            })
            .collect()
    }

    fn check_pre(&self, pre: &[Tensor]) -> Result<()> {
        if self.layer_norm && pre.len() < self.hidden.len() {
            return Err(RlError::Backend(format!(
                "{}: {} pre-activation tensors for {} normalised layers",
                self.name,
                pre.len(),
                self.hidden.len()
            )));
        }
        Ok(())
    }

    /// Forward pass: `inputs` are the shared parts `[rows, w_j]`; writes `acts` (and, with
    /// LayerNorm, `pre`, from [`MlpShape::pre_activations`]).
    pub fn forward(
        &self,
        mode: Kernels,
        params: &[Tensor],
        inputs: &[&Tensor],
        acts: &[Tensor],
        pre: &[Tensor],
    ) -> Result<()> {
        self.check_pre(pre)?;
        for l in 0..self.layers() {
            let ix = self.index(l);
            let relu = l + 1 < self.layers();
            // With LayerNorm the linear part goes to `pre`, the normalised ReLU to `acts`.
            let dst = if ix.ln.is_some() { &pre[l] } else { &acts[l] };
            if l == 0 {
                let parts: Vec<(&Tensor, &Tensor)> = inputs
                    .iter()
                    .enumerate()
                    .map(|(j, x)| (*x, &params[ix.w0 + j]))
                    .collect();
                kernels::linear_fwd(mode, dst, &parts, &params[ix.bias], relu && ix.ln.is_none())?;
            } else {
                kernels::linear_fwd(
                    mode,
                    dst,
                    &[(&acts[l - 1], &params[ix.w0])],
                    &params[ix.bias],
                    relu && ix.ln.is_none(),
                )?;
            }
            if let Some(g) = ix.ln {
                kernels::layer_norm_relu_fwd(mode, &acts[l], &pre[l], &params[g], &params[g + 1])?;
            }
        }
        Ok(())
    }

    /// Backward pass from `g_out` (∂loss/∂output, `[K, rows, out]`) through the activations
    /// (and pre-activations) of the same rows. Writes parameter gradients into `grads` when
    /// given, and ∂loss/∂input part `j` into `input_grads[j]` when that entry is given.
    /// `g_hidden` are scratch tensors shaped like the hidden activations.
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &self,
        mode: Kernels,
        params: &[Tensor],
        grads: Option<&[Tensor]>,
        inputs: &[&Tensor],
        acts: &[Tensor],
        pre: &[Tensor],
        g_out: &Tensor,
        g_hidden: &[Tensor],
        input_grads: &[Option<&Tensor>],
    ) -> Result<()> {
        self.check_pre(pre)?;
        let mut g = g_out;
        for l in (0..self.layers()).rev() {
            let ix = self.index(l);
            if let Some(gi) = ix.ln {
                // `g` holds ∂loss/∂(LayerNorm output): the ReLU mask was applied when it was
                // computed from layer l + 1. Turn it into ∂loss/∂(linear output), in place.
                if let Some(grads) = grads {
                    kernels::layer_norm_gain_grad(mode, &grads[gi], g, &pre[l])?;
                    kernels::bias_grad(mode, &grads[gi + 1], g)?;
                }
                kernels::layer_norm_bwd(mode, g, &pre[l], &params[gi])?;
            }
            if let Some(grads) = grads {
                if l == 0 {
                    for (j, x) in inputs.iter().enumerate() {
                        kernels::linear_grad_w(mode, &grads[ix.w0 + j], g, x)?;
                    }
                } else {
                    kernels::linear_grad_w(mode, &grads[ix.w0], g, &acts[l - 1])?;
                }
                kernels::bias_grad(mode, &grads[ix.bias], g)?;
            }
            if l > 0 {
                let gx = &g_hidden[l - 1];
                kernels::linear_grad_x(mode, gx, g, &params[ix.w0], Some(&acts[l - 1]))?;
                g = gx;
            } else {
                for (j, dst) in input_grads.iter().enumerate() {
                    if let Some(dst) = dst {
                        kernels::linear_grad_x(mode, dst, g, &params[ix.w0 + j], None)?;
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn critic(layer_norm: bool) -> MlpShape {
        MlpShape {
            name: "critic",
            blocks: 2,
            inputs: vec![("obs", 3), ("act", 2)],
            hidden: vec![5, 4],
            out: 1,
            layer_norm,
        }
    }

    #[test]
    fn layer_indices_follow_the_spec_order() {
        for ln in [false, true] {
            let shape = critic(ln);
            let names: Vec<String> = shape.param_shapes().into_iter().map(|s| s.0).collect();
            for l in 0..shape.layers() {
                let ix = shape.index(l);
                let w = if l == 0 { "weight_obs" } else { "weight" };
                assert_eq!(names[ix.w0], format!("critic.l{l}.{w}"));
                assert_eq!(names[ix.bias], format!("critic.l{l}.bias"));
                if let Some(g) = ix.ln {
                    assert_eq!(names[g], format!("critic.l{l}.ln.weight"));
                    assert_eq!(names[g + 1], format!("critic.l{l}.ln.bias"));
                }
                assert_eq!(ix.ln.is_some(), ln && l < 2);
            }
            assert_eq!(names.len(), if ln { 11 } else { 7 });
        }
    }
}
