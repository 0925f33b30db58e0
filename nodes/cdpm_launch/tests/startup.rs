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
