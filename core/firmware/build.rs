//! Copies the memory layout into OUT_DIR for cortex-m-rt's `link.x`. `FW_MEMORY_X` selects
//! another layout (default `memory-mps2.x`). No file named `memory.x` may sit in the crate
//! root: the linker searches the working directory first.
use std::{env, fs, path::PathBuf};

fn main() {
    let src = env::var("FW_MEMORY_X").unwrap_or_else(|_| "memory-mps2.x".into());
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    fs::copy(&src, out.join("memory.x")).expect("memory layout file");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed={src}");
    println!("cargo:rerun-if-env-changed=FW_MEMORY_X");
    println!("cargo:rerun-if-changed=build.rs");
}
