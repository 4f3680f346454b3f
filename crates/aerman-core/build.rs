//! Build script of the shared source (`src/lib.rs`), for aerman-core and
//! its twin aerman-core-f32 alike:
//! - declares the `f32` feature to rustc's cfg checker (only the twin
//!   package defines it; this one stays `f64`);
//! - sets the cfg `aerman_size` when the package is optimised for size
//!   (cargo's `OPT_LEVEL` is `s` or `z`). The rule of the source: a
//!   choice made for code size (a kernel out of line, one copy of a loop
//!   body) follows `aerman_size`, not the scalar, so a size build
//!   (firmware) links one copy and a speed build (`opt-level = 3`: the
//!   Python extension, the benches) inlines it. Both give the same values.
fn main() {
    println!("cargo::rustc-check-cfg=cfg(feature, values(\"f32\"))");
    println!("cargo::rustc-check-cfg=cfg(aerman_size)");
    println!("cargo::rerun-if-env-changed=OPT_LEVEL");
    let opt = std::env::var("OPT_LEVEL").unwrap_or_default();
    if opt == "s" || opt == "z" {
        println!("cargo::rustc-cfg=aerman_size");
    }
}
