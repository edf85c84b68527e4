//! 2-D convolution as im2col + GEMM, a candle custom op with its own backward.
//! A convolution whose stride divides its kernel (C1) takes the phase route
//! of [`super::conv_phases`] instead, which needs no patch matrix.
//!
//! Why not candle's `conv2d`: on CPU (candle 0.11) it made the paper's training
//! step ~30x slower than PyTorch, and its autograd always computes the gradient
//! of the convolution's input, including the raw frames entering C1, which
//! nothing needs (docs/design.md §11.1). This op:
//!
//! - lowers each sample to a `[OH*OW, C*KH*KW]` patch matrix in a reused
//!   per-thread buffer and multiplies it with the `[OC, C*KH*KW]` kernel using
//!   the `gemm` crate (the one candle's matmul uses);
//! - splits a batch across threads sample by sample (single-threaded GEMMs),
//!   and a single sample across threads inside the GEMM, so both the learner's
//!   minibatch of 25 and the actor's batch of 1 keep both cores busy;
//! - in backward, computes the input gradient only when the input tracks a
//!   gradient (never for C1, whose input is the frames), and sums the kernel
//!   gradient over samples in sample order, so results do not depend on how
//!   threads were scheduled (checkpoint resume must be bit-for-bit).
//!
//! The bias is not part of the op: it is a broadcast add after it, which
//! candle's autograd already differentiates correctly.

use super::conv_phases::Phases;
use super::simd::simd_kernel;
use candle_core::{CpuStorage, CustomOp2, CustomOp3, Layout, Result, Shape, Tensor};
use rayon::prelude::*;
use std::cell::RefCell;

/// The kernels the `gemm` crate picks on this CPU at run time, for logs and
/// benchmarks. The workspace builds gemm with its `x86-v4` feature, so an
/// AVX-512 machine runs its AVX-512 kernels and any other x86-64 machine its
/// AVX2/FMA ones (without the feature gemm never dispatches to AVX-512, and
/// candle's step ran at a third of PyTorch's here).
pub fn gemm_kernels() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            "avx512f"
        } else if std::arch::is_x86_feature_detected!("fma") {
            "avx2+fma"
        } else {
            "scalar"
        }
    }
    #[cfg(target_arch = "aarch64")]
    {
        "neon"
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        "scalar"
    }
}

/// Geometry of one convolution: square kernel, same stride and zero padding on both axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConvGeometry {
    pub stride: usize,
    pub padding: usize,
}

impl ConvGeometry {
    /// Output side of a square input of side `input` under a square kernel of side `kernel`,
    /// or `None` when the kernel does not fit.
    pub fn output_side(&self, input: usize, kernel: usize) -> Option<usize> {
        let padded = input + 2 * self.padding;
        if padded < kernel {
            return None;
        }
        Some((padded - kernel) / self.stride + 1)
    }
}

/// Shapes of one call, read from the layouts of the input `[B, C, H, W]` and kernel `[OC, C, KH, KW]`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Dims {
    pub(super) b: usize,
    pub(super) c: usize,
    pub(super) h: usize,
    pub(super) w: usize,
    pub(super) oc: usize,
    pub(super) kh: usize,
    pub(super) kw: usize,
    pub(super) oh: usize,
    pub(super) ow: usize,
    pub(super) stride: usize,
    pub(super) pad: usize,
}

impl Dims {
    fn new(geo: ConvGeometry, input: &[usize], kernel: &[usize]) -> Result<Dims> {
        let (&[b, c, h, w], &[oc, kc, kh, kw]) = (input, kernel) else {
            candle_core::bail!("conv2d_im2col: expected a 4-d input and kernel, got {input:?} and {kernel:?}")
        };
        if kc != c {
            candle_core::bail!("conv2d_im2col: input has {c} channels but the kernel expects {kc}")
        }
        let oh = (h + 2 * geo.padding).checked_sub(kh).map(|d| d / geo.stride + 1).ok_or_else(|| {
            candle_core::Error::Msg(format!("conv2d_im2col: kernel {kh} larger than padded input {h}"))
        })?;
        let ow = (w + 2 * geo.padding).checked_sub(kw).map(|d| d / geo.stride + 1).ok_or_else(|| {
            candle_core::Error::Msg(format!("conv2d_im2col: kernel {kw} larger than padded input {w}"))
        })?;
        Ok(Dims { b, c, h, w, oc, kh, kw, oh, ow, stride: geo.stride, pad: geo.padding })
    }
    /// Rows of the column matrix: C*KH*KW.
    pub(super) fn k(&self) -> usize {
        self.c * self.kh * self.kw
    }
    /// Columns of the column matrix: OH*OW.
    fn l(&self) -> usize {
        self.oh * self.ow
    }
    pub(super) fn in_len(&self) -> usize {
        self.c * self.h * self.w
    }
    pub(super) fn out_len(&self) -> usize {
        self.oc * self.l()
    }
}

/// Output positions per patch-matrix tile (1024 x C1's 648 floats = 2.6 MB).
/// Measured at 198x198: the whole patch matrix at once (4096 positions) ran
/// C1's product at 34 GFLOPS, tiles of 256 at 33, tiles of 1024 at 45.
const TILE: usize = 1024;

thread_local! {
    /// The patch matrix of the sample this thread works on; reused across calls
    /// because a fresh multi-megabyte allocation per sample costs page faults.
    static COLUMNS: RefCell<Vec<f32>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` with this thread's scratch buffer. The buffer is taken out of the
/// thread-local for the duration, so a GEMM that lets rayon run another
/// convolution on this thread meanwhile finds an empty buffer, not a borrow.
pub(super) fn with_scratch<R>(f: impl FnOnce(&mut Vec<f32>) -> R) -> R {
    let mut buf = COLUMNS.with(|c| std::mem::take(&mut *c.borrow_mut()));
    let r = f(&mut buf);
    COLUMNS.with(|c| *c.borrow_mut() = buf);
    r
}

simd_kernel! {
/// Writes rows `positions` of the patch matrix of one sample `x` (`[C, H, W]`)
/// into `cols`, row-major: one row per output position, holding its C x KH x KW
/// input patch.
///
/// Patch-major rows (rather than the classic `[K, L]`) make each kernel row a
/// contiguous copy from the input and, measured with the `gemm` crate here,
/// run C1's product at 34 instead of 20 GFLOPS on one core.
fn im2col(d: &Dims, x: &[f32], positions: std::ops::Range<usize>, cols: &mut [f32]) {
    // The paper's kernels are 9, 5 and 4 wide: with the width known at compile time
    // each patch row is a few register moves instead of a call to memcpy
    // (which made im2col cost more than the product itself).
    match d.kw {
        9 => im2col_kw::<9>(d, x, positions, cols),
        5 => im2col_kw::<5>(d, x, positions, cols),
        4 => im2col_kw::<4>(d, x, positions, cols),
        3 => im2col_kw::<3>(d, x, positions, cols),
        _ => im2col_kw::<0>(d, x, positions, cols),
    }
}
}

/// [`im2col`] for kernels `KW` wide (`KW == 0`: any width, read from `d`).
#[inline(always)]
fn im2col_kw<const KW: usize>(d: &Dims, x: &[f32], positions: std::ops::Range<usize>, cols: &mut [f32]) {
    let k = d.k();
    let kw = if KW == 0 { d.kw } else { KW };
    let (plane_len, n) = (d.h * d.w, positions.len());
    for (row, pos) in cols[..n * k].chunks_exact_mut(k).zip(positions) {
        let (oy, ox) = (pos / d.ow, pos % d.ow);
        let y0 = (oy * d.stride) as isize - d.pad as isize;
        let x0 = (ox * d.stride) as isize - d.pad as isize;
        if y0 >= 0 && x0 >= 0 && y0 as usize + d.kh <= d.h && x0 as usize + kw <= d.w {
            // The whole patch inside the input (every patch of the stride-1,
            // unpadded C2 and C3): each kernel row a fixed-size copy, with no
            // per-row index arithmetic.
            let corner = y0 as usize * d.w + x0 as usize;
            for (c, patch) in row.chunks_exact_mut(d.kh * kw).enumerate() {
                let rows = x[c * plane_len + corner..].chunks(d.w);
                if KW == 0 {
                    for (seg, src) in patch.chunks_exact_mut(kw).zip(rows) {
                        seg.copy_from_slice(&src[..kw]);
                    }
                } else {
                    let (segs, _) = patch.as_chunks_mut::<KW>();
                    for (seg, src) in segs.iter_mut().zip(rows) {
                        *seg = src[..KW].try_into().expect("a slice of KW values");
                    }
                }
            }
            continue;
        }
        // Input columns ix = x0 + kx, kx in 0..KW, of this output position.
        let inside = x0 >= 0 && x0 as usize + kw <= d.w;
        for c in 0..d.c {
            let plane = &x[c * d.h * d.w..(c + 1) * d.h * d.w];
            for ky in 0..d.kh {
                let seg = &mut row[(c * d.kh + ky) * kw..][..kw];
                let iy = (oy * d.stride + ky) as isize - d.pad as isize;
                if iy < 0 || iy as usize >= d.h {
                    seg.fill(0.0);
                    continue;
                }
                let in_row = &plane[iy as usize * d.w..(iy as usize + 1) * d.w];
                if inside {
                    let src = &in_row[x0 as usize..x0 as usize + kw];
                    if KW == 0 {
                        seg.copy_from_slice(src);
                    } else {
                        // Element by element on purpose: measured faster than copy_from_slice here.
                        #[allow(clippy::manual_memcpy)]
                        for j in 0..KW {
                            seg[j] = src[j];
                        }
                    }
                } else {
                    for (kx, v) in seg.iter_mut().enumerate() {
                        let ix = x0 + kx as isize;
                        *v = if ix >= 0 && (ix as usize) < d.w { in_row[ix as usize] } else { 0.0 };
                    }
                }
            }
        }
    }
}

simd_kernel! {
/// Adds the `[L, K]` patch-matrix gradient `cols` of one sample back into `dx` (`[C, H, W]`).
fn col2im_add(d: &Dims, cols: &[f32], dx: &mut [f32]) {
    let k = d.k();
    for oy in 0..d.oh {
        for ox in 0..d.ow {
            let row = &cols[(oy * d.ow + ox) * k..][..k];
            let x0 = (ox * d.stride) as isize - d.pad as isize;
            let y0 = (oy * d.stride) as isize - d.pad as isize;
            if y0 >= 0 && x0 >= 0 && y0 as usize + d.kh <= d.h && x0 as usize + d.kw <= d.w {
                // The whole patch inside the input, as in `im2col`.
                let corner = y0 as usize * d.w + x0 as usize;
                for (c, patch) in row.chunks_exact(d.kh * d.kw).enumerate() {
                    let rows = dx[c * d.h * d.w + corner..].chunks_mut(d.w);
                    for (seg, dst) in patch.chunks_exact(d.kw).zip(rows) {
                        for (v, g) in dst[..d.kw].iter_mut().zip(seg) {
                            *v += g;
                        }
                    }
                }
                continue;
            }
            for c in 0..d.c {
                let plane = &mut dx[c * d.h * d.w..(c + 1) * d.h * d.w];
                for ky in 0..d.kh {
                    let iy = (oy * d.stride + ky) as isize - d.pad as isize;
                    if iy < 0 || iy as usize >= d.h {
                        continue;
                    }
                    let seg = &row[(c * d.kh + ky) * d.kw..][..d.kw];
                    let in_row = &mut plane[iy as usize * d.w..(iy as usize + 1) * d.w];
                    if x0 >= 0 && x0 as usize + d.kw <= d.w {
                        // The whole kernel row inside the input: no column checks.
                        for (v, g) in in_row[x0 as usize..][..d.kw].iter_mut().zip(seg) {
                            *v += g;
                        }
                        continue;
                    }
                    for (kx, g) in seg.iter().enumerate() {
                        let ix = x0 + kx as isize;
                        if ix >= 0 && (ix as usize) < d.w {
                            in_row[ix as usize] += g;
                        }
                    }
                }
            }
        }
    }
}
}

simd_kernel! {
/// `dst[c, l] = src[l, c]` for a `[rows, cols]` row-major `src`.
fn transpose_into(src: &[f32], rows: usize, cols: usize, dst: &mut [f32]) {
    for (r, src_row) in src.chunks_exact(cols).enumerate().take(rows) {
        for (c, v) in src_row.iter().enumerate() {
            dst[c * rows + r] = *v;
        }
    }
}
}

/// A row-major matrix view for [`matmul`]: `rows x cols`, element (i, j) at `i*rs + j*cs`.
#[derive(Clone, Copy)]
pub(super) struct Mat {
    pub(super) ptr: *const f32,
    pub(super) rs: isize,
    pub(super) cs: isize,
}

/// `dst[m, n] = (accumulate ? dst : 0) + lhs[m, k] * rhs[k, n]`, with `dst`
/// contiguous, row-major or (`dst_col_major`) column-major.
#[allow(clippy::too_many_arguments)] // mirrors gemm::gemm, which takes 19
pub(super) fn matmul(
    m: usize,
    n: usize,
    k: usize,
    dst: &mut [f32],
    dst_col_major: bool,
    accumulate: bool,
    lhs: Mat,
    rhs: Mat,
    threads: bool,
) {
    debug_assert_eq!(dst.len(), m * n);
    let (dst_cs, dst_rs) = if dst_col_major { (m as isize, 1) } else { (1, n as isize) };
    let par = if threads { gemm::Parallelism::Rayon(0) } else { gemm::Parallelism::None };
    // SAFETY: callers pass views whose extents (given by m, n, k and the strides)
    // lie inside live slices; dst is exclusively borrowed and contiguous row-major.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            dst_cs,
            dst_rs,
            accumulate,
            lhs.ptr,
            lhs.cs,
            lhs.rs,
            rhs.ptr,
            rhs.cs,
            rhs.rs,
            1.0,
            1.0,
            false,
            false,
            false,
            par,
        )
    }
}

/// Runs `f(sample, out_chunk, inner_threads)` for every sample of a batch: across
/// threads when there are several samples, otherwise with threads inside `f`'s GEMM.
pub(super) fn for_each_sample<F>(batch: usize, out: &mut [f32], chunk: usize, f: F)
where
    F: Fn(usize, &mut [f32], bool) + Sync,
{
    if batch > 1 && rayon::current_num_threads() > 1 {
        out.par_chunks_mut(chunk).enumerate().for_each(|(i, o)| f(i, o, false));
    } else {
        out.chunks_mut(chunk).enumerate().for_each(|(i, o)| f(i, o, true));
    }
}

fn contiguous<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> Result<&'a [f32]> {
    let data = s.as_slice::<f32>()?;
    match l.contiguous_offsets() {
        Some((start, end)) => Ok(&data[start..end]),
        None => candle_core::bail!("conv2d_im2col: {what} must be contiguous"),
    }
}

/// How a convolution is lowered to GEMMs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConvRoute {
    /// The phase route where it applies (a stride that divides the kernel:
    /// C1), im2col elsewhere. What the nets use.
    Fastest,
    /// im2col + GEMM always: the route C1 took before the phase route, kept
    /// for the benchmark and the test that compare the two.
    PatchMatrix,
}

impl ConvRoute {
    fn phases(self, d: &Dims) -> Option<Phases> {
        match self {
            ConvRoute::Fastest => Phases::of(d),
            ConvRoute::PatchMatrix => None,
        }
    }
}

/// Forward op: `(input [B,C,H,W], kernel [OC,C,KH,KW]) -> [B,OC,OH,OW]`.
struct Conv2dIm2col(ConvGeometry, ConvRoute);

impl CustomOp2 for Conv2dIm2col {
    fn name(&self) -> &'static str {
        "conv2d-im2col"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let d = Dims::new(self.0, l1.dims(), l2.dims())?;
        let x = contiguous(s1, l1, "input")?;
        let w = contiguous(s2, l2, "kernel")?;
        let shape = Shape::from((d.b, d.oc, d.oh, d.ow));
        if let Some(phases) = self.1.phases(&d) {
            return Ok((CpuStorage::F32(phases.forward(x, w)), shape));
        }
        let (k, l) = (d.k(), d.l());
        let mut out = vec![0f32; d.b * d.out_len()];
        for_each_sample(d.b, &mut out, d.out_len(), |i, o, threads| {
            with_scratch(|buf| {
                // Patch matrix [L, K], then the product as [L, OC] (column-major
                // [OC, L], the fast layout), transposed into NCHW.
                buf.resize(k * TILE + l * d.oc, 0.0);
                let (cols, out_lc) = buf.split_at_mut(k * TILE);
                let xi = &x[i * d.in_len()..(i + 1) * d.in_len()];
                for p0 in (0..l).step_by(TILE) {
                    let t = TILE.min(l - p0);
                    im2col(&d, xi, p0..p0 + t, cols);
                    let lhs = Mat { ptr: w.as_ptr(), rs: k as isize, cs: 1 };
                    let rhs = Mat { ptr: cols.as_ptr(), rs: 1, cs: k as isize };
                    matmul(d.oc, t, k, &mut out_lc[p0 * d.oc..(p0 + t) * d.oc], true, false, lhs, rhs, threads);
                }
                transpose_into(out_lc, l, d.oc, o);
            })
        });
        Ok((CpuStorage::F32(out), shape))
    }

    fn bwd(&self, x: &Tensor, w: &Tensor, _res: &Tensor, grad: &Tensor) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let grad = grad.contiguous()?;
        // The frames entering C1 are constants: skipping their gradient is the
        // single largest saving of this op over candle's conv2d.
        let dx = if x.track_op() {
            Some(w.apply_op2_no_bwd(&grad, &Conv2dInputGrad { geo: self.0, input: x.dims4()? })?)
        } else {
            None
        };
        let dw = x.apply_op3_no_bwd(w, &grad, &Conv2dKernelGrad(self.0, self.1))?;
        Ok((dx, Some(dw)))
    }
}

/// `(input, kernel, grad_out) -> grad_kernel`, summing per-sample products in sample order.
struct Conv2dKernelGrad(ConvGeometry, ConvRoute);

impl CustomOp3 for Conv2dKernelGrad {
    fn name(&self) -> &'static str {
        "conv2d-im2col-kernel-grad"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        _s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> Result<(CpuStorage, Shape)> {
        let d = Dims::new(self.0, l1.dims(), l2.dims())?;
        let x = contiguous(s1, l1, "input")?;
        let g = contiguous(s3, l3, "output gradient")?;
        if let Some(phases) = self.1.phases(&d) {
            return Ok((CpuStorage::F32(phases.kernel_grad(x, g)), l2.shape().clone()));
        }
        let (k, l) = (d.k(), d.l());
        let wlen = d.oc * k;
        let mut per_sample = vec![0f32; d.b * wlen];
        for_each_sample(d.b, &mut per_sample, wlen, |i, dw, threads| {
            with_scratch(|cols| {
                cols.resize(k * TILE, 0.0);
                let xi = &x[i * d.in_len()..(i + 1) * d.in_len()];
                for p0 in (0..l).step_by(TILE) {
                    let t = TILE.min(l - p0);
                    im2col(&d, xi, p0..p0 + t, cols);
                    // dW[oc, k] += g[oc, tile] * cols[tile, k]
                    let lhs = Mat { ptr: g[i * d.out_len() + p0..].as_ptr(), rs: l as isize, cs: 1 };
                    let rhs = Mat { ptr: cols.as_ptr(), rs: k as isize, cs: 1 };
                    matmul(d.oc, k, t, dw, false, p0 > 0, lhs, rhs, threads);
                }
            })
        });
        let mut dw = vec![0f32; wlen];
        for sample in per_sample.chunks(wlen) {
            dw.iter_mut().zip(sample).for_each(|(a, b)| *a += b);
        }
        Ok((CpuStorage::F32(dw), l2.shape().clone()))
    }
}

/// `(kernel, grad_out) -> grad_input`, via the column-matrix gradient and col2im.
struct Conv2dInputGrad {
    geo: ConvGeometry,
    input: (usize, usize, usize, usize),
}

impl CustomOp2 for Conv2dInputGrad {
    fn name(&self) -> &'static str {
        "conv2d-im2col-input-grad"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let (b, c, h, wd) = self.input;
        let d = Dims::new(self.geo, &[b, c, h, wd], l1.dims())?;
        let w = contiguous(s1, l1, "kernel")?;
        let g = contiguous(s2, l2, "output gradient")?;
        let (k, l) = (d.k(), d.l());
        let mut dx = vec![0f32; b * d.in_len()];
        for_each_sample(d.b, &mut dx, d.in_len(), |i, dxi, threads| {
            with_scratch(|cols| {
                cols.resize(k * l, 0.0);
                // dcols[l, k] = g^T[l, oc] * W[oc, k]
                let lhs = Mat { ptr: g[i * d.out_len()..].as_ptr(), rs: 1, cs: l as isize };
                let rhs = Mat { ptr: w.as_ptr(), rs: k as isize, cs: 1 };
                matmul(l, k, d.oc, cols, false, false, lhs, rhs, threads);
                col2im_add(&d, cols, dxi);
            })
        });
        Ok((CpuStorage::F32(dx), Shape::from(self.input)))
    }
}

/// `y[b, c, h, w] + bias[c]` for `y` `[B, C, H, W]`.
///
/// A custom op because candle's autograd reduces the bias gradient of a
/// broadcast add over dims (0, 2, 3) with a strided reduction that took 12% of
/// the whole training step (perf, 198x198); this one sums each channel's
/// contiguous planes.
pub fn add_channel_bias(y: &Tensor, bias: &Tensor) -> Result<Tensor> {
    y.contiguous()?.apply_op2(&bias.contiguous()?, ChannelBias)
}

struct ChannelBias;

impl CustomOp2 for ChannelBias {
    fn name(&self) -> &'static str {
        "add-channel-bias"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let y = contiguous(s1, l1, "input")?;
        let b = contiguous(s2, l2, "bias")?;
        let &[_, c, h, w] = l1.dims() else {
            candle_core::bail!("add_channel_bias: expected [B, C, H, W], got {:?}", l1.dims())
        };
        if b.len() != c {
            candle_core::bail!("add_channel_bias: {} biases for {c} channels", b.len())
        }
        let mut out = y.to_vec();
        for (i, plane) in out.chunks_mut(h * w).enumerate() {
            let bias = b[i % c];
            plane.iter_mut().for_each(|v| *v += bias);
        }
        Ok((CpuStorage::F32(out), l1.shape().clone()))
    }

    fn bwd(
        &self,
        _y: &Tensor,
        bias: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let db = grad.contiguous()?.apply_op1_no_bwd(&ChannelSum)?;
        Ok((Some(grad.clone()), Some(db.reshape(bias.shape())?)))
    }
}

/// `[B, C, H, W] -> [C]`: the sum of each channel over batch and plane, in a fixed order.
struct ChannelSum;

impl candle_core::CustomOp1 for ChannelSum {
    fn name(&self) -> &'static str {
        "channel-sum"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
        let g = contiguous(s, l, "gradient")?;
        let &[_, c, h, w] = l.dims() else {
            candle_core::bail!("channel_sum: expected [B, C, H, W], got {:?}", l.dims())
        };
        let mut sums = vec![0f32; c];
        for (i, plane) in g.chunks(h * w).enumerate() {
            sums[i % c] += plane.iter().sum::<f32>();
        }
        Ok((CpuStorage::F32(sums), Shape::from(c)))
    }
}

/// Convolution of `input` (`[B, C, H, W]`, f32, CPU) with `kernel` (`[OC, C, K, K]`), no bias.
pub fn conv2d_im2col(input: &Tensor, kernel: &Tensor, geo: ConvGeometry) -> Result<Tensor> {
    conv2d_by(input, kernel, geo, ConvRoute::Fastest)
}

/// [`conv2d_im2col`] on a chosen [`ConvRoute`].
pub fn conv2d_by(input: &Tensor, kernel: &Tensor, geo: ConvGeometry, route: ConvRoute) -> Result<Tensor> {
    input.contiguous()?.apply_op2(&kernel.contiguous()?, Conv2dIm2col(geo, route))
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    fn random(shape: &[usize], seed: u64) -> Tensor {
        // A small LCG: the test must not depend on candle's RNG.
        let n: usize = shape.iter().product();
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let v: Vec<f32> = (0..n)
            .map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
            })
            .collect();
        Tensor::from_vec(v, shape, &Device::Cpu).unwrap()
    }

    fn max_abs_diff(a: &Tensor, b: &Tensor) -> f32 {
        (a - b).unwrap().abs().unwrap().flatten_all().unwrap().max(0).unwrap().to_scalar::<f32>().unwrap()
    }

    /// Outputs and both gradients against candle's stock conv2d (whose conv
    /// gradients are right; only its max-pool backward is wrong).
    fn check_against_candle(input: &[usize], kernel: &[usize], stride: usize, padding: usize) {
        let x = Var::from_tensor(&random(input, 1)).unwrap();
        let w = Var::from_tensor(&random(kernel, 2)).unwrap();
        let geo = ConvGeometry { stride, padding };
        let ours = conv2d_im2col(x.as_tensor(), w.as_tensor(), geo).unwrap();
        let stock = x.as_tensor().conv2d(w.as_tensor(), padding, stride, 1, 1).unwrap();
        assert_eq!(ours.dims(), stock.dims());
        assert!(max_abs_diff(&ours, &stock) < 1e-4, "forward differs by {}", max_abs_diff(&ours, &stock));
        // A loss that weights each output differently, so every gradient entry is exercised.
        let weights = random(ours.dims(), 3);
        let g_ours = (&ours * &weights).unwrap().sum_all().unwrap().backward().unwrap();
        let g_stock = (&stock * &weights).unwrap().sum_all().unwrap().backward().unwrap();
        for (name, v) in [("input", &x), ("kernel", &w)] {
            let a = g_ours.get(v.as_tensor()).unwrap();
            let b = g_stock.get(v.as_tensor()).unwrap();
            let diff = max_abs_diff(a, b);
            assert!(diff < 1e-4, "{name} gradient differs by {diff}");
        }
    }

    #[test]
    fn matches_candle_conv2d_c1_geometry() {
        // C1 of the paper: 9x9, stride 3, padding 1, on 8 frames.
        check_against_candle(&[3, 8, 29, 29], &[16, 8, 9, 9], 3, 1);
    }

    #[test]
    fn c1_takes_the_phase_route_and_matches_candle_at_the_papers_size() {
        let d = Dims::new(ConvGeometry { stride: 3, padding: 1 }, &[2, 8, 198, 198], &[16, 8, 9, 9]).unwrap();
        assert!(Phases::of(&d).is_some(), "C1 must not write a patch matrix");
        check_against_candle(&[2, 8, 198, 198], &[16, 8, 9, 9], 3, 1);
    }

    /// The phase route and the patch matrix give C1's output and kernel
    /// gradient within f32 rounding of each other (they sum in other orders).
    #[test]
    fn both_routes_agree_on_c1() {
        let x = random(&[3, 8, 100, 100], 6);
        let w = Var::from_tensor(&random(&[16, 8, 9, 9], 7)).unwrap();
        let geo = ConvGeometry { stride: 3, padding: 1 };
        let weights = random(&[3, 16, 32, 32], 8);
        let run = |route| {
            let y = conv2d_by(&x, w.as_tensor(), geo, route).unwrap();
            let g = (&y * &weights).unwrap().sum_all().unwrap().backward().unwrap();
            (y, g.get(w.as_tensor()).unwrap().clone())
        };
        let ((y1, g1), (y2, g2)) = (run(ConvRoute::Fastest), run(ConvRoute::PatchMatrix));
        // Relative to the largest value: a sum of 648 products, rounded in f32.
        let largest = |t: &Tensor| t.abs().unwrap().flatten_all().unwrap().max(0).unwrap().to_scalar::<f32>().unwrap();
        let (ys, gs) = (largest(&y2), largest(&g2));
        assert!(max_abs_diff(&y1, &y2) < 1e-5 * ys, "outputs differ by {} of {ys}", max_abs_diff(&y1, &y2));
        assert!(max_abs_diff(&g1, &g2) < 1e-5 * gs, "kernel gradients differ by {} of {gs}", max_abs_diff(&g1, &g2));
        // And they do differ: the routes are two computations, not one.
        assert!(max_abs_diff(&y1, &y2) > 0.0);
    }

    #[test]
    fn the_phase_route_matches_candle_on_other_strides_paddings_and_odd_sides() {
        // Stride 2 with a 4x4 kernel, stride 3 without padding on a side that
        // leaves a remainder, stride 2 on an odd side. (Not a non-square
        // input: candle's own conv2d backward fails on one with a shape error.)
        check_against_candle(&[2, 3, 17, 17], &[5, 3, 4, 4], 2, 2);
        check_against_candle(&[1, 2, 31, 31], &[4, 2, 6, 6], 3, 0);
        check_against_candle(&[2, 2, 15, 15], &[3, 2, 4, 4], 2, 1);
        // The kernel gradient's dot products: C1's 9x9 at stride 3 with an odd
        // channel count and positions that leave a partial register (5 rows
        // of 7: 35), and a kernel 4 phases wide, which gemm computes instead.
        check_against_candle(&[2, 3, 20, 20], &[3, 3, 9, 9], 3, 1);
        check_against_candle(&[1, 2, 20, 20], &[1, 2, 9, 9], 3, 1);
        check_against_candle(&[1, 2, 20, 20], &[3, 2, 8, 8], 2, 0);
        let d = Dims::new(ConvGeometry { stride: 1, padding: 0 }, &[1, 16, 32, 32], &[32, 16, 5, 5]).unwrap();
        assert!(Phases::of(&d).is_none(), "stride 1 (C2, C3) stays on im2col");
    }

    #[test]
    fn matches_candle_conv2d_c2_geometry() {
        check_against_candle(&[2, 16, 16, 16], &[32, 16, 5, 5], 1, 0);
    }

    #[test]
    fn matches_candle_conv2d_over_several_tiles() {
        // 68x68 = 4624 output positions: five tiles, the last one partial.
        check_against_candle(&[2, 2, 70, 70], &[3, 2, 3, 3], 1, 0);
    }

    #[test]
    fn matches_candle_conv2d_single_sample_and_odd_sizes() {
        check_against_candle(&[1, 3, 13, 11], &[4, 3, 5, 5], 2, 2);
        check_against_candle(&[1, 2, 7, 7], &[3, 2, 3, 3], 1, 1);
    }

    #[test]
    fn channel_bias_matches_broadcast_add_and_its_gradient() {
        let y = Var::from_tensor(&random(&[3, 4, 5, 6], 8)).unwrap();
        let b = Var::from_tensor(&random(&[4], 9)).unwrap();
        let ours = add_channel_bias(y.as_tensor(), b.as_tensor()).unwrap();
        let stock = y.as_tensor().broadcast_add(&b.as_tensor().reshape((1, 4, 1, 1)).unwrap()).unwrap();
        assert!(max_abs_diff(&ours, &stock) < 1e-6);
        let weights = random(&[3, 4, 5, 6], 10);
        let g1 = (&ours * &weights).unwrap().sum_all().unwrap().backward().unwrap();
        let g2 = (&stock * &weights).unwrap().sum_all().unwrap().backward().unwrap();
        for v in [&y, &b] {
            assert!(max_abs_diff(g1.get(v.as_tensor()).unwrap(), g2.get(v.as_tensor()).unwrap()) < 1e-4);
        }
    }

    #[test]
    fn skips_the_gradient_of_a_constant_input() {
        let x = random(&[2, 2, 9, 9], 4);
        let w = Var::from_tensor(&random(&[3, 2, 3, 3], 5)).unwrap();
        let y = conv2d_im2col(&x, w.as_tensor(), ConvGeometry { stride: 1, padding: 0 }).unwrap();
        let grads = y.sum_all().unwrap().backward().unwrap();
        assert!(grads.get(&x).is_none());
        assert!(grads.get(w.as_tensor()).is_some());
    }

    #[test]
    fn output_side_follows_the_formula() {
        let c1 = ConvGeometry { stride: 3, padding: 1 };
        assert_eq!(c1.output_side(198, 9), Some(64));
        assert_eq!(ConvGeometry { stride: 1, padding: 0 }.output_side(4, 5), None);
    }
}
