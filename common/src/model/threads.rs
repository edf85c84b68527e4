//! How the candle nets use the CPU's threads.
//!
//! The convolutions split their work over rayon's pool (one thread a core).
//! candle 0.11 also runs element-wise ops of 64K elements or more (ReLU and
//! the like on C1's outputs) on a second pool of its own, sized by
//! `CANDLE_NUM_THREADS`, whose workers spin 25,000 times before they sleep.
//! On this project's 2-core machine the two pools took turns at the cores:
//! profiled at batch 1, a quarter of the actor's step was candle's workers
//! spinning and its caller waiting for them. With that pool at one thread
//! the element-wise ops run on the calling thread: the actor's fused step
//! at 198x198 went from p50 5.00 to 3.31 ms in one pair of runs, and the
//! learner's step did not change (BENCHMARKS.md, "candle's element-wise pool").

/// The environment variable candle reads, once, when it first needs its pool.
pub const CANDLE_NUM_THREADS: &str = "CANDLE_NUM_THREADS";

/// Gives candle's element-wise pool one thread unless `CANDLE_NUM_THREADS`
/// is set already. Call at the start of `main`, before any thread is started
/// and before the first tensor op (candle reads the variable once).
pub fn one_elementwise_thread() {
    if std::env::var_os(CANDLE_NUM_THREADS).is_none() {
        // Sound here: called before the process starts a thread (see above).
        std::env::set_var(CANDLE_NUM_THREADS, "1");
    }
}
