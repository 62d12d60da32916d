//! `TARATURA_I18N_HASH`: a hash of every catalogue file (`i18n/<lang>.json`), which the
//! app puts in the catalogues' addresses. The server lets browsers keep bundle files for good,
//! so changed texts must come from a new address.

use std::fs;
use std::path::Path;

fn main() {
    println!("cargo:rerun-if-changed=i18n");
    let mut files = Vec::new();
    collect(Path::new("i18n"), &mut files);
    files.sort();
    // FNV-1a over each file's path and bytes: stable across builds and toolchains.
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for path in &files {
        let bytes = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for byte in path.to_string_lossy().bytes().chain([0]).chain(bytes) {
            hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    println!("cargo:rustc-env=TARATURA_I18N_HASH={hash:016x}");
}

fn collect(dir: &Path, files: &mut Vec<std::path::PathBuf>) {
    let entries = fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .path();
        if path.is_dir() {
            println!("cargo:rerun-if-changed={}", path.display());
            collect(&path, files);
        } else {
            files.push(path);
        }
    }
}
