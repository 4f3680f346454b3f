//! Declares the `f32` feature to rustc's cfg checker: the shared source
//! (`src/lib.rs`) tests it, but only the twin package `aerman-core-f32`
//! defines it (this package stays `f64`).
fn main() {
    println!("cargo::rustc-check-cfg=cfg(feature, values(\"f32\"))");
}
