//! 2x2 max-pooling with stride 2 (floor mode), with a correct gradient.
//!
//! candle 0.11's `max_pool2d` backward scales the gradient of a 2x2 window's
//! maximum by 1/4 (docs/design.md §11.1): through the three pools of the paper's trunk
//! the convolution gradients came out 1/4, 1/16 and 1/64 of their true value.
//! This op routes the whole gradient to the window's maximum, as PyTorch and
//! torch7 do; on ties the first maximum in row-major order wins (as PyTorch).

use super::simd::simd_kernel;
use candle_core::{CpuStorage, CustomOp1, CustomOp2, Layout, Result, Shape, Tensor};
use rayon::prelude::*;

const WINDOW: usize = 2;

fn dims(l: &Layout) -> Result<(usize, usize, usize, usize)> {
    match *l.dims() {
        [b, c, h, w] if h >= WINDOW && w >= WINDOW => Ok((b, c, h, w)),
        _ => candle_core::bail!("max_pool_2x2: expected [B, C, H>=2, W>=2], got {:?}", l.dims()),
    }
}

fn contiguous<'a>(s: &'a CpuStorage, l: &Layout) -> Result<&'a [f32]> {
    let data = s.as_slice::<f32>()?;
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&data[a..b]),
        None => candle_core::bail!("max_pool_2x2: input must be contiguous"),
    }
}

/// Index into the `[H, W]` plane of the maximum of output cell (oy, ox).
#[inline(always)]
fn argmax(plane: &[f32], w: usize, oy: usize, ox: usize) -> usize {
    let (y, x) = (oy * WINDOW, ox * WINDOW);
    let mut best = y * w + x;
    for (dy, dx) in [(0, 1), (1, 0), (1, 1)] {
        let i = (y + dy) * w + x + dx;
        // Strictly greater: the first maximum keeps the gradient.
        if plane[i] > plane[best] {
            best = i;
        }
    }
    best
}

simd_kernel! {
/// One `[H, W]` plane's window maxima into `out` (`[OH, OW]`).
///
/// The same comparisons as [`argmax`], in its order, written over the two
/// input rows as `[f32; 2]` pairs so that they vectorise.
fn pool_plane(plane: &[f32], w: usize, oh: usize, ow: usize, out: &mut [f32]) {
    for (oy, o) in out.chunks_exact_mut(ow).enumerate().take(oh) {
        let y = oy * WINDOW;
        let (top, _) = plane[y * w..][..WINDOW * ow].as_chunks::<WINDOW>();
        let (bottom, _) = plane[(y + 1) * w..][..WINDOW * ow].as_chunks::<WINDOW>();
        for ((o, t), b) in o.iter_mut().zip(top).zip(bottom) {
            let mut m = t[0];
            for v in [t[1], b[0], b[1]] {
                if v > m {
                    m = v;
                }
            }
            *o = m;
        }
    }
}
}

simd_kernel! {
/// One plane's output gradient `g` (`[OH, OW]`) added to its windows' maxima in `dplane`.
fn route_plane_grad(plane: &[f32], w: usize, oh: usize, ow: usize, g: &[f32], dplane: &mut [f32]) {
    for oy in 0..oh {
        for ox in 0..ow {
            dplane[argmax(plane, w, oy, ox)] += g[oy * ow + ox];
        }
    }
}
}

struct MaxPool2x2;

impl CustomOp1 for MaxPool2x2 {
    fn name(&self) -> &'static str {
        "max-pool-2x2"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
        let (b, c, h, w) = dims(l)?;
        let x = contiguous(s, l)?;
        let (oh, ow) = (h / WINDOW, w / WINDOW);
        let mut out = vec![0f32; b * c * oh * ow];
        out.par_chunks_mut(oh * ow).zip(x.par_chunks(h * w)).for_each(|(o, plane)| pool_plane(plane, w, oh, ow, o));
        Ok((CpuStorage::F32(out), Shape::from((b, c, oh, ow))))
    }

    fn bwd(&self, arg: &Tensor, _res: &Tensor, grad: &Tensor) -> Result<Option<Tensor>> {
        Ok(Some(arg.contiguous()?.apply_op2_no_bwd(&grad.contiguous()?, &MaxPool2x2Grad)?))
    }
}

/// `(input, grad_out) -> grad_input`: each output gradient goes to its window's maximum.
struct MaxPool2x2Grad;

impl CustomOp2 for MaxPool2x2Grad {
    fn name(&self) -> &'static str {
        "max-pool-2x2-grad"
    }

    fn cpu_fwd(&self, s1: &CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<(CpuStorage, Shape)> {
        let (b, c, h, w) = dims(l1)?;
        let x = contiguous(s1, l1)?;
        let g = contiguous(s2, l2)?;
        let (oh, ow) = (h / WINDOW, w / WINDOW);
        if g.len() != b * c * oh * ow {
            candle_core::bail!("max_pool_2x2 backward: gradient has {} values, expected {}", g.len(), b * c * oh * ow)
        }
        let mut dx = vec![0f32; x.len()];
        dx.par_chunks_mut(h * w)
            .zip(x.par_chunks(h * w))
            .zip(g.par_chunks(oh * ow))
            .for_each(|((dplane, plane), gplane)| route_plane_grad(plane, w, oh, ow, gplane, dplane));
        Ok((CpuStorage::F32(dx), l1.shape().clone()))
    }
}

/// Max-pooling over 2x2 windows with stride 2 of `x` (`[B, C, H, W]`); odd edges are dropped.
pub fn max_pool_2x2(x: &Tensor) -> Result<Tensor> {
    x.contiguous()?.apply_op1(MaxPool2x2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    #[test]
    fn forward_takes_window_maxima_and_drops_odd_edges() {
        #[rustfmt::skip]
        let x = Tensor::from_vec(Vec::<f32>::from([
            1., 2., 0., 9., 7.,
            3., 4., 5., 1., 7.,
            8., 0., 6., 6., 7.,
        ]), (1, 1, 3, 5), &Device::Cpu).unwrap();
        let y = max_pool_2x2(&x).unwrap();
        assert_eq!(y.dims(), &[1, 1, 1, 2]);
        assert_eq!(y.flatten_all().unwrap().to_vec1::<f32>().unwrap(), vec![4., 9.]);
    }

    /// The reference gradient, computed by hand: each window's maximum gets the
    /// whole upstream gradient (PyTorch gives [0, 0, 0, 1] for a one-hot max;
    /// candle's own op gives [0, 0, 0, 0.25]).
    #[test]
    fn gradient_goes_whole_to_the_maximum() {
        #[rustfmt::skip]
        let x = Var::from_vec(Vec::<f32>::from([
            1., 2., 0., 9.,
            3., 4., 5., 1.,
            0., 0., 2., 2.,
            0., 7., 2., 2.,
        ]), (1, 1, 4, 4), &Device::Cpu).unwrap();
        let y = max_pool_2x2(x.as_tensor()).unwrap();
        let up = Tensor::from_vec(vec![10f32, 20., 30., 40.], (1, 1, 2, 2), &Device::Cpu).unwrap();
        let grads = (&y * &up).unwrap().sum_all().unwrap().backward().unwrap();
        let g = grads.get(x.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        #[rustfmt::skip]
        let expected = vec![
            0., 0., 0., 20.,
            0., 10., 0., 0.,
            0., 0., 40., 0.,   // tie among 2s: the first one (row-major) wins
            0., 30., 0., 0.,
        ];
        assert_eq!(g, expected);
    }

    #[test]
    fn refuses_inputs_smaller_than_the_window() {
        let x = Tensor::zeros((1, 1, 1, 4), candle_core::DType::F32, &Device::Cpu).unwrap();
        assert!(max_pool_2x2(&x).is_err());
    }
}
