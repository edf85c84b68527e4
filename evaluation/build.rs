//! The rpath to libtorch for `hri-report` and `hri-frame-ceiling` built with
//! `--features tch`, and for this package's tests (the stronger reader's);
//! see learner/build.rs for why.
fn main() {
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
    if let Ok(dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
