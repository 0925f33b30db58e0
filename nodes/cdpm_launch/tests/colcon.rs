//! The repository as the source of a ROS 2 workspace: `colcon build` (colcon-ros-cargo and
//! cargo-ament-build, from PyPI) builds every Rust crate under `nodes/` as an `ament_cargo`
//! package and installs each node where `ros2 run` finds it. No ROS 2 is installed here, so the
//! ROS message package `cdpm_msgs` is left out (a ROS workspace builds it with rosidl).

mod support;

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::Command;

use cdpm_launch::launch_file::EXECUTABLES;
use support::repo;

/// The directory of the Python environment's commands (`colcon`, `cargo-ament-build`), if the
/// tests' interpreter is one's.
fn environment_bin() -> Option<PathBuf> {
    let (interpreter, _) = cdpm_test_harness::python::interpreter();
    Path::new(&interpreter)
        .parent()
        .filter(|dir| dir.join("colcon").exists())
        .map(Path::to_path_buf)
}

/// This test build's cargo target directory (`target/`), which the colcon build shares.
fn target_dir() -> PathBuf {
    let launcher = Path::new(env!("CARGO_BIN_EXE_cdpm_launch"));
    launcher.ancestors().nth(2).unwrap().to_path_buf()
}

/// Whether cargo sets the environment variable `name` for a test it runs (the Cargo book,
/// "Environment variables Cargo sets for crates").
fn is_set_by_cargo_for_a_test(name: &str) -> bool {
    const PREFIXES: [&str; 2] = ["CARGO_PKG_", "CARGO_BIN_EXE_"];
    const NAMES: [&str; 8] = [
        "CARGO",
        "CARGO_MANIFEST_DIR",
        "CARGO_MANIFEST_PATH",
        "CARGO_CRATE_NAME",
        "CARGO_BIN_NAME",
        "CARGO_PRIMARY_PACKAGE",
        "CARGO_TARGET_TMPDIR",
        "CARGO_RUSTC_CURRENT_DIR",
    ];
    PREFIXES.iter().any(|prefix| name.starts_with(prefix)) || NAMES.contains(&name)
}

/// The repository's colcon packages without ROS 2 (`cdpm_msgs` needs rosidl).
const PACKAGES: [&str; 6] = [
    "cdpm_core",
    "cdpm_ros",
    "cdpm_nodes",
    "cdpm_description",
    "cdpm_launch",
    "cdpm_cli",
];

/// `colcon build` in a fresh workspace with the repository as its source, sharing this build's
/// target directory (`scripts/colcon-cargo`): every node's executable in
/// `install/<package>/lib/<package>/`, the same binary cargo built (one build, not one per
/// package); each package in the ament index with its package.xml; the harness and `fuzz/`
/// not packages; and an installed node is ours, refusing a bad parameter by name.
#[test]
fn colcon_build_installs_every_node_where_ros2_run_finds_it() {
    let bin = environment_bin();
    let path = match &bin {
        Some(bin) => format!("{}:{}", bin.display(), std::env::var("PATH").unwrap()),
        None => std::env::var("PATH").unwrap(),
    };
    let colcon = bin
        .as_ref()
        .map_or(PathBuf::from("colcon"), |b| b.join("colcon"));
    let workspace = tempfile::tempdir().unwrap();
    let mut command = Command::new(&colcon);
    command
        .args(["build", "--base-paths"])
        .arg(repo())
        .args(["--packages-skip", "cdpm_msgs", "--executor", "sequential"])
        // The targets `cargo test --workspace` built, so with the same features: the colcon
        // build finds this test build's artifacts and compiles nothing (`--all-targets` would
        // add the benches). A space before an option's name is how colcon takes it as a cargo
        // argument.
        .args([
            "--cargo-args",
            " --lib",
            " --bins",
            " --tests",
            " --examples",
            // Cargo's messages, so the test sees which units it compiled.
            " --message-format=json",
        ])
        .current_dir(workspace.path())
        .env("PATH", path)
        .env("CARGO_COMMAND", repo().join("scripts/colcon-cargo"))
        .env("CDPM_CARGO_TARGET_DIR", target_dir());
    // Cargo describes the test's own crate to it in these; the build inside is not that crate.
    // The build's configuration (CARGO_HOME, CARGO_INCREMENTAL, CARGO_PROFILE_*, …) stays: with
    // CI's CARGO_INCREMENTAL=0 dropped, the colcon build rebuilt the whole workspace (6.5 min).
    for (name, _) in std::env::vars() {
        if is_set_by_cargo_for_a_test(&name) {
            command.env_remove(name);
        }
    }
    let output = command.output().unwrap_or_else(|e| {
        panic!(
            "{} ({e}); {}",
            colcon.display(),
            cdpm_test_harness::python::hint()
        )
    });
    let log = |name: &str| {
        std::fs::read_to_string(workspace.path().join("log/latest_build").join(name))
            .unwrap_or_default()
    };
    assert!(
        output.status.success(),
        "colcon build failed: {}\n{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr),
        log("events.log")
            .lines()
            .rev()
            .take(40)
            .collect::<Vec<_>>()
            .join("\n")
    );
    let built = String::from_utf8_lossy(&output.stdout);
    for skipped in ["cdpm_test_harness", "fuzz", "cdpm_msgs"] {
        assert!(
            !built.contains(&format!("Finished <<< {skipped}")),
            "{built}"
        );
    }

    // One build: in each package's build, the libraries this test's own build compiled (those
    // the launcher's library depends on) are fresh; a different profile or configuration would
    // build them again (CI's CARGO_INCREMENTAL=0 dropped once: 6.5 min).
    let ours = [
        "cdpm_core",
        "cdpm_msgs",
        "cdpm_ros",
        "cdpm_nodes",
        "cdpm_description",
        "cdpm_launch",
    ];
    for package in PACKAGES {
        let artifacts: Vec<serde_json::Value> = log(&format!("{package}/stdout.log"))
            .lines()
            .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
            .filter(|m| m["reason"] == "compiler-artifact")
            .collect();
        let libraries: Vec<&serde_json::Value> = artifacts
            .iter()
            .filter(|m| {
                m["target"]["kind"] == serde_json::json!(["lib"])
                    && m["profile"]["test"] == false
                    && ours.iter().any(|o| m["target"]["name"] == *o)
            })
            .collect();
        assert_eq!(
            libraries.len(),
            ours.len(),
            "{package}: {} artifacts",
            artifacts.len()
        );
        for library in libraries {
            assert_eq!(
                library["fresh"], true,
                "{package}'s colcon build compiled {} again: not the test build's profile",
                library["target"]["name"]
            );
        }
    }

    let install = workspace.path().join("install");
    for package in PACKAGES {
        let share = install.join(package).join("share");
        assert!(
            share
                .join("ament_index/resource_index/packages")
                .join(package)
                .is_file(),
            "{package} is not in the ament index"
        );
        assert!(
            share.join(package).join("package.xml").is_file(),
            "{package}"
        );
        // Built once, in the shared directory: nothing of cargo's under build/<package>.
        let own = workspace.path().join("build").join(package).join("debug");
        assert!(
            !own.exists(),
            "{package} was built on its own: {}",
            own.display()
        );
    }
    let package_of = |executable: &str| match executable {
        "cdpm_description" => "cdpm_description",
        _ => "cdpm_nodes",
    };
    for executable in EXECUTABLES
        .iter()
        .map(|e| (package_of(e), *e))
        .chain([("cdpm_launch", "cdpm_launch"), ("cdpm_cli", "cdpm")])
    {
        let (package, name) = executable;
        let installed = install.join(package).join("lib").join(package).join(name);
        let mode = std::fs::metadata(&installed)
            .unwrap_or_else(|e| panic!("{}: {e}", installed.display()))
            .permissions()
            .mode();
        assert!(
            mode & 0o111 != 0,
            "{} is not executable",
            installed.display()
        );
        assert!(
            std::fs::read(&installed).unwrap()
                == std::fs::read(target_dir().join("debug").join(name)).unwrap(),
            "{} is not the workspace's build",
            installed.display()
        );
    }

    // As `ros2 run cdpm_nodes cdpm_plant` starts it: a typo'd value is named, before any DDS.
    let plant = install.join("cdpm_nodes/lib/cdpm_nodes/cdpm_plant");
    let refused = Command::new(&plant)
        .args(["--ros-args", "-p", "rate_hz:=fast"])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    let said = String::from_utf8_lossy(&refused.stderr);
    assert!(said.contains("rate_hz"), "{said}");
}
