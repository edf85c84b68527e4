//! With the `tch` feature, torch-sys reports where libtorch's shared libraries
//! are (`DEP_TCH_LIBTORCH_LIB`, from the PyTorch wheel's `torch/lib`). Writing
//! that folder into this package's binaries, tests and benches as an rpath
//! means they run without LD_LIBRARY_PATH (docs/design.md §11.2).
fn main() {
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
    if let Ok(dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
