//! C1 at the paper's size, alone, on both routes (the phase route the nets
//! use, and the im2col patch matrix it replaced): forward and kernel gradient
//! of a minibatch of 25 (the learner) and a forward of one state (the actor),
//! the fastest of `--reps` runs each, so that one layer's change is measured
//! apart from the noise of a whole training step.
//!
//! ```text
//! cargo bench -p hri-common --bench c1 -- [--reps 20] [--batch 25]
//! ```

use candle_core::{Device, Tensor, Var};
use hri_common::model::arch::{C1_FILTERS, C1_GEOMETRY, C1_KERNEL, PAPER_FRAME_SIZE};
use hri_common::model::conv::{conv2d_by, gemm_kernels, ConvRoute};
use hri_common::FRAMES_PER_STATE;
use std::time::Instant;

fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse().unwrap_or_else(|_| panic!("{name} takes a number, got {v:?}")))
        .unwrap_or(default)
}

fn fastest_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1000.0
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    hri_common::model::threads::one_elementwise_thread();
    let reps = arg("--reps", 20);
    let batch = arg("--batch", 25);
    let s = PAPER_FRAME_SIZE;
    let input = |b: usize| {
        let v: Vec<f32> = (0..b * FRAMES_PER_STATE * s * s).map(|i| ((i * 2654435761) % 255) as f32 / 255.0).collect();
        Tensor::from_vec(v, (b, FRAMES_PER_STATE, s, s), &Device::Cpu).unwrap()
    };
    let w = Var::from_tensor(
        &Tensor::randn(0f32, 0.05, (C1_FILTERS, FRAMES_PER_STATE, C1_KERNEL, C1_KERNEL), &Device::Cpu).unwrap(),
    )
    .unwrap();
    let x = input(batch);
    let x1 = input(1);
    println!("gemm kernels          {}", gemm_kernels());
    println!("own kernels           {}", hri_common::model::simd::kernel_width());
    for (name, route) in [("phases", ConvRoute::Fastest), ("patch matrix", ConvRoute::PatchMatrix)] {
        let conv = |x: &Tensor| conv2d_by(x, w.as_tensor(), C1_GEOMETRY, route).unwrap();
        let fwd = fastest_ms(reps, || {
            conv(&x);
        });
        let fwd_bwd = fastest_ms(reps, || {
            conv(&x).sum_all().unwrap().backward().unwrap();
        });
        let one = fastest_ms(reps, || {
            conv(&x1);
        });
        println!("{name:<13} C1 forward, batch {batch}: {fwd:6.2} ms   forward + kernel gradient: {fwd_bwd:6.2} ms   forward, batch 1: {one:5.2} ms");
    }
}
