//! The core crate is pure math: no ROS, DDS or async runtime anywhere in its dependency tree
//! (normal and build dependencies; dev-dependencies of tests do not ship).

use std::process::Command;

const FORBIDDEN: [&str; 5] = ["ros2-client", "rustdds", "tokio", "async-std", "futures"];

#[test]
fn core_depends_on_no_ros_dds_or_async_crate() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = Command::new(cargo)
        .args([
            "tree",
            "--offline",
            "--package",
            "cdpm_core",
            "--edges",
            "normal,build",
            "--prefix",
            "none",
            "--format",
            "{p}",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        output.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let tree = String::from_utf8(output.stdout).unwrap();
    let crates: Vec<&str> = tree
        .lines()
        .filter_map(|line| line.split_whitespace().next())
        .collect();
    // The tree is real: it lists the crate itself and its math dependencies.
    for expected in ["cdpm_core", "nalgebra", "clarabel"] {
        assert!(
            crates.contains(&expected),
            "{expected} missing from:\n{tree}"
        );
    }
    for name in FORBIDDEN {
        assert!(
            !crates.contains(&name),
            "cdpm_core depends on {name}:\n{tree}"
        );
    }
}
