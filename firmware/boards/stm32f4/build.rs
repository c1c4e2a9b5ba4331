//! Puts this board's `memory.x` (STM32F411RE) on the linker's search path
//! for bare-metal builds; cortex-m-rt's `link.x` includes it (`-Tlink.x`
//! comes from `.cargo/config.toml`), and links defmt's `defmt.x`.
use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    if env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("none") {
        return;
    }
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).expect("write memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    // defmt's symbol table (defmt.x comes with the defmt crate).
    println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
}
