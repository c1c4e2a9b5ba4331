//! Puts `memory.x` (the mps2-an386 memory map) on the linker's search path for
//! this package's bare-metal binaries; cortex-m-rt's `link.x` includes it. `-Tlink.x` itself is
//! passed by `.cargo/config.toml`.
use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    if env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("none") {
        return;
    }
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).expect("write memory.x");
    // For this package's own binaries only: a search path would reach every
    // dependent's link too, where a board's own memory.x must win.
    println!("cargo:rustc-link-arg-bins=-L{}", out.display());
}
