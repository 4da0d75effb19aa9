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

use super::error::Result;
use super::kernels::{self, Kernels};

/// One named parameter tensor inside a group.
#[derive(Debug, Clone)]
pub struct ParamSpec {
    pub name: String,
    pub shape: Vec<usize>,
    pub offset: usize,
    /// Inputs of the layer the parameter belongs to (PyTorch's init bound is 1/√fan_in).
    pub fan_in: usize,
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
    pub fn new(shapes: Vec<(String, Vec<usize>, usize)>, device: &Device) -> Result<Self> {
        let mut specs = Vec::with_capacity(shapes.len());
        let mut n = 0;
        for (name, shape, fan_in) in shapes {
            let s = ParamSpec {
                name,
                shape,
                offset: n,
                fan_in,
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
    /// biases, drawn from `rng` in spec order; Adam state cleared.
    pub fn init_uniform(&mut self, mode: Kernels, rng: &mut ChaCha8Rng) -> Result<()> {
        let mut host = vec![0f32; 3 * self.n];
        for s in &self.specs {
            let bound = 1.0 / (s.fan_in as f32).sqrt();
            for v in &mut host[s.offset..s.offset + s.len()] {
                *v = rng.random_range(-bound..bound);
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

/// The shape of a block MLP: shared input parts → hidden layers (ReLU) → linear output.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpShape {
    pub name: &'static str,
    pub blocks: usize,
    /// Widths and names of the input parts every block reads (e.g. obs, act).
    pub inputs: Vec<(&'static str, usize)>,
    pub hidden: Vec<usize>,
    pub out: usize,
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

    /// Parameter specs in a fixed order: per layer the weight(s), then the bias.
    pub fn param_shapes(&self) -> Vec<(String, Vec<usize>, usize)> {
        let k = self.blocks;
        let mut v = Vec::new();
        for l in 0..self.layers() {
            let o = self.width(l);
            if l == 0 {
                let fan_in = self.in_width();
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
                v.push((format!("{}.l{l}.weight", self.name), vec![k, o, i], i));
                v.push((format!("{}.l{l}.bias", self.name), vec![k, o], i));
            }
        }
        v
    }

    /// Index of layer `l`'s first weight and of its bias among the specs.
    fn index(&self, l: usize) -> (usize, usize) {
        let p = self.inputs.len();
        if l == 0 {
            (0, p)
        } else {
            (p + 1 + 2 * (l - 1), p + 2 + 2 * (l - 1))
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

    /// Forward pass: `inputs` are the shared parts `[rows, w_j]`; writes `acts`.
    pub fn forward(
        &self,
        mode: Kernels,
        params: &[Tensor],
        inputs: &[&Tensor],
        acts: &[Tensor],
    ) -> Result<()> {
        for l in 0..self.layers() {
            let (w0, b) = self.index(l);
            let relu = l + 1 < self.layers();
            if l == 0 {
                let parts: Vec<(&Tensor, &Tensor)> = inputs
                    .iter()
                    .enumerate()
                    .map(|(j, x)| (*x, &params[w0 + j]))
                    .collect();
                kernels::linear_fwd(mode, &acts[0], &parts, &params[b], relu)?;
            } else {
                kernels::linear_fwd(
                    mode,
                    &acts[l],
                    &[(&acts[l - 1], &params[w0])],
                    &params[b],
                    relu,
                )?;
            }
        }
        Ok(())
    }

    /// Backward pass from `g_out` (∂loss/∂output, `[K, rows, out]`) through the activations
    /// of the same rows. Writes parameter gradients into `grads` when given, and ∂loss/∂input
    /// part `j` into `input_grads[j]` when that entry is given. `g_hidden` are scratch
    /// tensors shaped like the hidden activations.
    #[allow(clippy::too_many_arguments)]
    pub fn backward(
        &self,
        mode: Kernels,
        params: &[Tensor],
        grads: Option<&[Tensor]>,
        inputs: &[&Tensor],
        acts: &[Tensor],
        g_out: &Tensor,
        g_hidden: &[Tensor],
        input_grads: &[Option<&Tensor>],
    ) -> Result<()> {
        let mut g = g_out;
        for l in (0..self.layers()).rev() {
            let (w0, b) = self.index(l);
            if let Some(grads) = grads {
                if l == 0 {
                    for (j, x) in inputs.iter().enumerate() {
                        kernels::linear_grad_w(mode, &grads[w0 + j], g, x)?;
                    }
                } else {
                    kernels::linear_grad_w(mode, &grads[w0], g, &acts[l - 1])?;
                }
                kernels::bias_grad(mode, &grads[b], g)?;
            }
            if l > 0 {
                let gx = &g_hidden[l - 1];
                kernels::linear_grad_x(mode, gx, g, &params[w0], Some(&acts[l - 1]))?;
                g = gx;
            } else {
                for (j, dst) in input_grads.iter().enumerate() {
                    if let Some(dst) = dst {
                        kernels::linear_grad_x(mode, dst, g, &params[w0 + j], None)?;
                    }
                }
            }
        }
        Ok(())
    }
}
