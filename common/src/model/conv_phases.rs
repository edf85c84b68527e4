//! A strided convolution as a stride-1 convolution of its input's phases,
//! computed without a patch matrix: C1's route.
//!
//! Why: C1 (9x9, stride 3) lowered to im2col writes a `[4096, 648]` patch
//! matrix per sample, 10.6 MB for 1.25 MB of input, and does so nine times a
//! transition (Pnet's forward, backward and reward pass, both target nets,
//! both Qnet streams' forward and backward). Profiled at 198x198 that copy
//! took 43% of the candle training step, one store instruction most of it: the
//! step was bound by writing the patch matrix, not by the arithmetic.
//!
//! How: when the stride `s` divides the kernel side `k`, write each kernel
//! offset as `ky = s*a + ry` (and `kx = s*b + rx`), `a, b < k/s`, `ry, rx < s`.
//! Then
//!
//! ```text
//! out[o][y][x] = Σ_{c,ky,kx} W[o][c][ky][kx] · xpad[c][s*y + ky][s*x + kx]
//!              = Σ_{a,b} Σ_q  W_ab[o][q] · P[q][y + a][x + b]
//! ```
//!
//! with the phases `P[(c, ry, rx)][i][j] = xpad[c][s*i + ry][s*j + rx]` (the
//! input rearranged once, 1x its size) and `W_ab[o][(c, ry, rx)] =
//! W[o][c][s*a + ry][s*b + rx]`. Laid out with rows `PW` wide, the phases
//! shifted by `(a, b)` are one contiguous view starting at `a*PW + b`, so the
//! convolution is `(k/s)²` GEMMs (9 for C1, each `k = C·s² = 72` deep) that
//! accumulate into the output, computed on `PW = OW + k/s - 1` columns of
//! which the last `k/s - 1` per row are dropped (3% more arithmetic at
//! 198x198). The kernel gradient is the same 9 products transposed, computed
//! as register dot products for `k/s` of 2 or 3 ([`phase_grad`]) and by gemm
//! otherwise. The sums run in another order than im2col's, so results differ
//! from it by f32 rounding only (the tests hold both to candle's own
//! convolution); the order is fixed, so a result does not depend on threads.
//!
//! The input gradient stays on the im2col route: C1's input is the frames,
//! whose gradient nothing needs.

use super::conv::{for_each_sample, matmul, with_scratch, Dims, Mat};
use super::simd::simd_kernel;
use rayon::prelude::*;

simd_kernel! {
/// [`Phases::split`], compiled per vector width ([`super::simd`]).
fn split_phases(p: &Phases, x: &[f32], phases: &mut [f32]) {
    let (d, s, pw) = (&p.d, p.d.stride, p.pw);
    let plane = p.plane();
    // Phase column j of phase rx reads input column s*j + rx - pad; for j
    // in `inner` every rx is inside the input, so no check is needed there.
    let start = d.pad.div_ceil(s).min(pw);
    let inner = start..((d.w + d.pad) / s).clamp(start, pw);
    for c in 0..d.c {
        let input = &x[c * d.h * d.w..(c + 1) * d.h * d.w];
        for ry in 0..s {
            for i in 0..p.ph {
                // Phase rx's row i starts at rows + rx * plane.
                let rows = (c * s + ry) * s * plane + i * pw;
                let iy = (s * i + ry) as isize - d.pad as isize;
                if iy < 0 || iy as usize >= d.h {
                    for rx in 0..s {
                        phases[rows + rx * plane..][..pw].fill(0.0);
                    }
                    continue;
                }
                let in_row = &input[iy as usize * d.w..(iy as usize + 1) * d.w];
                for j in (0..inner.start).chain(inner.end..pw) {
                    for rx in 0..s {
                        let ix = (s * j + rx) as isize - d.pad as isize;
                        let v = if ix >= 0 && (ix as usize) < d.w { in_row[ix as usize] } else { 0.0 };
                        phases[rows + rx * plane + j] = v;
                    }
                }
                let src = &in_row[s * inner.start - d.pad..];
                deal(s, src, &mut phases[rows..], plane, inner.clone());
            }
        }
    }
}
}

/// Deals an input row out to its `s` phase rows: `phase rx`'s columns
/// `cols` get `src[s*j + rx]` (`j` counted from `cols.start`), where phase
/// `rx`'s row starts `rx * plane` into `rows`.
///
/// For the strides the nets use (C1's 3, and 2) all `s` rows are written
/// in one loop over `[f32; s]` chunks, without bounds checks, which the
/// compiler vectorises as interleaved loads. A loop per phase row, reading
/// every `s`th value, compiled to gathers (`vgatherqps`) and indexed loops to
/// scalar stores, and the split took 11-18% of the candle training step.
#[inline(always)]
fn deal(s: usize, src: &[f32], rows: &mut [f32], plane: usize, cols: std::ops::Range<usize>) {
    let n = cols.len();
    let rows = &mut rows[cols.start..];
    match s {
        3 => {
            let (r0, rest) = rows.split_at_mut(plane);
            let (r1, r2) = rest.split_at_mut(plane);
            let (values, _) = src.as_chunks::<3>();
            for (((a, b), c), v) in r0[..n].iter_mut().zip(&mut r1[..n]).zip(&mut r2[..n]).zip(values) {
                (*a, *b, *c) = (v[0], v[1], v[2]);
            }
        }
        2 => {
            let (r0, r1) = rows.split_at_mut(plane);
            let (values, _) = src.as_chunks::<2>();
            for ((a, b), v) in r0[..n].iter_mut().zip(&mut r1[..n]).zip(values) {
                (*a, *b) = (v[0], v[1]);
            }
        }
        _ => {
            for rx in 0..s {
                let dst = &mut rows[rx * plane..][..n];
                for (d, chunk) in dst.iter_mut().zip(src.chunks_exact(s)) {
                    *d = chunk[rx];
                }
            }
        }
    }
}

/// One phase channel's share of the kernel gradient: `out[a][b][oc] =
/// Σ_p gpad[oc][p] · ph[p + a*PW + b]` for `kb` 2 or 3, `ph` the channel's
/// plane, `gpad` the output gradient on the padded-width grid `[OC, n]`.
///
/// Why not gemm: as `kb²` GEMMs of `[Q, n] x [n, OC]`, gemm packs both
/// operands again for every shift (nine times the phases, nine times the
/// gradient) and its 72-row tiles fit neither its AVX-512 kernels' 48 nor
/// 96 rows; C1's kernel gradient took about 1 ms a sample, several times
/// its arithmetic at this machine's width. Here each position's 2 gradient
/// rows and `kb²` shifted phase values are loaded once and meet in
/// `2·kb²` register accumulators (18 for C1), summed across lanes at the
/// end. The registers are `pulp`'s, at the widest width the CPU has, chosen
/// at run time; products and sums are separate operations (not fused), so
/// one width always gives the same numbers, and widths differ from each
/// other by the order of the lane sums only.
fn phase_grad(p: &Phases, ph: &[f32], gpad: &[f32], out: &mut [f32]) {
    let (n, oc) = (p.positions(), p.d.oc);
    let arch = pulp::Arch::new();
    let mut o = 0;
    while o < oc {
        let width = if o + 2 <= oc { 2 } else { 1 };
        let rows = |t: usize| &gpad[(o + t) * n..][..n];
        let at = |t: usize, a: usize, b: usize| (a * p.kb + b) * oc + o + t;
        let pw = p.pw;
        match (p.kb, width) {
            (3, 2) => store(arch.dispatch(GradTile::<3, 2> { ph, rows: [rows(0), rows(1)], pw }), at, out),
            (3, _) => store(arch.dispatch(GradTile::<3, 1> { ph, rows: [rows(0)], pw }), at, out),
            (2, 2) => store(arch.dispatch(GradTile::<2, 2> { ph, rows: [rows(0), rows(1)], pw }), at, out),
            (2, _) => store(arch.dispatch(GradTile::<2, 1> { ph, rows: [rows(0)], pw }), at, out),
            (kb, _) => unreachable!("kernel_grad sends only k/s of 2 or 3 here, not {kb}"),
        }
        o += width;
    }
}

fn store<const KB: usize, const OT: usize>(
    sums: [[[f32; KB]; KB]; OT],
    at: impl Fn(usize, usize, usize) -> usize,
    out: &mut [f32],
) {
    for (t, sums_t) in sums.iter().enumerate() {
        for (a, row) in sums_t.iter().enumerate() {
            for (b, v) in row.iter().enumerate() {
                out[at(t, a, b)] = *v;
            }
        }
    }
}

/// The dot products of `OT` gradient rows with the `KB²` shifted views of one phase plane.
struct GradTile<'a, const KB: usize, const OT: usize> {
    ph: &'a [f32],
    rows: [&'a [f32]; OT],
    pw: usize,
}

impl<const KB: usize, const OT: usize> pulp::WithSimd for GradTile<'_, KB, OT> {
    type Output = [[[f32; KB]; KB]; OT];

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> Self::Output {
        let GradTile { ph, rows, pw } = self;
        let n = rows[0].len();
        let lanes = std::mem::size_of::<S::f32s>() / std::mem::size_of::<f32>();
        // Every read stays inside the plane: the last shifted view ends at
        // n - 1 + (KB - 1) * (PW + 1), before PH * PW (PH = OH + KB).
        assert!(n + (KB - 1) * (pw + 1) <= ph.len(), "phase plane too short for its shifted views");
        // Base pointers of the gradient rows and the KB² shifted views, so
        // that the loop's addresses are pointer offsets: index arithmetic
        // there is overflow-checked in the dev profile and costs more than
        // the products.
        let g_at: [*const f32; OT] = std::array::from_fn(|t| rows[t].as_ptr());
        let x_at: [[*const f32; KB]; KB] = std::array::from_fn(|a| std::array::from_fn(|b| ph[a * pw + b..].as_ptr()));
        // A register is plain f32 lanes, aligned as one f32 (checked at
        // compile time), so it is read in place, without read_unaligned:
        // the dev profile's checks on that copy cost more than the products.
        const { assert!(std::mem::align_of::<S::f32s>() <= std::mem::align_of::<f32>()) };
        // SAFETY: only called with p + lanes <= full <= n, so every read lies
        // inside its row (n long) or the plane (by the assert above).
        let load = |base: *const f32, p: usize| unsafe { *(base.wrapping_add(p) as *const S::f32s) };
        let mut acc = [[[simd.splat_f32s(0.0); KB]; KB]; OT];
        let full = n / lanes * lanes;
        let mut p = 0;
        while p < full {
            let g: [S::f32s; OT] = std::array::from_fn(|t| load(g_at[t], p));
            for a in 0..KB {
                for b in 0..KB {
                    let x = load(x_at[a][b], p);
                    for t in 0..OT {
                        acc[t][a][b] = simd.add_f32s(acc[t][a][b], simd.mul_f32s(g[t], x));
                    }
                }
            }
            p += lanes;
        }
        let mut sums = [[[0f32; KB]; KB]; OT];
        for t in 0..OT {
            for a in 0..KB {
                for b in 0..KB {
                    // The last positions, fewer than a register, one at a time.
                    let tail: f32 = (full..n).map(|p| rows[t][p] * ph[p + a * pw + b]).sum();
                    sums[t][a][b] = simd.reduce_sum_f32s(acc[t][a][b]) + tail;
                }
            }
        }
        sums
    }
}

/// The shapes of the phase route for one call, or `None` where it does not apply.
#[derive(Debug, Clone, Copy)]
pub(super) struct Phases {
    d: Dims,
    /// Kernel side in phase units, `k / s`.
    kb: usize,
    /// Phase channels, `C * s * s`.
    q: usize,
    /// Rows and row width of the phase images: `PH = OH + kb` (one zero row
    /// spare so the last shifted view stays inside), `PW = OW + kb - 1`.
    ph: usize,
    pw: usize,
}

impl Phases {
    /// Applies where the stride is above 1 and divides a square kernel: C1.
    pub(super) fn of(d: &Dims) -> Option<Phases> {
        let s = d.stride;
        if s < 2 || d.kh != d.kw || d.kh % s != 0 {
            return None;
        }
        let kb = d.kh / s;
        Some(Phases { d: *d, kb, q: d.c * s * s, ph: d.oh + kb, pw: d.ow + kb - 1 })
    }

    fn plane(&self) -> usize {
        self.ph * self.pw
    }

    /// Output positions on the padded-width grid: `OH * PW`.
    fn positions(&self) -> usize {
        self.d.oh * self.pw
    }

    /// Rearranges one sample `x` (`[C, H, W]`) into its phases `[Q, PH, PW]` (zero outside the input).
    ///
    /// Each padded input row `s*i + ry` is read once, front to back, and
    /// dealt out to the `s` phase rows `(ry, rx)` of row `i`.
    fn split(&self, x: &[f32], phases: &mut [f32]) {
        split_phases(self, x, phases)
    }

    /// The kernel `[OC, C, K, K]` as `kb²` matrices `W_ab` `[OC, Q]`, in (a, b) order.
    fn pack_kernel(&self, w: &[f32]) -> Vec<f32> {
        let (d, s, kb, q) = (&self.d, self.d.stride, self.kb, self.q);
        let mut packed = vec![0f32; kb * kb * d.oc * q];
        for a in 0..kb {
            for b in 0..kb {
                let block = &mut packed[(a * kb + b) * d.oc * q..][..d.oc * q];
                for o in 0..d.oc {
                    for c in 0..d.c {
                        for ry in 0..s {
                            for rx in 0..s {
                                let (ky, kx) = (s * a + ry, s * b + rx);
                                block[o * q + (c * s + ry) * s + rx] = w[((o * d.c + c) * d.kh + ky) * d.kw + kx];
                            }
                        }
                    }
                }
            }
        }
        packed
    }

    /// The `[OC, Q]` blocks of a gradient packed like [`Phases::pack_kernel`], added into `dw` `[OC, C, K, K]`.
    fn unpack_kernel_add(&self, packed: &[f32], dw: &mut [f32]) {
        let (d, s, kb, q) = (&self.d, self.d.stride, self.kb, self.q);
        for a in 0..kb {
            for b in 0..kb {
                let block = &packed[(a * kb + b) * d.oc * q..][..d.oc * q];
                for o in 0..d.oc {
                    for c in 0..d.c {
                        for ry in 0..s {
                            for rx in 0..s {
                                let (ky, kx) = (s * a + ry, s * b + rx);
                                dw[((o * d.c + c) * d.kh + ky) * d.kw + kx] += block[o * q + (c * s + ry) * s + rx];
                            }
                        }
                    }
                }
            }
        }
    }

    /// Forward: `x` `[B, C, H, W]` and kernel `w` → `[B, OC, OH, OW]`.
    pub(super) fn forward(&self, x: &[f32], w: &[f32]) -> Vec<f32> {
        let d = &self.d;
        let packed = self.pack_kernel(w);
        let (plane, n, q, kb) = (self.plane(), self.positions(), self.q, self.kb);
        let mut out = vec![0f32; d.b * d.out_len()];
        for_each_sample(d.b, &mut out, d.out_len(), |i, o, threads| {
            with_scratch(|buf| {
                buf.resize(q * plane + n * d.oc, 0.0);
                let (phases, acc) = buf.split_at_mut(q * plane);
                self.split(&x[i * d.in_len()..(i + 1) * d.in_len()], phases);
                // acc[oc][p] accumulates the kb² shifted products, as the
                // column-major [n, OC] = phases^T [n, Q] x W_ab^T [Q, OC]: the
                // positions are gemm's m, contiguous in the phases, so gemm's
                // widest kernels run over them (with OC = 16 as m, only its
                // one-vector kernel could, at a fraction of the speed).
                for a in 0..kb {
                    for b in 0..kb {
                        let block = (a * kb + b) * d.oc * q;
                        let lhs = Mat { ptr: phases[a * self.pw + b..].as_ptr(), rs: 1, cs: plane as isize };
                        let rhs = Mat { ptr: packed[block..].as_ptr(), rs: 1, cs: q as isize };
                        matmul(n, d.oc, q, acc, true, a + b > 0, lhs, rhs, threads);
                    }
                }
                // NCHW, dropping each row's kb - 1 spare columns.
                for oc in 0..d.oc {
                    for y in 0..d.oh {
                        let src = &acc[oc * n + y * self.pw..][..d.ow];
                        o[(oc * d.oh + y) * d.ow..][..d.ow].copy_from_slice(src);
                    }
                }
            })
        });
        out
    }

    /// Kernel gradient: `x` `[B, C, H, W]` and output gradient `g` `[B, OC, OH, OW]` → `[OC, C, K, K]`,
    /// summed over samples in sample order.
    pub(super) fn kernel_grad(&self, x: &[f32], g: &[f32]) -> Vec<f32> {
        let d = &self.d;
        let (plane, n, q, kb) = (self.plane(), self.positions(), self.q, self.kb);
        let packed_len = kb * kb * d.oc * q;
        let mut per_sample = vec![0f32; d.b * packed_len];
        for_each_sample(d.b, &mut per_sample, packed_len, |i, dw, threads| {
            with_scratch(|buf| {
                buf.resize(q * plane + d.oc * n, 0.0);
                let (phases, gpad) = buf.split_at_mut(q * plane);
                self.split(&x[i * d.in_len()..(i + 1) * d.in_len()], phases);
                // The output gradient on the padded-width grid [OC, n], zero in the spare columns.
                let gi = &g[i * d.out_len()..(i + 1) * d.out_len()];
                for oc in 0..d.oc {
                    for y in 0..d.oh {
                        let row = &mut gpad[oc * n + y * self.pw..][..self.pw];
                        row[..d.ow].copy_from_slice(&gi[(oc * d.oh + y) * d.ow..][..d.ow]);
                        row[d.ow..].fill(0.0);
                    }
                }
                if !matches!(kb, 2 | 3) {
                    // dW_ab[oc][q] = Σ_p gpad[oc][p] · phases[q][p + a*PW + b]
                    for a in 0..kb {
                        for b in 0..kb {
                            let block = &mut dw[(a * kb + b) * d.oc * q..][..d.oc * q];
                            // As dW_ab^T [Q, OC] = phases [Q, n] x gpad^T [n, OC], column-major.
                            let lhs = Mat { ptr: phases[a * self.pw + b..].as_ptr(), rs: plane as isize, cs: 1 };
                            let rhs = Mat { ptr: gpad.as_ptr(), rs: 1, cs: n as isize };
                            matmul(q, d.oc, n, block, true, false, lhs, rhs, threads);
                        }
                    }
                    return;
                }
                // The kernel sides the nets use: as dot products over the
                // positions, one phase channel at a time ([`phase_grad`]).
                let per_q = kb * kb * d.oc;
                let mut by_q = vec![0f32; q * per_q];
                let one = |(qi, out): (usize, &mut [f32])| phase_grad(self, &phases[qi * plane..][..plane], gpad, out);
                if threads {
                    by_q.par_chunks_mut(per_q).enumerate().for_each(one);
                } else {
                    by_q.chunks_mut(per_q).enumerate().for_each(one);
                }
                for (qi, grads) in by_q.chunks(per_q).enumerate() {
                    for (ab_o, v) in grads.iter().enumerate() {
                        // grads is [ab][oc]; the packed block is [ab][oc][q].
                        dw[ab_o * q + qi] = *v;
                    }
                }
            })
        });
        let mut dw = vec![0f32; d.oc * d.k()];
        for sample in per_sample.chunks(packed_len) {
            self.unpack_kernel_add(sample, &mut dw);
        }
        dw
    }
}
