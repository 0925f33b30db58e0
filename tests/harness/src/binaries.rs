//! The node executables a launcher starts, checked before a test or benchmark relies on them.
//! `cdpm_launch` starts the nodes' binaries that sit beside it, and those are `cdpm_nodes`'
//! targets, not its own: `cargo test -p cdpm_launch` alone does not rebuild them. Rather than
//! run a graph of stale nodes, the check stops with what to build.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The crates every node binary is built from.
const SHARED_SOURCES: [&str; 5] = [
    "nodes/cdpm_core",
    "nodes/cdpm_ros",
    "nodes/cdpm_description",
    "msgs",
    "vendor/rustdds",
];

/// The folders whose sources `executable` is built from: the shared crates, and for the
/// graph's nodes (all but `cdpm_description`) `cdpm_nodes` too.
fn sources_of(executable: &str) -> impl Iterator<Item = &'static str> {
    let nodes = (executable != "cdpm_description").then_some("nodes/cdpm_nodes");
    SHARED_SOURCES.into_iter().chain(nodes)
}

/// The newest `.rs` or `Cargo.toml` under `dir` and when it changed, leaving out what the
/// binaries are not built from (`target`, `tests`, `benches`).
fn newest_source(dir: &Path, newest: &mut Option<(SystemTime, PathBuf)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            let built_from = path.file_name().is_some_and(|name| {
                !["target", "tests", "benches"].contains(&&*name.to_string_lossy())
            });
            if built_from {
                newest_source(&path, newest);
            }
        } else if path.extension().is_some_and(|e| e == "rs")
            || path.file_name().is_some_and(|n| n == "Cargo.toml")
        {
            let changed = entry.metadata().and_then(|m| m.modified()).ok();
            if let Some(changed) = changed
                && newest.as_ref().is_none_or(|(when, _)| changed > *when)
            {
                *newest = Some((changed, path));
            }
        }
    }
}

/// Panics unless each of `executables` is beside `launcher` and newer than every source it is
/// built from, naming the command that builds them.
pub fn assert_fresh_beside(launcher: &str, executables: &[&str], build: &str) {
    let folder = Path::new(launcher).parent().expect("the launcher's folder");
    for executable in executables {
        let mut newest = None;
        for dir in sources_of(executable) {
            newest_source(&repo().join(dir), &mut newest);
        }
        let (changed, source) = newest.expect("the node sources");
        let binary = folder.join(executable);
        let built = std::fs::metadata(&binary).and_then(|m| m.modified());
        match built {
            Err(e) => panic!("{}: {e}; build the nodes with `{build}`", binary.display()),
            Ok(built) => assert!(
                built >= changed,
                "{} is older than {}: build the nodes with `{build}`",
                binary.display(),
                source.display()
            ),
        }
    }
}
