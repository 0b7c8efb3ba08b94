//! Compiles the C ceiling `gibbs.c` from the shared data folder (never copied into this tree)
//! together with `src/shim.c`, which exposes its sweep through FFI. Where the file or a working
//! C compiler is missing, nothing is compiled: the crate builds without the `c_ceiling` cfg and
//! [`ceiling_c::unavailable`] says why, so `cargo build` and `cargo test` never fail here.
use std::path::PathBuf;

fn main() {
    println!("cargo:rustc-check-cfg=cfg(c_ceiling)");
    println!("cargo:rerun-if-env-changed=MLNC_C_CEILING");
    println!("cargo:rerun-if-changed=src/shim.c");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let source = match std::env::var_os("MLNC_C_CEILING") {
        Some(p) => PathBuf::from(p),
        None => manifest.join("../../../shared/data/bench/ceiling/gibbs.c"),
    };
    println!("cargo:rerun-if-changed={}", source.display());
    let reason = if !source.is_file() {
        format!(
            "{} not found (set MLNC_C_CEILING to gibbs.c)",
            source.display()
        )
    } else {
        match compile(&manifest, &source) {
            Ok(()) => {
                println!("cargo:rustc-cfg=c_ceiling");
                println!("cargo:rustc-env=CEILING_C_SOURCE={}", source.display());
                return;
            }
            Err(e) => format!("compiling {} failed: {e}", source.display()),
        }
    };
    println!("cargo:warning=C ceiling skipped: {reason}");
    println!("cargo:rustc-env=CEILING_C_UNAVAILABLE={reason}");
}

/// Two objects of the shim, with and without marginal counting in the loop (`-DNOCOUNT`),
/// at the flags of the ceiling's README (`-O3 -march=native`), functions aligned to 64
/// bytes: where the linker puts the sweep otherwise moves its loops across fetch blocks,
/// which changed its speed by 15% from one bench binary to the next.
fn compile(manifest: &std::path::Path, source: &std::path::Path) -> Result<(), cc::Error> {
    let dir = source.parent().unwrap();
    for (lib, nocount) in [("ceiling_count", false), ("ceiling_nocount", true)] {
        let mut b = cc::Build::new();
        b.file(manifest.join("src/shim.c"))
            .include(dir)
            .opt_level(3)
            .flag_if_supported("-march=native")
            .flag_if_supported("-falign-functions=64")
            .warnings(false)
            .cargo_warnings(false);
        if nocount {
            b.define("NOCOUNT", None);
        }
        b.try_compile(lib)?;
    }
    let mut flags = String::from("-O3");
    for f in ["-march=native", "-falign-functions=64"] {
        if cc::Build::new().is_flag_supported(f).unwrap_or(false) {
            flags = format!("{flags} {f}");
        }
    }
    println!("cargo:rustc-env=CEILING_C_FLAGS={flags}");
    Ok(())
}
