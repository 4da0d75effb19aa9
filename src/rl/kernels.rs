//! The tensor operations of one SAC update, each writing into a preallocated tensor.
//!
//! Every operation has two implementations with the same meaning:
//! - *composite*: ordinary candle ops, then one `slice_set` into the destination. It runs on
//!   any candle device (CUDA included) and is the reference the fused path is tested against.
//! - *fused* (CPU only): one pass over the data written in place through candle's
//!   `InplaceOp1`, with the matrix products done by the `gemm` crate directly (the same crate
//!   candle's own CPU matmul uses) so that bias, accumulation and transposes cost no extra
//!   pass, copy or allocation.
//!
//! Shapes: a network with `K` blocks (1 for the actor, 2 for the twin critics) keeps weights
//! `[K, out, in]`, biases `[K, out]` and activations `[K, rows, width]`. An input that all
//! blocks share (the critic's observation and action) is `[rows, width]`.

use candle_core::{DType, Layout, Tensor};

use super::error::Result;

/// Which implementation the operations use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernels {
    /// Fused CPU kernels where the tensors live on the CPU, composite ops elsewhere.
    Fused,
    /// Plain candle ops everywhere (the reference; slower on CPU).
    Composite,
}

impl Kernels {
    fn fused_on(self, t: &Tensor) -> bool {
        self == Kernels::Fused && t.device().is_cpu() && t.dtype() == DType::F32
    }
}

/// Copy `value` (same shape) into the contiguous destination `dst`.
fn assign(dst: &Tensor, value: &Tensor) -> Result<()> {
    let value = value.contiguous()?;
    if value.dims() != dst.dims() {
        return Err(candle_core::Error::Msg(format!(
            "kernel result shape {:?} does not fit destination {:?}",
            value.dims(),
            dst.dims()
        ))
        .into());
    }
    dst.slice_set(&value, 0, 0)?;
    Ok(())
}

/// Blocks of an input: `[rows, w]` shared by `k` blocks, or already `[k, rows, w]`.
fn per_block(x: &Tensor, k: usize) -> Result<Tensor> {
    Ok(if x.rank() == 2 {
        let (r, w) = x.dims2()?;
        x.unsqueeze(0)?.broadcast_as((k, r, w))?.contiguous()?
    } else {
        x.contiguous()?
    })
}

// ---------------------------------------------------------------------------------------
// The fused CPU path: read-locked sources, one write-locked destination.

pub(crate) mod cpu {
    use super::*;
    use candle_core::{CpuStorage, InplaceOp1, Storage};

    /// A strided view of f32 data: the whole storage plus the layout that reads it.
    #[derive(Clone, Copy)]
    pub struct View<'a> {
        pub data: &'a [f32],
        pub layout: &'a Layout,
    }

    impl View<'_> {
        pub fn dims(&self) -> &[usize] {
            self.layout.dims()
        }
        pub fn stride(&self) -> &[usize] {
            self.layout.stride()
        }
        pub fn offset(&self) -> usize {
            self.layout.start_offset()
        }
        /// The data as one contiguous slice (the caller checked contiguity).
        pub fn contiguous(&self) -> &[f32] {
            let n = self.layout.shape().elem_count();
            &self.data[self.offset()..self.offset() + n]
        }
    }

    struct Op<'a, F: Fn(&mut [f32], &Layout, &[View<'_>]) -> Result<()>> {
        name: &'static str,
        srcs: Vec<View<'a>>,
        f: F,
    }

    impl<F: Fn(&mut [f32], &Layout, &[View<'_>]) -> Result<()>> InplaceOp1 for Op<'_, F> {
        fn name(&self) -> &'static str {
            self.name
        }
        fn cpu_fwd(&self, storage: &mut CpuStorage, layout: &Layout) -> candle_core::Result<()> {
            match storage {
                CpuStorage::F32(dst) => (self.f)(dst, layout, &self.srcs)
                    .map_err(|e| candle_core::Error::Msg(e.to_string())),
                _ => candle_core::bail!("{}: f32 destination expected", self.name),
            }
        }
    }

    fn data_ptr(t: &Tensor) -> Option<*const f32> {
        let (s, _) = t.storage_and_layout();
        match &*s {
            Storage::Cpu(CpuStorage::F32(v)) => Some(v.as_ptr()),
            _ => None,
        }
    }

    /// Run `f(dst_storage, dst_layout, sources)` with every source read-locked and the
    /// destination write-locked. Sources must not share the destination's storage.
    pub fn run<F>(name: &'static str, dst: &Tensor, srcs: &[&Tensor], f: F) -> Result<()>
    where
        F: Fn(&mut [f32], &Layout, &[View<'_>]) -> Result<()>,
    {
        let dst_ptr = data_ptr(dst);
        let guards: Vec<_> = srcs.iter().map(|t| t.storage_and_layout()).collect();
        let mut views = Vec::with_capacity(srcs.len());
        for (g, l) in &guards {
            match &**g {
                Storage::Cpu(CpuStorage::F32(v)) => {
                    if Some(v.as_ptr()) == dst_ptr {
                        return Err(candle_core::Error::Msg(format!(
                            "{name}: a source shares the destination's storage"
                        ))
                        .into());
                    }
                    views.push(View {
                        data: v.as_slice(),
                        layout: l,
                    });
                }
                _ => {
                    return Err(
                        candle_core::Error::Msg(format!("{name}: f32 CPU source expected")).into(),
                    )
                }
            }
        }
        dst.inplace_op1(&Op {
            name,
            srcs: views,
            f,
        })?;
        Ok(())
    }

    /// `dst = alpha·dst + lhs·rhs` for row-major strided matrices (`read_dst` = alpha used).
    /// Each operand is (pointer at its first element, row stride, column stride).
    #[allow(clippy::too_many_arguments)]
    pub fn gemm(
        m: usize,
        n: usize,
        k: usize,
        dst: &mut [f32],
        dst_off: usize,
        dst_rs: usize,
        dst_cs: usize,
        accumulate: bool,
        lhs: &[f32],
        lhs_off: usize,
        lhs_rs: usize,
        lhs_cs: usize,
        rhs: &[f32],
        rhs_off: usize,
        rhs_rs: usize,
        rhs_cs: usize,
    ) -> Result<()> {
        if m == 0 || n == 0 {
            return Ok(());
        }
        // Bounds: the last element each operand touches must lie inside its slice.
        let last = |off: usize, r: usize, c: usize, rs: usize, cs: usize| {
            off + (r.max(1) - 1) * rs + (c.max(1) - 1) * cs
        };
        let fits = last(dst_off, m, n, dst_rs, dst_cs) < dst.len()
            && (k == 0
                || (last(lhs_off, m, k, lhs_rs, lhs_cs) < lhs.len()
                    && last(rhs_off, k, n, rhs_rs, rhs_cs) < rhs.len()));
        if !fits {
            return Err(candle_core::Error::Msg(format!(
                "gemm {m}x{n}x{k}: an operand does not fit its storage"
            ))
            .into());
        }
        // SAFETY: every index the product touches was bounds-checked above; the
        // destination is a unique borrow distinct from the two shared source borrows.
        unsafe {
            gemm::gemm(
                m,
                n,
                k,
                dst.as_mut_ptr().add(dst_off),
                dst_cs as isize,
                dst_rs as isize,
                accumulate,
                lhs.as_ptr().add(lhs_off),
                lhs_cs as isize,
                lhs_rs as isize,
                rhs.as_ptr().add(rhs_off),
                rhs_cs as isize,
                rhs_rs as isize,
                1.0,
                1.0,
                false,
                false,
                false,
                gemm::Parallelism::None,
            )
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// The operations.

/// Fill the contiguous `dst` from the host: `fill` writes every element.
pub fn write_host(mode: Kernels, dst: &Tensor, mut fill: impl FnMut(&mut [f32])) -> Result<()> {
    if mode.fused_on(dst) && dst.is_contiguous() {
        let fill = std::cell::RefCell::new(fill);
        return cpu::run("write_host", dst, &[], |d, l, _| {
            let n = l.shape().elem_count();
            (fill.borrow_mut())(&mut d[l.start_offset()..l.start_offset() + n]);
            Ok(())
        });
    }
    let mut host = vec![0f32; dst.elem_count()];
    fill(&mut host);
    let t = Tensor::from_vec(host, dst.shape(), dst.device())?;
    assign(dst, &t)
}

/// `out[k] = act(Σ_j x_j[k] · w_j[k]ᵀ + b[k])` with `act` = ReLU when `relu`.
pub fn linear_fwd(
    mode: Kernels,
    out: &Tensor,
    inputs: &[(&Tensor, &Tensor)],
    b: &Tensor,
    relu: bool,
) -> Result<()> {
    let (kb, rows, o) = out.dims3()?;
    if mode.fused_on(out) && out.is_contiguous() {
        let mut srcs: Vec<&Tensor> = vec![b];
        for (x, w) in inputs {
            srcs.push(x);
            srcs.push(w);
        }
        return cpu::run("linear_fwd", out, &srcs, |d, l, s| {
            let base = l.start_offset();
            let bias = s[0];
            for k in 0..kb {
                let ob = base + k * rows * o;
                for j in 0..inputs.len() {
                    let x = s[1 + 2 * j];
                    let w = s[2 + 2 * j];
                    let (xoff, xrs, xcs, i) = if x.dims().len() == 2 {
                        (x.offset(), x.stride()[0], x.stride()[1], x.dims()[1])
                    } else {
                        (
                            x.offset() + k * x.stride()[0],
                            x.stride()[1],
                            x.stride()[2],
                            x.dims()[2],
                        )
                    };
                    let woff = w.offset() + k * w.stride()[0];
                    // x [rows, i] · wᵀ [i, o]: rhs element (p, c) = w[c, p].
                    cpu::gemm(
                        rows,
                        o,
                        i,
                        d,
                        ob,
                        o,
                        1,
                        j > 0,
                        x.data,
                        xoff,
                        xrs,
                        xcs,
                        w.data,
                        woff,
                        w.stride()[2],
                        w.stride()[1],
                    )?;
                }
                if inputs.is_empty() {
                    d[ob..ob + rows * o].fill(0.0);
                }
                // bias and activation in one pass
                let bb = bias.offset() + k * bias.stride()[0];
                let bvec: Vec<f32> = (0..o)
                    .map(|c| bias.data[bb + c * bias.stride()[1]])
                    .collect();
                for row in d[ob..ob + rows * o].chunks_exact_mut(o) {
                    if relu {
                        for (v, &b) in row.iter_mut().zip(&bvec) {
                            *v = (*v + b).max(0.0);
                        }
                    } else {
                        for (v, &b) in row.iter_mut().zip(&bvec) {
                            *v += b;
                        }
                    }
                }
            }
            Ok(())
        });
    }
    let mut y: Option<Tensor> = None;
    for (x, w) in inputs {
        let xk = per_block(x, kb)?;
        let p = xk.matmul(&w.transpose(1, 2)?.contiguous()?)?;
        y = Some(match y {
            None => p,
            Some(acc) => (acc + p)?,
        });
    }
    let y = match y {
        Some(y) => y.broadcast_add(&b.unsqueeze(1)?)?,
        None => b.unsqueeze(1)?.broadcast_as((kb, rows, o))?.contiguous()?,
    };
    let y = if relu { y.relu()? } else { y };
    assign(out, &y)
}

/// Weight gradient of a linear layer: `gw[k] = g[k]ᵀ · x[k]` (`x` shared or per block).
pub fn linear_grad_w(mode: Kernels, gw: &Tensor, g: &Tensor, x: &Tensor) -> Result<()> {
    let (kb, o, i) = gw.dims3()?;
    let (_, rows, _) = g.dims3()?;
    if mode.fused_on(gw) && gw.is_contiguous() {
        return cpu::run("linear_grad_w", gw, &[g, x], |d, l, s| {
            let (g, x) = (s[0], s[1]);
            for k in 0..kb {
                let (xoff, xrs, xcs) = if x.dims().len() == 2 {
                    (x.offset(), x.stride()[0], x.stride()[1])
                } else {
                    (x.offset() + k * x.stride()[0], x.stride()[1], x.stride()[2])
                };
                let goff = g.offset() + k * g.stride()[0];
                // gᵀ [o, rows] · x [rows, i]
                cpu::gemm(
                    o,
                    i,
                    rows,
                    d,
                    l.start_offset() + k * o * i,
                    i,
                    1,
                    false,
                    g.data,
                    goff,
                    g.stride()[2],
                    g.stride()[1],
                    x.data,
                    xoff,
                    xrs,
                    xcs,
                )?;
            }
            Ok(())
        });
    }
    let xk = per_block(x, kb)?;
    let r = g.transpose(1, 2)?.contiguous()?.matmul(&xk)?;
    assign(gw, &r)
}

/// Bias gradient: `gb[k] = Σ_rows g[k]`.
pub fn bias_grad(mode: Kernels, gb: &Tensor, g: &Tensor) -> Result<()> {
    let (kb, rows, o) = g.dims3()?;
    if mode.fused_on(gb) && gb.is_contiguous() && g.is_contiguous() {
        return cpu::run("bias_grad", gb, &[g], |d, l, s| {
            let g = s[0].contiguous();
            for k in 0..kb {
                let dst = &mut d[l.start_offset() + k * o..l.start_offset() + (k + 1) * o];
                dst.fill(0.0);
                for r in 0..rows {
                    let row = &g[(k * rows + r) * o..(k * rows + r + 1) * o];
                    for (a, b) in dst.iter_mut().zip(row) {
                        *a += b;
                    }
                }
            }
            Ok(())
        });
    }
    assign(gb, &g.sum(1)?)
}

/// Input gradient of a linear layer: `gx[k] = g[k] · w[k]` (summed over blocks when `gx`
/// is a shared input `[rows, i]`), times the ReLU mask `mask > 0` when given.
pub fn linear_grad_x(
    mode: Kernels,
    gx: &Tensor,
    g: &Tensor,
    w: &Tensor,
    mask: Option<&Tensor>,
) -> Result<()> {
    let (kb, rows, o) = g.dims3()?;
    let i = w.dim(2)?;
    if mode.fused_on(gx) && gx.is_contiguous() && mask.is_none_or(|m| m.is_contiguous()) {
        let mut srcs = vec![g, w];
        if let Some(m) = mask {
            srcs.push(m);
        }
        let shared = gx.rank() == 2;
        return cpu::run("linear_grad_x", gx, &srcs, |d, l, s| {
            let (g, w) = (s[0], s[1]);
            let base = l.start_offset();
            for k in 0..kb {
                let doff = if shared { base } else { base + k * rows * i };
                // g [rows, o] · w [o, i]
                cpu::gemm(
                    rows,
                    i,
                    o,
                    d,
                    doff,
                    i,
                    1,
                    shared && k > 0,
                    g.data,
                    g.offset() + k * g.stride()[0],
                    g.stride()[1],
                    g.stride()[2],
                    w.data,
                    w.offset() + k * w.stride()[0],
                    w.stride()[1],
                    w.stride()[2],
                )?;
            }
            if let Some(m) = s.get(2) {
                let n = l.shape().elem_count();
                relu_mask(&mut d[base..base + n], m.contiguous());
            }
            Ok(())
        });
    }
    let mut r = g.matmul(&w.contiguous()?)?;
    if gx.rank() == 2 {
        r = r.sum(0)?;
    }
    if let Some(m) = mask {
        r = (r * m.gt(0f64)?.to_dtype(DType::F32)?)?;
    }
    assign(gx, &r)
}

/// LayerNorm's ε (added to the variance; PyTorch's default).
pub const LAYER_NORM_EPS: f32 = 1e-5;

/// Lanes of the hand-split sums below: independent accumulators let the compiler vectorise
/// a reduction it may not reorder.
const LANES: usize = 16;

/// `Σ_c f(a[c], b[c], c[c])` over slices of one length, with [`LANES`] independent partial
/// sums.
#[inline(always)]
fn lane_sum(a: &[f32], b: &[f32], c: &[f32], f: impl Fn(f32, f32, f32) -> f32) -> f32 {
    let mut acc = [0f32; LANES];
    let (ca, cb, cc) = (
        a.chunks_exact(LANES),
        b.chunks_exact(LANES),
        c.chunks_exact(LANES),
    );
    let mut tail = 0f32;
    for ((x, y), z) in ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .zip(cc.remainder())
    {
        tail += f(*x, *y, *z);
    }
    for ((x, y), z) in ca.zip(cb).zip(cc) {
        for (j, acc) in acc.iter_mut().enumerate() {
            *acc += f(x[j], y[j], z[j]);
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// Mean and 1/√(variance + ε) of one row (the variance about the mean, divided by n).
#[inline(always)]
fn row_stats(z: &[f32]) -> (f32, f32) {
    let n = z.len() as f32;
    let mean = lane_sum(z, z, z, |x, _, _| x) / n;
    let var = lane_sum(z, z, z, |x, _, _| (x - mean) * (x - mean)) / n;
    (mean, 1.0 / (var + LAYER_NORM_EPS).sqrt())
}

/// A `[K, o]` parameter's block `k` as a host vector.
fn block_row(p: &cpu::View<'_>, k: usize, o: usize) -> Vec<f32> {
    let base = p.offset() + k * p.stride()[0];
    (0..o).map(|c| p.data[base + c * p.stride()[1]]).collect()
}

/// The normalised values `(z − mean)/√(var + ε)` over the last axis and `1/√(var + ε)`
/// (composite path).
fn layer_norm_parts(z: &Tensor) -> Result<(Tensor, Tensor)> {
    let mean = z.mean_keepdim(2)?;
    let centred = z.broadcast_sub(&mean)?;
    let rstd = centred
        .sqr()?
        .mean_keepdim(2)?
        .affine(1.0, LAYER_NORM_EPS as f64)?
        .sqrt()?
        .recip()?;
    Ok((centred.broadcast_mul(&rstd)?, rstd))
}

/// LayerNorm then ReLU over the last axis of `z [K, rows, o]`:
/// `h = max(0, γ[k] ⊙ (z − mean)/√(var + ε) + β[k])`, gain `γ` and bias `β` `[K, o]`.
pub fn layer_norm_relu_fwd(
    mode: Kernels,
    h: &Tensor,
    z: &Tensor,
    gain: &Tensor,
    beta: &Tensor,
) -> Result<()> {
    let (kb, rows, o) = z.dims3()?;
    if mode.fused_on(h) && h.is_contiguous() && z.is_contiguous() && h.dims() == z.dims() {
        return cpu::run("layer_norm_fwd", h, &[z, gain, beta], |d, l, s| {
            let z = s[0].contiguous();
            let base = l.start_offset();
            for k in 0..kb {
                let (g, b) = (block_row(&s[1], k, o), block_row(&s[2], k, o));
                for r in 0..rows {
                    let off = (k * rows + r) * o;
                    let zr = &z[off..off + o];
                    let (mean, rstd) = row_stats(zr);
                    let dr = &mut d[base + off..base + off + o];
                    for (((v, &x), &g), &b) in dr.iter_mut().zip(zr).zip(&g).zip(&b) {
                        *v = ((x - mean) * rstd * g + b).max(0.0);
                    }
                }
            }
            Ok(())
        });
    }
    let (xhat, _) = layer_norm_parts(z)?;
    let y = xhat
        .broadcast_mul(&gain.unsqueeze(1)?)?
        .broadcast_add(&beta.unsqueeze(1)?)?;
    assign(h, &y.relu()?)
}

/// LayerNorm gain gradient: `dγ[k] = Σ_rows g[k] ⊙ x̂[k]`, `g` = ∂loss/∂(LayerNorm output)
/// `[K, rows, o]`, `x̂` the normalised `z`. (The bias gradient is [`bias_grad`] of `g`.)
pub fn layer_norm_gain_grad(mode: Kernels, dgain: &Tensor, g: &Tensor, z: &Tensor) -> Result<()> {
    let (kb, rows, o) = z.dims3()?;
    if mode.fused_on(dgain) && dgain.is_contiguous() && g.is_contiguous() && z.is_contiguous() {
        return cpu::run("layer_norm_gain_grad", dgain, &[g, z], |d, l, s| {
            let (g, z) = (s[0].contiguous(), s[1].contiguous());
            for k in 0..kb {
                let dst = &mut d[l.start_offset() + k * o..l.start_offset() + (k + 1) * o];
                dst.fill(0.0);
                for r in 0..rows {
                    let off = (k * rows + r) * o;
                    let (zr, gr) = (&z[off..off + o], &g[off..off + o]);
                    let (mean, rstd) = row_stats(zr);
                    for ((a, &x), &gv) in dst.iter_mut().zip(zr).zip(gr) {
                        *a += gv * (x - mean) * rstd;
                    }
                }
            }
            Ok(())
        });
    }
    let (xhat, _) = layer_norm_parts(z)?;
    assign(dgain, &(g * xhat)?.sum(1)?)
}

/// LayerNorm input gradient, in place: `g` = ∂loss/∂(LayerNorm output) `[K, rows, o]` becomes
/// ∂loss/∂z = (1/σ)·(ĝ − mean(ĝ) − x̂ ⊙ mean(ĝ ⊙ x̂)) with ĝ = γ ⊙ g, per row.
pub fn layer_norm_bwd(mode: Kernels, g: &Tensor, z: &Tensor, gain: &Tensor) -> Result<()> {
    let (kb, rows, o) = z.dims3()?;
    if mode.fused_on(g) && g.is_contiguous() && z.is_contiguous() && g.dims() == z.dims() {
        return cpu::run("layer_norm_bwd", g, &[z, gain], |d, l, s| {
            let z = s[0].contiguous();
            let base = l.start_offset();
            let inv = 1.0 / o as f32;
            for k in 0..kb {
                let gain = block_row(&s[1], k, o);
                for r in 0..rows {
                    let off = (k * rows + r) * o;
                    let zr = &z[off..off + o];
                    let (mean, rstd) = row_stats(zr);
                    let gr = &mut d[base + off..base + off + o];
                    let m1 = lane_sum(gr, &gain, zr, |g, gm, _| g * gm) * inv;
                    let m2 = lane_sum(gr, &gain, zr, |g, gm, x| g * gm * (x - mean)) * rstd * inv;
                    for ((v, &x), &gm) in gr.iter_mut().zip(zr).zip(&gain) {
                        let xhat = (x - mean) * rstd;
                        *v = rstd * (*v * gm - m1 - xhat * m2);
                    }
                }
            }
            Ok(())
        });
    }
    let (xhat, rstd) = layer_norm_parts(z)?;
    let gh = g.broadcast_mul(&gain.unsqueeze(1)?)?;
    let m1 = gh.mean_keepdim(2)?;
    let m2 = (&gh * &xhat)?.mean_keepdim(2)?;
    let r = (gh.broadcast_sub(&m1)? - xhat.broadcast_mul(&m2)?)?.broadcast_mul(&rstd)?;
    assign(g, &r)
}

/// `g ← g · [h > 0]`, branch-free so that it vectorises (ReLU masks are unpredictable).
fn relu_mask(g: &mut [f32], h: &[f32]) {
    for (v, &x) in g.iter_mut().zip(h) {
        let keep = if x > 0.0 { u32::MAX } else { 0 };
        *v = f32::from_bits(v.to_bits() & keep);
    }
}

const HALF_LN_2PI: f32 = 0.918_938_5;
const LN2: f32 = std::f32::consts::LN_2;
const LOG_STD_MIN: f32 = -20.0;
const LOG_STD_MAX: f32 = 2.0;

fn softplus(x: f32) -> f32 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// Policy sample from the actor head `[rows, 2A]` (mean | log std) and noise `[rows, A]`:
/// `dst [rows, A+1]` = tanh-squashed action | its log-probability, computed from the
/// pre-tanh sample `u` as `log N(u) − Σ 2(ln 2 − u − softplus(−2u))`.
pub fn squash_fwd(mode: Kernels, dst: &Tensor, head: &Tensor, eps: &Tensor) -> Result<()> {
    let (rows, a1) = dst.dims2()?;
    let a = a1 - 1;
    if mode.fused_on(dst) && dst.is_contiguous() && head.is_contiguous() && eps.is_contiguous() {
        return cpu::run("squash_fwd", dst, &[head, eps], |d, l, s| {
            let (h, e) = (s[0].contiguous(), s[1].contiguous());
            let d = &mut d[l.start_offset()..l.start_offset() + rows * a1];
            for r in 0..rows {
                let mut logp = 0f32;
                for j in 0..a {
                    let mu = h[r * 2 * a + j];
                    let ls = h[r * 2 * a + a + j].clamp(LOG_STD_MIN, LOG_STD_MAX);
                    let n = e[r * a + j];
                    let u = mu + ls.exp() * n;
                    d[r * a1 + j] = u.tanh();
                    logp += -0.5 * n * n - ls - HALF_LN_2PI - 2.0 * (LN2 - u - softplus(-2.0 * u));
                }
                d[r * a1 + a] = logp;
            }
            Ok(())
        });
    }
    let mu = head.narrow(1, 0, a)?;
    let ls = head.narrow(1, a, a)?.clamp(LOG_STD_MIN, LOG_STD_MAX)?;
    let u = (&mu + (ls.exp()? * eps)?)?;
    let act = u.tanh()?;
    let gauss = ((eps.sqr()? * -0.5)? - &ls)?.affine(1.0, -(HALF_LN_2PI as f64))?;
    let m2u = (&u * -2.0)?;
    let sp = (m2u.relu()? + m2u.abs()?.neg()?.exp()?.affine(1.0, 1.0)?.log()?)?;
    let corr = (((u.neg()? + LN2 as f64)? - sp)? * 2.0)?;
    let logp = (gauss - corr)?.sum_keepdim(1)?;
    assign(dst, &Tensor::cat(&[act, logp], 1)?)
}

/// Deterministic action `tanh(mean)` from the head `[rows, 2A]` into `dst [rows, A]`.
pub fn squash_mean(mode: Kernels, dst: &Tensor, head: &Tensor) -> Result<()> {
    let (rows, a) = dst.dims2()?;
    if mode.fused_on(dst) && dst.is_contiguous() && head.is_contiguous() {
        return cpu::run("squash_mean", dst, &[head], |d, l, s| {
            let h = s[0].contiguous();
            for r in 0..rows {
                for j in 0..a {
                    d[l.start_offset() + r * a + j] = h[r * 2 * a + j].tanh();
                }
            }
            Ok(())
        });
    }
    assign(dst, &head.narrow(1, 0, a)?.tanh()?)
}

/// Gradient of the actor loss `mean(α·logπ − min Q)` with respect to the head, given
/// `g_act` = ∂loss/∂action (already holding the 1/rows factor) for the same rows.
pub fn squash_bwd(
    mode: Kernels,
    g_head: &Tensor,
    g_act: &Tensor,
    head: &Tensor,
    eps: &Tensor,
    alpha: &Tensor,
) -> Result<()> {
    let (rows, a2) = g_head.dims2()?;
    let a = a2 / 2;
    let inv_rows = 1.0 / rows as f64;
    if mode.fused_on(g_head)
        && g_head.is_contiguous()
        && g_act.is_contiguous()
        && head.is_contiguous()
        && eps.is_contiguous()
    {
        return cpu::run(
            "squash_bwd",
            g_head,
            &[g_act, head, eps, alpha],
            |d, l, s| {
                let (ga, h, e) = (s[0].contiguous(), s[1].contiguous(), s[2].contiguous());
                let c = s[3].data[s[3].offset()] * inv_rows as f32;
                let d = &mut d[l.start_offset()..l.start_offset() + rows * a2];
                for r in 0..rows {
                    for j in 0..a {
                        let mu = h[r * a2 + j];
                        let raw = h[r * a2 + a + j];
                        let ls = raw.clamp(LOG_STD_MIN, LOG_STD_MAX);
                        let std = ls.exp();
                        let n = e[r * a + j];
                        let t = (mu + std * n).tanh();
                        let gu = ga[r * a + j] * (1.0 - t * t) + c * 2.0 * t;
                        d[r * a2 + j] = gu;
                        d[r * a2 + a + j] = if (LOG_STD_MIN..=LOG_STD_MAX).contains(&raw) {
                            gu * std * n - c
                        } else {
                            0.0
                        };
                    }
                }
                Ok(())
            },
        );
    }
    let c = (alpha * inv_rows)?;
    let mu = head.narrow(1, 0, a)?;
    let raw = head.narrow(1, a, a)?;
    let ls = raw.clamp(LOG_STD_MIN, LOG_STD_MAX)?;
    let std = ls.exp()?;
    let t = (&mu + (&std * eps)?)?.tanh()?;
    let one_minus = t.sqr()?.neg()?.affine(1.0, 1.0)?;
    let gu = ((g_act * one_minus)? + (t * 2.0)?.broadcast_mul(&c)?)?;
    let inside = (raw.ge(LOG_STD_MIN as f64)?.to_dtype(DType::F32)?
        * raw.le(LOG_STD_MAX as f64)?.to_dtype(DType::F32)?)?;
    let gls = (((&gu * std)? * eps)?.broadcast_sub(&c)? * inside)?;
    assign(g_head, &Tensor::cat(&[gu, gls], 1)?)
}

/// Behaviour cloning on the first `rows` rows of a batch: adds the gradient with respect
/// to the head `[b, 2A]` of `coef · mean_{r < rows} Σ_j (tanh(μ_rj) − a_rj)²` to the mean
/// columns of `g_head [b, 2A]` (∂/∂μ = coef · 2 (tanh μ − a)(1 − tanh² μ) / rows), and
/// writes the term's value into `loss [1]`. `act [b, A]` holds the demonstrated actions.
pub fn bc_grad(
    mode: Kernels,
    g_head: &Tensor,
    loss: &Tensor,
    head: &Tensor,
    act: &Tensor,
    rows: usize,
    coef: f64,
) -> Result<()> {
    let (b, a2) = g_head.dims2()?;
    let a = a2 / 2;
    if rows == 0 || rows > b {
        return Err(candle_core::Error::Msg(format!(
            "bc_grad: {rows} demonstration rows in a batch of {b}"
        ))
        .into());
    }
    let c = coef / rows as f64;
    if mode.fused_on(g_head)
        && g_head.is_contiguous()
        && head.is_contiguous()
        && act.is_contiguous()
    {
        let c2 = (2.0 * c) as f32;
        cpu::run("bc_grad", g_head, &[head, act], |d, l, s| {
            let (h, ac) = (s[0].contiguous(), s[1].contiguous());
            let d = &mut d[l.start_offset()..l.start_offset() + rows * a2];
            for r in 0..rows {
                for j in 0..a {
                    let t = h[r * a2 + j].tanh();
                    d[r * a2 + j] += c2 * (t - ac[r * a + j]) * (1.0 - t * t);
                }
            }
            Ok(())
        })?;
        return cpu::run("bc_loss", loss, &[head, act], |d, l, s| {
            let (h, ac) = (s[0].contiguous(), s[1].contiguous());
            let mut sum = 0f64;
            for r in 0..rows {
                for j in 0..a {
                    let e = (h[r * a2 + j].tanh() - ac[r * a + j]) as f64;
                    sum += e * e;
                }
            }
            d[l.start_offset()] = (c * sum) as f32;
            Ok(())
        });
    }
    let t = head.narrow(0, 0, rows)?.narrow(1, 0, a)?.tanh()?;
    let e = (&t - act.narrow(0, 0, rows)?)?;
    let one_minus = t.sqr()?.neg()?.affine(1.0, 1.0)?;
    let g_top = g_head.narrow(0, 0, rows)?;
    let g_mu = (g_top.narrow(1, 0, a)? + ((&e * one_minus)? * (2.0 * c))?)?;
    let top = Tensor::cat(&[g_mu, g_top.narrow(1, a, a)?], 1)?.contiguous()?;
    g_head.slice_set(&top, 0, 0)?;
    assign(loss, &(e.sqr()?.sum_all()? * c)?.reshape(1)?)
}

/// `dst [1] = exp(src [1])`.
pub fn exp_into(mode: Kernels, dst: &Tensor, src: &Tensor) -> Result<()> {
    if mode.fused_on(dst) {
        return cpu::run("exp_into", dst, &[src], |d, l, s| {
            d[l.start_offset()] = s[0].data[s[0].offset()].exp();
            Ok(())
        });
    }
    assign(dst, &src.exp()?)
}

/// Entropy-coefficient gradient and loss: `g = −mean(logπ + H)`, `loss = log α · g`.
/// `dst [2]` = (gradient, loss).
pub fn alpha_grad(
    mode: Kernels,
    dst: &Tensor,
    logp: &Tensor,
    log_alpha: &Tensor,
    target_entropy: f64,
) -> Result<()> {
    if mode.fused_on(dst) && dst.is_contiguous() {
        return cpu::run("alpha_grad", dst, &[logp, log_alpha], |d, l, s| {
            let lp = s[0];
            let n = lp.dims()[0];
            let st = lp.stride()[0];
            let mut sum = 0f64;
            for r in 0..n {
                sum += (lp.data[lp.offset() + r * st] as f64) + target_entropy;
            }
            let g = -(sum / n as f64) as f32;
            d[l.start_offset()] = g;
            d[l.start_offset() + 1] = s[1].data[s[1].offset()] * g;
            Ok(())
        });
    }
    let g = logp.affine(1.0, target_entropy)?.mean_keepdim(0)?.neg()?;
    let loss = (log_alpha * &g)?;
    assign(dst, &Tensor::cat(&[g, loss], 0)?)
}

/// Soft TD target `y = r + (1 − done)·γ·(min(Q′₁, Q′₂) − α·logπ′)` into `y [rows]`.
// One argument per term of the formula; a struct would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn td_target(
    mode: Kernels,
    y: &Tensor,
    q_next: &Tensor,
    logp_next: &Tensor,
    reward: &Tensor,
    done: &Tensor,
    alpha: &Tensor,
    gamma: f64,
) -> Result<()> {
    let rows = y.dim(0)?;
    if mode.fused_on(y) && y.is_contiguous() && q_next.is_contiguous() {
        return cpu::run(
            "td_target",
            y,
            &[q_next, logp_next, reward, done, alpha],
            |d, l, s| {
                let q = s[0].contiguous();
                let (lp, r, dn) = (s[1], s[2], s[3]);
                let al = s[4].data[s[4].offset()];
                let g = gamma as f32;
                for i in 0..rows {
                    let qmin = q[i].min(q[rows + i]);
                    let v = qmin - al * lp.data[lp.offset() + i * lp.stride()[0]];
                    let rew = r.data[r.offset() + i * r.stride()[0]];
                    let dd = dn.data[dn.offset() + i * dn.stride()[0]];
                    d[l.start_offset() + i] = rew + (1.0 - dd) * g * v;
                }
                Ok(())
            },
        );
    }
    let qmin = q_next.min(0)?;
    let v = (qmin - logp_next.broadcast_mul(alpha)?)?;
    let y_new = (reward + ((done.neg()? + 1.0)? * v)?.affine(gamma, 0.0)?)?;
    assign(y, &y_new)
}

/// Twin-critic regression: `g [2, rows] = (q − y)/rows`, `loss [1] = ½ Σ_k mean((q_k − y)²)`.
pub fn critic_loss_grad(
    mode: Kernels,
    g: &Tensor,
    loss: &Tensor,
    q: &Tensor,
    y: &Tensor,
) -> Result<()> {
    let (kb, rows) = q.dims2()?;
    let inv = 1.0 / rows as f32;
    if mode.fused_on(g) && g.is_contiguous() && q.is_contiguous() && y.is_contiguous() {
        cpu::run("critic_grad", g, &[q, y], |d, l, s| {
            let (q, y) = (s[0].contiguous(), s[1].contiguous());
            for k in 0..kb {
                for i in 0..rows {
                    d[l.start_offset() + k * rows + i] = (q[k * rows + i] - y[i]) * inv;
                }
            }
            Ok(())
        })?;
        return cpu::run("critic_loss", loss, &[q, y], |d, l, s| {
            let (q, y) = (s[0].contiguous(), s[1].contiguous());
            let mut sum = 0f64;
            for k in 0..kb {
                for i in 0..rows {
                    let e = (q[k * rows + i] - y[i]) as f64;
                    sum += e * e;
                }
            }
            d[l.start_offset()] = (0.5 * sum / rows as f64) as f32;
            Ok(())
        });
    }
    let err = q.broadcast_sub(&y.unsqueeze(0)?)?;
    assign(g, &(&err * inv as f64)?)?;
    let l = (err.sqr()?.mean(1)?.sum_keepdim(0)? * 0.5)?;
    assign(loss, &l)
}

/// Actor-loss gradient with respect to the twin Q values (only the smaller one counts):
/// `g [2, rows]`, and `loss [1] = mean(α·logπ − min Q)`.
pub fn actor_q_grad(
    mode: Kernels,
    g: &Tensor,
    loss: &Tensor,
    q: &Tensor,
    logp: &Tensor,
    alpha: &Tensor,
) -> Result<()> {
    let (_, rows) = q.dims2()?;
    let inv = 1.0 / rows as f32;
    if mode.fused_on(g) && g.is_contiguous() && q.is_contiguous() {
        cpu::run("actor_q_grad", g, &[q], |d, l, s| {
            let q = s[0].contiguous();
            let o = l.start_offset();
            for i in 0..rows {
                let first = q[i] <= q[rows + i];
                d[o + i] = if first { -inv } else { 0.0 };
                d[o + rows + i] = if first { 0.0 } else { -inv };
            }
            Ok(())
        })?;
        return cpu::run("actor_loss", loss, &[q, logp, alpha], |d, l, s| {
            let q = s[0].contiguous();
            let lp = s[1];
            let al = s[2].data[s[2].offset()];
            let mut sum = 0f64;
            for i in 0..rows {
                let v = al * lp.data[lp.offset() + i * lp.stride()[0]] - q[i].min(q[rows + i]);
                sum += v as f64;
            }
            d[l.start_offset()] = (sum / rows as f64) as f32;
            Ok(())
        });
    }
    let q0 = q.get(0)?;
    let q1 = q.get(1)?;
    let first = q0.le(&q1)?.to_dtype(DType::F32)?;
    let second = first.neg()?.affine(1.0, 1.0)?;
    let gq = (Tensor::stack(&[first, second], 0)? * -(inv as f64))?;
    assign(g, &gq)?;
    let l = (logp.broadcast_mul(alpha)? - q.min(0)?)?.mean_keepdim(0)?;
    assign(loss, &l)
}

/// Adam hyper-parameters of one step (PyTorch's `torch.optim.Adam`, no weight decay).
#[derive(Debug, Clone, Copy)]
pub struct AdamStep {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    /// The step number, counting from 1.
    pub t: u64,
}

/// One Adam step on `state [3, n]` = (parameters, first moments, second moments) with `grad [n]`.
pub fn adam(mode: Kernels, state: &Tensor, grad: &Tensor, h: AdamStep) -> Result<()> {
    let (_, n) = state.dims2()?;
    let bc1 = 1.0 - h.beta1.powi(h.t as i32);
    let bc2 = 1.0 - h.beta2.powi(h.t as i32);
    let step_size = h.lr / bc1;
    let bc2_sqrt = bc2.sqrt();
    if mode.fused_on(state) && state.is_contiguous() && grad.is_contiguous() {
        return cpu::run("adam", state, &[grad], |d, l, s| {
            let g = s[0].contiguous();
            let (p, rest) = d[l.start_offset()..l.start_offset() + 3 * n].split_at_mut(n);
            let (m, v) = rest.split_at_mut(n);
            let (b1, b2) = (h.beta1 as f32, h.beta2 as f32);
            let (ss, bc2s, eps) = (step_size as f32, bc2_sqrt as f32, h.eps as f32);
            for (((p, m), v), &g) in p.iter_mut().zip(m.iter_mut()).zip(v.iter_mut()).zip(g) {
                let mi = b1 * *m + (1.0 - b1) * g;
                let vi = b2 * *v + (1.0 - b2) * g * g;
                *m = mi;
                *v = vi;
                *p -= ss * mi / (vi.sqrt() / bc2s + eps);
            }
            Ok(())
        });
    }
    let p = state.get(0)?;
    let m = state.get(1)?;
    let v = state.get(2)?;
    let m = ((m * h.beta1)? + (grad * (1.0 - h.beta1))?)?;
    let v = ((v * h.beta2)? + (grad.sqr()? * (1.0 - h.beta2))?)?;
    let denom = (v.sqrt()? / bc2_sqrt)?.affine(1.0, h.eps)?;
    let p = (p - ((&m / denom)? * step_size)?)?;
    assign(state, &Tensor::stack(&[p, m, v], 0)?)
}

/// Polyak averaging `target ← (1 − τ)·target + τ·online`, both `[n]`.
pub fn polyak(mode: Kernels, target: &Tensor, online: &Tensor, tau: f64) -> Result<()> {
    if mode.fused_on(target) && target.is_contiguous() && online.is_contiguous() {
        return cpu::run("polyak", target, &[online], |d, l, s| {
            let src = s[0].contiguous();
            let n = src.len();
            let (a, b) = ((1.0 - tau) as f32, tau as f32);
            for (t, &o) in d[l.start_offset()..l.start_offset() + n]
                .iter_mut()
                .zip(src)
            {
                *t = *t * a + o * b;
            }
            Ok(())
        });
    }
    let t = ((target * (1.0 - tau))? + (online * tau)?)?;
    assign(target, &t)
}

/// Read a whole tensor to the host.
pub fn to_host(t: &Tensor) -> Result<Vec<f32>> {
    Ok(t.flatten_all()?.to_vec1::<f32>()?)
}
