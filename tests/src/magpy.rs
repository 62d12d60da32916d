//! MagPy (`geomagpy` from PyPI) as a second reader of the files the product writes.

use std::path::PathBuf;
use std::process::Command;

/// The Python with MagPy: `TARATURA_MAGPY_PYTHON`, else the workspace's `.toolchain/magpy`
/// (made by `scripts/magpy-env`). Missing: a note, or a failure under `CI=true` (no MagPy test
/// may skip there).
pub fn magpy_python() -> Option<PathBuf> {
    let candidate = std::env::var_os("TARATURA_MAGPY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| crate::workspace_root().join(".toolchain/magpy/bin/python"));
    let works = Command::new(&candidate)
        .args(["-c", "import magpy.stream"])
        .output()
        .is_ok_and(|o| o.status.success());
    if works {
        return Some(candidate);
    }
    let message = format!(
        "no Python with MagPy at {} (run scripts/magpy-env or set TARATURA_MAGPY_PYTHON)",
        candidate.display()
    );
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("{message} (CI=true)");
    }
    eprintln!("note: {message}; MagPy test not run");
    None
}

/// What MagPy makes of IAGA-2002 files, one summary per file: `records`, `station`,
/// `present` (values of x that are not NaN), `first` (index of the first), `x` (the value
/// ten records after it), `period` (MagPy's sampling rate, s).
pub fn magpy_summaries(python: &std::path::Path, files: &[PathBuf]) -> serde_json::Value {
    let script = r#"
import json, sys, math
from magpy.stream import read
out = []
for path in sys.argv[1:]:
    st = read(path)
    x = st._get_column('x')
    present = [i for i, v in enumerate(x) if not math.isnan(float(v))]
    out.append({
        "records": len(st),
        "station": st.header.get('StationIAGAcode') or st.header.get('StationID'),
        "present": len(present),
        "first": present[0] if present else None,
        "x": float(x[present[0] + 10]) if present else None,
        "period": st.samplingrate(),
    })
print(json.dumps(out))
"#;
    let output = Command::new(python)
        .args(["-c", script])
        .args(files)
        .output()
        .expect("python runs");
    assert!(
        output.status.success(),
        "MagPy failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    let line = stdout.lines().last().expect("MagPy printed the summary");
    serde_json::from_str(line).expect("JSON from the script")
}
