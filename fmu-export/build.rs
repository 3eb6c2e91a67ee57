//! Tells the exporter which target it was compiled for: its own platform's FMU libraries lie
//! beside it, the cross-built ones under `target/<triple>/` (src/platform.rs).
fn main() {
    let target = std::env::var("TARGET").expect("cargo sets TARGET for build scripts");
    println!("cargo:rustc-env=FMU_EXPORT_HOST_TARGET={target}");
}
