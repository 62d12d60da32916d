//! The release binary embeds the front-end bundle (`dist/`); this script also compresses every
//! compressible file of it once, at build time, with brotli and gzip, into
//! `$OUT_DIR/compressed/<sha256 of the original>.br|.gz`, embedded beside it (see `src/ui.rs`).
//! Naming a variant by the hash of the bytes it expands to means the server can never send a
//! compressed body that does not match the file it would send uncompressed.

use std::error::Error;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// Extensions worth compressing (images and fonts already are, and the bundle has none).
const COMPRESSIBLE: &[&str] = &["html", "js", "css", "wasm", "json", "svg", "txt", "map"];
/// Below this, the headers cost more than compression saves.
const MIN_SIZE: usize = 512;

fn main() -> Result<(), Box<dyn Error>> {
    // Rebuild when `trunk build` replaces the bundle.
    println!("cargo:rerun-if-changed=../dist");
    // Migrations are embedded by `sqlx::migrate!`: a new one must trigger a rebuild.
    println!("cargo:rerun-if-changed=migrations");

    let out = PathBuf::from(std::env::var("OUT_DIR")?).join("compressed");
    // Start empty: variants of files no longer in the bundle must not linger.
    if out.exists() {
        fs::remove_dir_all(&out)?;
    }
    fs::create_dir_all(&out)?;
    let dist = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR")?).join("../dist");
    if dist.is_dir() {
        compress_tree(&dist, &out)?;
    }
    Ok(())
}

fn compress_tree(dir: &Path, out: &Path) -> Result<(), Box<dyn Error>> {
    for entry in fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            compress_tree(&path, out)?;
            continue;
        }
        let wanted = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| COMPRESSIBLE.contains(&e));
        if !wanted {
            continue;
        }
        let bytes = fs::read(&path)?;
        if bytes.len() < MIN_SIZE {
            continue;
        }
        let name = hex(&Sha256::digest(&bytes));
        let br = brotli_best(&bytes)?;
        let gz = gzip_best(&bytes)?;
        // A variant that is not smaller is not worth a header.
        if br.len() < bytes.len() {
            fs::write(out.join(format!("{name}.br")), br)?;
        }
        if gz.len() < bytes.len() {
            fs::write(out.join(format!("{name}.gz")), gz)?;
        }
    }
    Ok(())
}

fn brotli_best(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let params = brotli::enc::BrotliEncoderParams {
        quality: 11,
        lgwin: 22,
        ..Default::default()
    };
    let mut out = Vec::with_capacity(bytes.len() / 3);
    brotli::BrotliCompress(&mut &bytes[..], &mut out, &params)?;
    Ok(out)
}

fn gzip_best(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut encoder = flate2::write::GzEncoder::new(
        Vec::with_capacity(bytes.len() / 3),
        flate2::Compression::best(),
    );
    encoder.write_all(bytes)?;
    encoder.finish()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
