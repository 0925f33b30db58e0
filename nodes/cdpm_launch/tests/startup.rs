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
/// a node does not declare is ignored with one warning per node, and every node runs (those of
/// `human_circular.yaml` in lockstep and of `default.yaml` in real time: ten of the eleven, all
/// but the command guard, which waits for a driver); the same name in one node's own block
/// stops that node, naming it.
#[test]
fn a_shared_wildcard_params_file_starts_every_node_and_a_named_typo_stops_one() {
    if rerun_isolated(
        "a_shared_wildcard_params_file_starts_every_node_and_a_named_typo_stops_one",
        "",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // `launch` with every node given `params_text` as a params file, and 20 ticks.
    let run = |launch: &str, ticks: &str, params_text: &str| {
        let nodes: Vec<String> = launch_file_nodes(launch)
            .iter()
            .map(|n| n["executable"].as_str().unwrap().to_owned())
            .collect();
        let params = dir.path().join(format!("{launch}.params.yaml"));
        std::fs::write(&params, params_text).unwrap();
        let file = edited_launch_file(dir.path(), launch, |mut text| {
            for node in &nodes {
                text = text.replace(
                    &format!("  - executable: {node}\n"),
                    &format!(
                        "  - executable: {node}\n    params_files: [{}]\n",
                        params.display()
                    ),
                );
            }
            text.replace(ticks, "ticks: 20")
        });
        let output = launcher_for(&file, dir.path(), "78").output().unwrap();
        (
            nodes,
            output.status.success(),
            String::from_utf8_lossy(&output.stderr).into_owned(),
        )
    };
    let unknown = "    vendor_gain: 2.5\n    qos_overrides_typo: 1\n";
    let lockstep = format!("/**:\n  ros__parameters:\n    use_sim_time: true\n{unknown}");
    let realtime = format!("/**:\n  ros__parameters:\n{unknown}");
    let mut started = std::collections::BTreeSet::new();
    for (launch, ticks, shared) in [
        ("human_circular", "ticks: 206", &lockstep),
        ("default", "ticks: 210", &realtime),
    ] {
        let (nodes, success, stderr) = run(launch, ticks, shared);
        assert!(success, "{launch}: {stderr}");
        for node in &nodes {
            let warnings: Vec<&str> = stderr
                .lines()
                .filter(|line| {
                    line.contains(&format!("[cdpm.{node}]"))
                        && line.contains("ignoring parameters this node does not declare")
                })
                .collect();
            assert_eq!(warnings.len(), 1, "{launch}, {node}: {stderr}");
            assert!(
                warnings[0].contains("'vendor_gain'")
                    && warnings[0].contains("'qos_overrides_typo'"),
                "{}",
                warnings[0]
            );
        }
        started.extend(nodes);
    }
    assert_eq!(started.len(), 10, "{started:?}");
    let named =
        format!("{lockstep}/cdpm/cdpm_kinematics:\n  ros__parameters:\n    vendor_gain: 2.5\n");
    let (_, success, stderr) = run("human_circular", "ticks: 206", &named);
    assert!(!success, "{stderr}");
    assert!(
        stderr.contains("unknown parameter 'vendor_gain' for node /cdpm/cdpm_kinematics"),
        "{stderr}"
    );
}

/// The ROS 2 Python launch file (`launch_scripts/cdpm_default.launch.py`), read by an independent
/// stand-in for `launch` and `launch_ros` (`tests/interop/read_launch_py.py`): each node is a
/// `launch_ros` Node of the package whose Cargo.toml declares its executable; its parameters,
/// launch arguments at their defaults, are `default.yaml`'s; each node starts on them (given as
/// the params file launch_ros writes, keyed by the node's name); and the launch shuts down when
/// the plant exits.
#[test]
fn the_python_launch_file_names_only_executables_and_parameters_that_exist() {
    if rerun_isolated(
        "the_python_launch_file_names_only_executables_and_parameters_that_exist",
        "",
    ) {
        return;
    }
    let read = support::interop_json(
        "read_launch_py.py",
        &support::repo().join("launch_scripts/cdpm_default.launch.py"),
    );
    let expected = launch_file_nodes("default");
    let nodes = read["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), expected.len(), "{nodes:#?}");
    let dir = tempfile::tempdir().unwrap();
    for (node, yaml) in nodes.iter().zip(expected) {
        let executable = node["executable"].as_str().unwrap();
        assert_eq!(
            executable, yaml["executable"],
            "the nodes in default.yaml's order"
        );
        assert_eq!(node["namespace"], "cdpm", "{executable}");
        let package = node["package"].as_str().unwrap();
        let manifest =
            std::fs::read_to_string(support::repo().join(format!("nodes/{package}/Cargo.toml")))
                .unwrap_or_else(|e| panic!("{executable}: no package {package}: {e}"));
        assert!(
            manifest.contains(&format!("[[bin]]\nname = \"{executable}\"")),
            "{package} has no executable {executable}"
        );
        // Launch arguments at their defaults, as a bare `ros2 launch` gives them.
        let mut parameters = node["parameters"].as_object().unwrap().clone();
        for value in parameters.values_mut() {
            if let Some(default) = value.get("default").cloned() {
                *value = default;
            }
        }
        assert_eq!(parameters.remove("use_sim_time"), Some(false.into()));
        // No lifecycle manager runs here: the managed nodes come up by themselves (cdpm_launch
        // brings its own up).
        if cdpm_nodes::MANAGED_NODES.contains(&executable) {
            assert_eq!(
                parameters.remove("autostart"),
                Some(true.into()),
                "{executable} comes up by itself"
            );
        }
        assert_eq!(
            serde_json::Value::Object(parameters.clone()),
            yaml["params"],
            "{executable}'s parameters"
        );
        let params = dir.path().join(format!("{executable}.yaml"));
        let file = serde_json::json!({
            format!("/cdpm/{executable}"): {"ros__parameters": parameters}
        });
        std::fs::write(&params, serde_norway::to_string(&file).unwrap()).unwrap();
        check_starts(executable, &params);
    }
    assert_eq!(
        read["on_exit"],
        serde_json::json!([{"process": "cdpm_plant", "shuts_down": true}])
    );
}

/// The node entries of `launch_scripts/<name>.yaml`, as its YAML says them.
fn launch_file_nodes(name: &str) -> Vec<serde_json::Value> {
    let path = support::repo().join(format!("launch_scripts/{name}.yaml"));
    let launch: serde_json::Value =
        serde_norway::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    launch["nodes"].as_array().unwrap().clone()
}

/// `executable` started on the params file `params` gets past its parameters and starts (the
/// node says `started`), or the test fails with what it said.
fn check_starts(executable: &str, params: &std::path::Path) {
    use std::io::BufRead;
    let mut child = std::process::Command::new(support::node_binary(executable))
        .current_dir(support::repo())
        .args(["--ros-args", "-r", "__ns:=/cdpm", "--params-file"])
        .arg(params)
        .env("ROS_DOMAIN_ID", "79")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut said = Vec::new();
    for line in std::io::BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        let started = line.contains(&format!("started /cdpm/{executable}"));
        said.push(line);
        if started {
            break;
        }
    }
    child.kill().ok();
    let status = child.wait().unwrap();
    assert!(
        said.last()
            .is_some_and(|l| l.contains(&format!("started /cdpm/{executable}"))),
        "{executable} did not start ({status}): {said:#?}"
    );
}
