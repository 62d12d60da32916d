//! `scripts/setup` against a machine whose Debian package lists are old (issue 7): the script
//! always refreshes the lists before it resolves a package, checks the rustc-web it is about to
//! unpack against what the workspace needs before anything is downloaded, and replaces an
//! unpacked toolchain that has become too old.
//!
//! The machine is faked: `apt-get` and `apt-cache` are small scripts that log their calls and
//! answer with real `apt-cache policy rustc-web` outputs captured on a machine before and after
//! `apt-get update` (tests/fixtures/apt/), and the private toolchain folder is a temporary one.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use taratura_tests::workspace_root;

/// A fake Debian machine: apt tools that log to `calls.log`, and an empty toolchain folder.
struct FakeMachine {
    dir: tempfile::TempDir,
}

impl FakeMachine {
    /// `policy_after_update`: the fixture `apt-cache policy rustc-web` prints once `apt-get
    /// update` has run; before that it prints the stale one, as a real old list would.
    fn new(policy_after_update: &str) -> Self {
        let dir = tempfile::tempdir().expect("temp dir");
        let fixtures = workspace_root().join("tests/fixtures/apt");
        let root = dir.path();
        let log = root.join("calls.log");
        let updated = root.join("updated");
        write_script(
            &root.join("apt-get"),
            &format!(
                "#!/bin/sh\necho \"apt-get $*\" >> '{log}'\n\
                 case \"$1\" in update) touch '{updated}';; download) exit 100;; esac\n",
                log = log.display(),
                updated = updated.display()
            ),
        );
        write_script(
            &root.join("apt-cache"),
            &format!(
                "#!/bin/sh\necho \"apt-cache $*\" >> '{log}'\n\
                 case \"$1 $2\" in\n\
                 'policy rustc-web') if [ -e '{updated}' ]; then cat '{fresh}'; else cat '{stale}'; fi;;\n\
                 'depends libstd-rust-web-dev') echo 'libstd-rust-web-dev'; echo '  Depends: libstd-rust-web-1.96';;\n\
                 'depends libstd-rust-web-1.96') echo 'libstd-rust-web-1.96'; echo '  Depends: libllvm22';;\n\
                 esac\n",
                log = log.display(),
                updated = updated.display(),
                fresh = fixtures.join(policy_after_update).display(),
                stale = fixtures.join("policy-rustc-web-stale.txt").display(),
            ),
        );
        FakeMachine { dir }
    }

    fn toolchain(&self) -> PathBuf {
        self.dir.path().join("toolchain")
    }

    /// An already unpacked toolchain whose `rustc -V` says `version` (stamp matching it).
    fn with_unpacked_toolchain(self, version: &str) -> Self {
        let bin = self.toolchain().join("wasm/bin");
        std::fs::create_dir_all(&bin).expect("toolchain dir");
        let line = format!("rustc {version} (fake, for the setup test)");
        write_script(&bin.join("rustc"), &format!("#!/bin/sh\necho '{line}'\n"));
        std::fs::write(self.toolchain().join("wasm/STAMP"), format!("{line}\n")).expect("stamp");
        self
    }

    /// Runs `scripts/setup --only wasm-toolchain` with the fake tools and a given requirement
    /// (`None`: the script computes it from the workspace, as `make` does).
    fn setup(&self, required: Option<&str>) -> Output {
        let mut cmd = Command::new(workspace_root().join("scripts/setup"));
        cmd.args(["--only", "wasm-toolchain"])
            .env("TARATURA_APT_GET", self.dir.path().join("apt-get"))
            .env("TARATURA_APT_CACHE", self.dir.path().join("apt-cache"))
            .env("TARATURA_TOOLCHAIN_DIR", self.toolchain())
            .env_remove("TARATURA_REQUIRED_RUST");
        if let Some(v) = required {
            cmd.env("TARATURA_REQUIRED_RUST", v);
        }
        cmd.output().expect("scripts/setup runs")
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
    std::fs::write(path, text).expect("write fake tool");
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The failure lines setup printed (each one names the step; there must be exactly one).
fn failure_lines(out: &Output) -> Vec<String> {
    stderr(out)
        .lines()
        .filter(|l| l.contains("FAILED") || l.contains("failed (exit"))
        .map(str::to_owned)
        .collect()
}

#[test]
fn old_lists_with_nothing_newer_stop_before_any_download_naming_both_versions() {
    // The lists stay old after the update: the suite with 1.96 is not configured.
    let machine = FakeMachine::new("policy-rustc-web-stale.txt");
    let out = machine.setup(Some("1.95"));

    assert!(!out.status.success(), "setup must fail: {}", stdout(&out));
    let failures = failure_lines(&out);
    assert_eq!(failures.len(), 1, "one clear line, got {failures:?}");
    let line = &failures[0];
    assert!(line.contains("1.85.0"), "names the version found: {line}");
    assert!(line.contains("1.95"), "names the version needed: {line}");
    assert!(
        line.contains("bookworm-security"),
        "says what to do: {line}"
    );

    let calls = machine.calls();
    assert_eq!(
        calls.first().map(String::as_str),
        Some("apt-get update -q"),
        "{calls:?}"
    );
    assert!(
        !calls.iter().any(|c| c.contains("download")),
        "nothing may be downloaded for a too old compiler: {calls:?}"
    );
    assert!(
        !machine.toolchain().join("wasm").exists(),
        "nothing unpacked"
    );
}

#[test]
fn old_lists_are_refreshed_first_and_the_fresh_candidate_is_used() {
    // Before the update the lists offer 1.85; after it, 1.96 from the security suite.
    let machine = FakeMachine::new("policy-rustc-web-fresh.txt");
    let out = machine.setup(Some("1.95"));

    let calls = machine.calls();
    let update = calls.iter().position(|c| c == "apt-get update -q");
    let policy = calls.iter().position(|c| c == "apt-cache policy rustc-web");
    assert!(
        matches!((update, policy), (Some(u), Some(p)) if u < p),
        "the lists are refreshed before the candidate is read: {calls:?}"
    );
    assert!(
        stdout(&out).contains("rustc-web 1.96.0+dfsg1-1~deb12u2 offered"),
        "{}",
        stdout(&out)
    );
    // The versioned packages come from the fresh lists (the fake download then fails).
    let download = calls
        .iter()
        .find(|c| c.contains(" download "))
        .unwrap_or_else(|| panic!("no download attempted: {calls:?}"));
    for pkg in ["rustc-web", "libstd-rust-web-1.96", "libllvm22", "lld-22"] {
        assert!(download.contains(pkg), "{pkg} missing from {download}");
    }
    assert!(!out.status.success(), "the fake download fails");
    assert!(
        stderr(&out).contains("apt-get download"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn an_unpacked_toolchain_older_than_the_workspace_needs_is_replaced() {
    let machine = FakeMachine::new("policy-rustc-web-fresh.txt").with_unpacked_toolchain("1.85.0");
    let out = machine.setup(Some("1.95"));

    assert!(
        stdout(&out).contains("older than the 1.95 the workspace needs: replacing it"),
        "{}",
        stdout(&out)
    );
    let calls = machine.calls();
    assert!(calls.iter().any(|c| c.contains(" download ")), "{calls:?}");
    assert!(
        !machine.toolchain().join("wasm/bin/rustc").exists(),
        "the old toolchain was removed before the new one is unpacked"
    );
}

#[test]
fn an_unpacked_toolchain_new_enough_is_kept_without_touching_apt() {
    let machine = FakeMachine::new("policy-rustc-web-fresh.txt").with_unpacked_toolchain("1.96.0");
    let out = machine.setup(Some("1.95"));

    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("already present, skipped"),
        "{}",
        stdout(&out)
    );
    assert!(machine.calls().is_empty(), "{:?}", machine.calls());
}

#[test]
fn the_version_rule_compares_numbers_not_strings() {
    // 1.100 is newer than 1.95 although it sorts before it as text; 1.95.0 meets 1.95.
    for (found, needed, ok) in [
        ("1.100.0", "1.95", true),
        ("1.95.0", "1.95", true),
        ("1.95.0", "1.95.1", false),
        ("1.9.0", "1.85", false),
    ] {
        let machine = FakeMachine::new("policy-rustc-web-stale.txt").with_unpacked_toolchain(found);
        let out = machine.setup(Some(needed));
        assert_eq!(
            out.status.success() && machine.calls().is_empty(),
            ok,
            "{found} against {needed}: {}{}",
            stdout(&out),
            stderr(&out)
        );
    }
}

#[test]
fn the_requirement_is_computed_from_the_workspace_and_its_locked_dependencies() {
    let out = Command::new(workspace_root().join("scripts/rust-requirement"))
        .arg("--explain")
        .output()
        .expect("scripts/rust-requirement runs");
    assert!(out.status.success(), "{}", stderr(&out));
    let need = stdout(&out).trim().to_owned();
    let parts: Vec<u32> = need.split('.').filter_map(|p| p.parse().ok()).collect();
    assert_eq!(parts.len(), 3, "a full version: {need}");
    // The workspace itself declares 1.95; the front end's dependencies may only raise it.
    let manifest =
        std::fs::read_to_string(workspace_root().join("Cargo.toml")).expect("Cargo.toml");
    let declared = manifest
        .lines()
        .find_map(|l| l.strip_prefix("rust-version = "))
        .map(|v| v.trim_matches('"').to_owned())
        .expect("the workspace declares a rust-version");
    let declared: Vec<u32> = declared.split('.').filter_map(|p| p.parse().ok()).collect();
    assert!(
        parts[..2] >= declared[..2],
        "{need} below the declared {declared:?}"
    );
    assert!(stderr(&out).contains("set by: "), "{}", stderr(&out));

    // And setup, with the requirement computed, refuses the stale candidate naming it.
    let machine = FakeMachine::new("policy-rustc-web-stale.txt");
    let out = machine.setup(None);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains(&format!(">= {need}")),
        "{}",
        stderr(&out)
    );
}
