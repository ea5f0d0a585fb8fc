//! The FMU binary's source fingerprint: an FNV-1a hash of every file the plant FMU is built from (this crate,
//! hmc-plant, hmc-linear, hmc-wind with its blade data, hmc-messages with its schemas) and of Cargo.lock, as
//! `HMC_PLANT_FMU_SOURCES`. It is part of the instantiation token, so the modelDescription.xml that `hmc
//! export-fmu` writes (from this crate's rlib inside `hmc`) and the shared library it packs (this crate's
//! cdylib) agree only when both were built from the same sources. Cargo builds the cdylib only when the
//! package itself is built (`cargo build --release --workspace`), not as a dependency of `hmc`, so after a
//! change to the plant the library next to `hmc` can be stale; `hmc export-fmu` refuses it then.

use std::path::{Path, PathBuf};

/// Source trees and files, relative to this crate's directory.
const INPUTS: [&str; 8] = [
    "src",
    "../plant/src",
    "../../controller-node/linear/src",
    "../../wind-node/wind/src",
    "../../wind-node/wind/data",
    "../../messages/src",
    "../../messages/schemas",
    "../../Cargo.lock",
];

fn collect(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        let Ok(entries) = std::fs::read_dir(path) else { return };
        let mut children: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        children.sort();
        for c in children {
            collect(&c, out);
        }
    } else if path.is_file() {
        out.push(path.to_path_buf());
    }
}

fn main() {
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into()));
    let mut files = Vec::new();
    for input in INPUTS {
        let p = dir.join(input);
        println!("cargo:rerun-if-changed={}", p.display());
        collect(&p, &mut files);
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes.iter().chain([0u8].iter()) {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for f in &files {
        let rel = f.strip_prefix(&dir).unwrap_or(f);
        eat(rel.to_string_lossy().as_bytes());
        eat(&std::fs::read(f).unwrap_or_default());
    }
    println!("cargo:rustc-env=HMC_PLANT_FMU_SOURCES={h:016x}");
}
