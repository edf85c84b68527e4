//! Our CPU kernels at the machine's vector width, chosen at run time.
//!
//! The workspace builds for plain x86-64, so code of our own (im2col and
//! col2im, C1's phase split, max-pooling) compiled to SSE2: perf showed
//! C1's split gathering one value at a time (`movss` + `unpcklps`), 13% of
//! the candle training step. gemm dispatches its own kernels at run time;
//! [`simd_kernel!`] does the same for ours, through the `multiversion`
//! crate: each function wrapped in it is compiled for AVX-512 (with the
//! extensions Ice Lake added, which `multiversion` requires), for AVX2 with
//! FMA and for the baseline, and the first the CPU has is called. The
//! arithmetic is the same in every version (no fused multiply-add is
//! introduced where the source has none; these kernels only move, compare
//! and add values), so results do not depend on the machine.

/// Wraps a free function so that it is compiled per vector width and
/// dispatched at run time (see the module). The one place the widths are named.
macro_rules! simd_kernel {
    ($(#[$meta:meta])* $vis:vis fn $name:ident $($rest:tt)*) => {
        $(#[$meta])*
        // The dispatcher multiversion writes compares feature sets that can be
        // equal after its own expansion; that is its code, not a mistake here.
        #[allow(clippy::ifs_same_cond)]
        #[multiversion::multiversion(targets(
            "x86_64+avx512f+avx512bw+avx512vl+avx512dq",
            "x86_64+avx2+fma",
        ))]
        $vis fn $name $($rest)*
    };
}

pub(crate) use simd_kernel;

simd_kernel! {
/// Which version [`simd_kernel!`] picks on this CPU: `avx512` (which
/// `multiversion` takes only with Ice Lake's AVX-512 extensions, since
/// earlier AVX-512 CPUs slow their clocks for it), `avx2` or `baseline`.
pub fn kernel_width() -> &'static str {
    if multiversion::target::target_cfg_f!(target_feature = "avx512f") {
        "avx512"
    } else if multiversion::target::target_cfg_f!(target_feature = "avx2") {
        "avx2"
    } else {
        "baseline"
    }
}
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_width_named_is_one_the_cpu_has() {
        let width = super::kernel_width();
        #[cfg(target_arch = "x86_64")]
        match width {
            "avx512" => assert!(std::arch::is_x86_feature_detected!("avx512f")),
            "avx2" => assert!(std::arch::is_x86_feature_detected!("avx2")),
            other => assert_eq!(other, "baseline"),
        }
        eprintln!("kernels compiled for {width}");
    }
}
