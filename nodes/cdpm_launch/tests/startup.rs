//! A graph that cannot start: a params file with a bad value.

mod support;

use cdpm_test_harness::isolation::rerun_isolated;
use support::{edited_launch_file, launcher_for};

/// A params file with a bad value stops the node before it touches DDS, naming the parameter
/// and the file, as a process and composed; the launcher fails naming the node.
#[test]
fn a_bad_params_file_stops_the_node_naming_the_field() {
    if rerun_isolated("a_bad_params_file_stops_the_node_naming_the_field", "") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("plant.yaml");
    std::fs::write(&params, "/**:\n  ros__parameters:\n    rate_hz: fast\n").unwrap();
    let file = edited_launch_file(dir.path(), "thesis_circular", |text| {
        text.replace(
            "  - executable: cdpm_plant\n",
            &format!(
                "  - executable: cdpm_plant\n    params_files: [{}]\n",
                params.display()
            ),
        )
    });
    for extra in [&[][..], &["--compose"][..]] {
        let output = launcher_for(&file, dir.path(), "77")
            .args(extra)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{extra:?}");
        assert!(
            stderr.contains(&format!(
                "{}: parameter 'rate_hz': expected double, got string",
                params.display()
            )),
            "{extra:?}: {stderr}"
        );
        assert!(
            stderr.contains("cdpm_launch: ") && stderr.contains("cdpm_plant"),
            "{stderr}"
        );
    }
}

/// A params file shared by every node, as a ROS 2 workspace has: what its `/**` block gives that
/// a node does not declare is ignored with one warning per node, and every node runs; the same
/// name in one node's own block stops that node, naming it.
#[test]
fn a_shared_wildcard_params_file_starts_every_node_and_a_named_typo_stops_one() {
    if rerun_isolated(
        "a_shared_wildcard_params_file_starts_every_node_and_a_named_typo_stops_one",
        "",
    ) {
        return;
    }
    let nodes = [
        "cdpm_plant",
        "cdpm_trajectory",
        "cdpm_collision_monitor",
        "cdpm_reconfiguration",
        "cdpm_kinematics",
        "cdpm_tension",
    ];
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, params_text: &str| {
        let params = dir.path().join(format!("{name}.yaml"));
        std::fs::write(&params, params_text).unwrap();
        let file = edited_launch_file(dir.path(), "thesis_circular", |mut text| {
            for node in nodes {
                text = text.replace(
                    &format!("  - executable: {node}\n"),
                    &format!(
                        "  - executable: {node}\n    params_files: [{}]\n",
                        params.display()
                    ),
                );
            }
            text.replace("ticks: 200", "ticks: 20")
        });
        let output = launcher_for(&file, dir.path(), "78").output().unwrap();
        (
            output.status.success(),
            String::from_utf8_lossy(&output.stderr).into_owned(),
        )
    };
    let shared = "/**:\n  ros__parameters:\n    use_sim_time: true\n    \
                  vendor_gain: 2.5\n    qos_overrides_typo: 1\n";
    let (success, stderr) = run("shared", shared);
    assert!(success, "{stderr}");
    for node in nodes {
        let warnings: Vec<&str> = stderr
            .lines()
            .filter(|line| {
                line.contains(&format!("[cdpm.{node}]"))
                    && line.contains("ignoring parameters this node does not declare")
            })
            .collect();
        assert_eq!(warnings.len(), 1, "{node}: {stderr}");
        assert!(
            warnings[0].contains("'vendor_gain'") && warnings[0].contains("'qos_overrides_typo'"),
            "{}",
            warnings[0]
        );
    }
    let named =
        format!("{shared}/cdpm/cdpm_kinematics:\n  ros__parameters:\n    vendor_gain: 2.5\n");
    let (success, stderr) = run("named", &named);
    assert!(!success, "{stderr}");
    assert!(
        stderr.contains("unknown parameter 'vendor_gain' for node /cdpm/cdpm_kinematics"),
        "{stderr}"
    );
}
