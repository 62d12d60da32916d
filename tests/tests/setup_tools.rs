//! `scripts/setup --only tools`: trunk and wasm-bindgen are compiled at their pinned versions,
//! from pinned lockfiles, into a per-user cache; a tool already there at the right version is
//! kept, a half-done or wrong one is built again, and a failed build names the tool and shows
//! the end of its log.
//!
//! The compiler is faked: `cargo` is a small script that logs its arguments and, for the two
//! commands setup gives it, writes a stand-in binary where the real build would (or fails, when
//! asked to). The cache is a temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use taratura_tests::workspace_root;

const TRUNK: &str = "0.22.1";

/// The wasm-bindgen version Cargo.lock pins (the front end links it; the CLI must equal it).
fn locked_bindgen() -> String {
    let lock = std::fs::read_to_string(workspace_root().join("Cargo.lock")).expect("Cargo.lock");
    let mut lines = lock.lines();
    while let Some(line) = lines.next() {
        if line == "name = \"wasm-bindgen\"" {
            let version = lines.next().expect("a version line");
            return version
                .trim_start_matches("version = ")
                .trim_matches('"')
                .to_owned();
        }
    }
    panic!("Cargo.lock has no wasm-bindgen");
}

struct FakeCargo {
    dir: tempfile::TempDir,
}

impl FakeCargo {
    /// `fail`: the build of this tool ("trunk" or "wasm-bindgen") exits with an error.
    fn new(fail: Option<&str>) -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        let log = dir.path().join("calls.log");
        let bindgen = locked_bindgen();
        let fail = fail.unwrap_or("none");
        // `install … --root DIR …` writes DIR/bin/trunk; `build … --target-dir DIR …` writes
        // DIR/release/wasm-bindgen. Each stand-in answers --version as the real one does.
        write_script(
            &dir.path().join("cargo"),
            &format!(
                r#"#!/bin/sh
echo "cargo $*" >> '{log}'
root="" target=""
prev=""
for a in "$@"; do
    case "$prev" in --root) root=$a;; --target-dir) target=$a;; esac
    prev=$a
done
case " $* " in
    *" install trunk "*)
        [ {fail} = trunk ] && {{ echo "error: could not compile trunk (fake)"; exit 101; }}
        mkdir -p "$root/bin"
        printf '#!/bin/sh\necho "trunk {TRUNK}"\n' > "$root/bin/trunk"; chmod +x "$root/bin/trunk";;
    *" build "*)
        [ {fail} = wasm-bindgen ] && {{ echo "error: could not compile wasm-bindgen-cli (fake)"; exit 101; }}
        mkdir -p "$target/release"
        printf '#!/bin/sh\necho "wasm-bindgen {bindgen}"\n' > "$target/release/wasm-bindgen"
        chmod +x "$target/release/wasm-bindgen";;
    *) echo "fake cargo: unexpected $*"; exit 2;;
esac
"#,
                log = log.display(),
            ),
        );
        FakeCargo { dir }
    }

    fn tools(&self) -> PathBuf {
        self.dir.path().join("tools")
    }

    fn trunk(&self) -> PathBuf {
        self.tools().join(format!("trunk-{TRUNK}/bin/trunk"))
    }

    fn bindgen(&self) -> PathBuf {
        self.tools().join(format!(
            "wasm-bindgen-{}/bin/wasm-bindgen",
            locked_bindgen()
        ))
    }

    fn setup(&self) -> Output {
        Command::new(workspace_root().join("scripts/setup"))
            .args(["--only", "tools"])
            .env("TARATURA_CARGO", self.dir.path().join("cargo"))
            .env("TARATURA_TOOLS_DIR", self.tools())
            // The requirement is not what this test is about: skip computing it.
            .env("TARATURA_REQUIRED_RUST", "1.95")
            .output()
            .expect("scripts/setup runs")
    }

    fn calls(&self) -> Vec<String> {
        std::fs::read_to_string(self.dir.path().join("calls.log"))
            .unwrap_or_default()
            .lines()
            .map(str::to_owned)
            .collect()
    }
}

fn write_script(path: &Path, text: &str) {
    use std::os::unix::fs::PermissionsExt;
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).expect("folder");
    }
    std::fs::write(path, text).expect("write fake tool");
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn version_of(binary: &Path) -> String {
    let out = Command::new(binary)
        .arg("--version")
        .output()
        .expect("the tool runs");
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

#[test]
fn missing_tools_are_built_at_their_pinned_versions_from_lockfiles() {
    let cargo = FakeCargo::new(None);
    let out = cargo.setup();
    assert!(out.status.success(), "{}", text(&out));

    let calls = cargo.calls();
    assert_eq!(calls.len(), 2, "one build per tool: {calls:?}");
    let trunk = calls
        .iter()
        .find(|c| c.contains(" install trunk "))
        .unwrap_or_else(|| panic!("no trunk install: {calls:?}"));
    for part in [
        "cargo +nightly install trunk",
        &format!("--version {TRUNK}"),
        "--locked",
        "--no-default-features --features rustls",
        "profile.release.opt-level=0",
        "profile.release.lto=false",
    ] {
        assert!(trunk.contains(part), "{part} missing from {trunk}");
    }
    let manifest = workspace_root().join("scripts/wasm-bindgen/Cargo.toml");
    let bindgen = calls
        .iter()
        .find(|c| c.contains(" build "))
        .unwrap_or_else(|| panic!("no wasm-bindgen build: {calls:?}"));
    assert!(
        bindgen.contains(&format!(
            "build --release --locked --manifest-path {}",
            manifest.display()
        )),
        "{bindgen}"
    );

    assert_eq!(version_of(&cargo.trunk()), format!("trunk {TRUNK}"));
    assert_eq!(
        version_of(&cargo.bindgen()),
        format!("wasm-bindgen {}", locked_bindgen())
    );
    // Nothing half-done or temporary is left behind.
    let left: Vec<String> = std::fs::read_dir(cargo.tools())
        .expect("tools folder")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".partial") || n == "build")
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn tools_present_at_the_pinned_versions_are_kept_without_compiling() {
    let cargo = FakeCargo::new(None);
    assert!(cargo.setup().status.success());
    std::fs::remove_file(cargo.dir.path().join("calls.log")).expect("log");

    let out = cargo.setup();
    assert!(out.status.success(), "{}", text(&out));
    assert!(cargo.calls().is_empty(), "{:?}", cargo.calls());
    assert_eq!(
        text(&out).matches("already present, skipped").count(),
        2,
        "{}",
        text(&out)
    );
}

#[test]
fn a_wrong_version_or_a_half_done_install_is_built_again() {
    let cargo = FakeCargo::new(None);
    // trunk of another version where the pinned one belongs, and an interrupted build of it.
    write_script(&cargo.trunk(), "#!/bin/sh\necho 'trunk 0.21.0'\n");
    let partial = cargo.tools().join(format!("trunk-{TRUNK}.partial/bin"));
    write_script(&partial.join("trunk"), "#!/bin/sh\nexit 1\n");
    // wasm-bindgen whose binary does not run at all.
    write_script(&cargo.bindgen(), "not a program\n");

    let out = cargo.setup();
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(cargo.calls().len(), 2, "{:?}", cargo.calls());
    assert_eq!(version_of(&cargo.trunk()), format!("trunk {TRUNK}"));
    assert_eq!(
        version_of(&cargo.bindgen()),
        format!("wasm-bindgen {}", locked_bindgen())
    );
    assert!(!partial.exists(), "the interrupted build is cleared");
}

#[test]
fn a_failed_build_names_the_tool_shows_its_log_and_installs_nothing() {
    let cargo = FakeCargo::new(Some("trunk"));
    let out = cargo.setup();
    let shown = text(&out);
    assert!(!out.status.success(), "{shown}");
    assert!(shown.contains(&format!("trunk {TRUNK} failed")), "{shown}");
    assert!(
        shown.contains("error: could not compile trunk (fake)"),
        "the end of the tool's log is shown: {shown}"
    );
    assert!(!cargo.trunk().exists(), "no trunk installed");
    // The other tool, built beside it, is complete.
    assert_eq!(
        version_of(&cargo.bindgen()),
        format!("wasm-bindgen {}", locked_bindgen())
    );
}

#[test]
fn the_pinned_cli_is_the_wasm_bindgen_the_front_end_links() {
    // scripts/wasm-bindgen builds the CLI from its own lockfile: its pin and its lock must both
    // name the version the workspace's Cargo.lock gives the front end.
    let want = locked_bindgen();
    let dir = workspace_root().join("scripts/wasm-bindgen");
    let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).expect("its Cargo.toml");
    assert!(
        manifest.contains(&format!("wasm-bindgen-cli = {{ version = \"={want}\"")),
        "scripts/wasm-bindgen/Cargo.toml does not pin wasm-bindgen-cli ={want}"
    );
    let lock = std::fs::read_to_string(dir.join("Cargo.lock")).expect("its Cargo.lock");
    assert!(
        lock.contains(&format!(
            "name = \"wasm-bindgen-cli\"\nversion = \"{want}\""
        )),
        "scripts/wasm-bindgen/Cargo.lock does not lock wasm-bindgen-cli {want}"
    );
}
