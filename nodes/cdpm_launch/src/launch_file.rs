//! Launch files (`launch_scripts/*.yaml`): which nodes to start, with which parameters, params
//! files and remaps, in which namespace, and which node's clean exit ends the run.
//!
//! ```yaml
//! namespace: /cdpm
//! nodes:
//!   - executable: cdpm_plant
//!     params: {robot_file: params/robots/thesis_8cable.yaml, ticks: 200}
//!   - executable: cdpm_trajectory
//!     params: {trajectory_file: params/trajectories/circular.csv}
//!     remaps: {target_pose: /operator/target}
//! scenario: {ends_with: cdpm_plant, timeout_s: 120}
//! ```
//!
//! YAML anchors (`&robot` / `*robot`) share a value between nodes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use cdpm_core::choice::Choice;
use cdpm_nodes::plant::PlantMode;
use cdpm_ros::args::{ParamRule, Remap, RosArgs, Scoped};
use cdpm_ros::params::ParamValue;
use serde::Deserialize;

/// The executables a launch file may start.
pub const EXECUTABLES: &[&str] = &[
    "cdpm_plant",
    "cdpm_command_guard",
    "cdpm_trajectory",
    "cdpm_collision_monitor",
    "cdpm_reconfiguration",
    "cdpm_kinematics",
    "cdpm_tension",
    "cdpm_human_sim",
    "cdpm_description",
    "cdpm_markers",
    "cdpm_workspace",
];

/// A launch file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LaunchFile {
    /// Namespace of every node (default `/cdpm`).
    #[serde(default = "default_namespace")]
    pub namespace: String,
    /// The nodes, started in this order.
    pub nodes: Vec<NodeEntry>,
    /// How the run ends.
    pub scenario: Scenario,
}

fn default_namespace() -> String {
    "/cdpm".into()
}

/// One node of a launch file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NodeEntry {
    /// One of [`EXECUTABLES`].
    pub executable: String,
    /// Node name (default: the executable's).
    #[serde(default)]
    pub name: Option<String>,
    /// Parameters, as `-p name:=value`.
    #[serde(default)]
    pub params: BTreeMap<String, serde_norway::Value>,
    /// Params files, as `--params-file`.
    #[serde(default)]
    pub params_files: Vec<PathBuf>,
    /// Remaps `from: to`, as `-r from:=to`.
    #[serde(default)]
    pub remaps: BTreeMap<String, String>,
    /// Restart the node when it exits before the scenario ends (as processes), as ROS 2
    /// launch's `respawn`.
    #[serde(default)]
    pub respawn: bool,
    /// How long to wait before restarting it, s.
    #[serde(default = "default_respawn_delay")]
    pub respawn_delay_s: f64,
}

fn default_respawn_delay() -> f64 {
    1.0
}

/// How a run ends.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The executable whose clean exit ends the run (the plant, after its `ticks`).
    pub ends_with: String,
    /// Longest run before the launcher gives up, s (0: no limit, until Ctrl-C).
    #[serde(default = "default_timeout")]
    pub timeout_s: f64,
    /// After a node fails, how long the others keep running and being recorded, s: the
    /// recording then shows how the graph reacted (the plant holding).
    #[serde(default = "default_after_failure")]
    pub after_failure_s: f64,
}

fn default_timeout() -> f64 {
    600.0
}

fn default_after_failure() -> f64 {
    1.0
}

impl LaunchFile {
    /// Reads and checks `path`; errors name the file and the field.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("launch file {}: {e}", path.display()))?;
        let deserializer = serde_norway::Deserializer::from_str(&text);
        let file: Self = serde_path_to_error::deserialize(deserializer).map_err(|e| {
            format!(
                "launch file {}: {}: {}",
                path.display(),
                e.path(),
                e.inner()
            )
        })?;
        let mut file = file;
        file.check()
            .and_then(|()| file.set_time_base())
            .map_err(|e| format!("launch file {}: {e}", path.display()))?;
        Ok(file)
    }

    /// Where the plant is among the nodes, if the file runs one.
    pub fn plant_index(&self) -> Option<usize> {
        self.nodes.iter().position(|n| n.executable == "cdpm_plant")
    }

    /// Where the command guard is, when a real robot stands in for the plant.
    pub fn guard_index(&self) -> Option<usize> {
        self.nodes
            .iter()
            .position(|n| n.executable == "cdpm_command_guard")
    }

    /// The node that holds the robot: the plant, or the guard in front of a real one.
    pub fn robot_node_index(&self) -> Option<usize> {
        self.plant_index().or_else(|| self.guard_index())
    }

    /// The hardware driver a guarded run takes `joint_states` from: the guard's
    /// `joint_states_writer`.
    pub fn joint_states_writer(&self) -> Option<&str> {
        let guard = &self.nodes[self.guard_index()?];
        guard
            .params
            .get(cdpm_ros::params::JOINT_STATES_WRITER)
            .and_then(|v| v.as_str())
            .filter(|writer| !writer.is_empty())
    }

    /// The plant's `ticks`, for the status line (0, until stopped, when not a count).
    pub fn plant_ticks(&self) -> u64 {
        self.plant_index()
            .and_then(|i| self.nodes[i].params.get("ticks"))
            .and_then(|ticks| ticks.as_u64())
            .unwrap_or(0)
    }

    /// The plant's `mode` (lockstep unless it says otherwise); a real robot's run, guarded, is
    /// realtime.
    pub fn plant_mode(&self) -> Result<PlantMode, String> {
        let plant = self.plant_index();
        if plant.is_none() && self.guard_index().is_some() {
            return Ok(PlantMode::Realtime);
        }
        let Some((i, mode)) = plant.and_then(|i| self.nodes[i].params.get("mode").map(|m| (i, m)))
        else {
            return Ok(PlantMode::Lockstep);
        };
        let name = mode
            .as_str()
            .ok_or_else(|| format!("nodes[{i}].params.mode: expected a string"))?;
        PlantMode::from_name(name).map_err(|e| format!("nodes[{i}].params.mode: {e}"))
    }

    /// For a run as processes: a realtime plant waits before its first tick until every reader
    /// of `joint_states` the launch file starts (as the tick contract lists them) and the
    /// recorder have matched, so that nobody hears the first ticks late from the history. The
    /// launch file's own `wait_for_readers` stands.
    pub fn wait_for_readers(&mut self) -> Result<(), String> {
        if self.plant_mode()? != PlantMode::Realtime {
            return Ok(());
        }
        let readers: usize = self
            .nodes
            .iter()
            .filter_map(|n| cdpm_ros::contract::of(&n.executable))
            .map(|row| {
                let reads = row.inputs.iter();
                reads
                    .filter(|i| i.topic == cdpm_ros::names::JOINT_STATES)
                    .count()
            })
            .sum();
        let recorder = 1;
        if let Some(i) = self.plant_index() {
            self.nodes[i]
                .params
                .entry("wait_for_readers".to_owned())
                .or_insert_with(|| serde_norway::Value::from(readers + recorder));
        }
        Ok(())
    }

    /// One time base for every node: sim time (`use_sim_time`, on the plant's `/clock`) in a
    /// lockstep run, the system clock in a realtime one, where nobody publishes `/clock`. A
    /// node whose own `use_sim_time` says otherwise would stamp its log and diagnostics on
    /// another clock than the ticks: refused.
    fn set_time_base(&mut self) -> Result<(), String> {
        let sim_time = self.plant_mode()? == PlantMode::Lockstep;
        for (i, node) in self.nodes.iter_mut().enumerate() {
            let key = cdpm_ros::params::USE_SIM_TIME;
            match node.params.get(key) {
                Some(given) if given.as_bool() != Some(sim_time) => {
                    return Err(format!(
                        "nodes[{i}].params.{key}: {} contradicts the plant's mode: a {} run is on {}",
                        serde_norway::to_string(given).unwrap_or_default().trim(),
                        if sim_time { "lockstep" } else { "realtime" },
                        if sim_time {
                            "sim time (use_sim_time: true)"
                        } else {
                            "the system clock (use_sim_time: false)"
                        }
                    ));
                }
                _ => {
                    node.params
                        .insert(key.to_owned(), serde_norway::Value::Bool(sim_time));
                }
            }
        }
        Ok(())
    }

    fn check(&self) -> Result<(), String> {
        if self.nodes.is_empty() {
            return Err("nodes: empty".into());
        }
        for (i, node) in self.nodes.iter().enumerate() {
            if !EXECUTABLES.contains(&node.executable.as_str()) {
                return Err(format!(
                    "nodes[{i}].executable: unknown {:?} (one of {})",
                    node.executable,
                    EXECUTABLES.join(", ")
                ));
            }
            for (name, value) in &node.params {
                ParamValue::from_yaml(value)
                    .map_err(|e| format!("nodes[{i}].params.{name}: {e}"))?;
            }
        }
        if !self
            .nodes
            .iter()
            .any(|n| n.executable == self.scenario.ends_with)
        {
            return Err(format!(
                "scenario.ends_with: no node runs {:?}",
                self.scenario.ends_with
            ));
        }
        for (field, value) in [
            ("timeout_s", self.scenario.timeout_s),
            ("after_failure_s", self.scenario.after_failure_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("scenario.{field}: must be ≥ 0, got {value}"));
            }
        }
        let mut names = std::collections::BTreeSet::new();
        for node in &self.nodes {
            if !names.insert(node.node_name()) {
                return Err(format!(
                    "nodes: two nodes are named {}: give one a `name`",
                    node.node_name()
                ));
            }
            let delay = node.respawn_delay_s;
            if !(delay.is_finite() && delay >= 0.0) {
                return Err(format!(
                    "nodes: {}: respawn_delay_s: must be ≥ 0, got {delay}",
                    node.node_name()
                ));
            }
        }
        Ok(())
    }
}

impl NodeEntry {
    /// The node's name.
    pub fn node_name(&self) -> &str {
        self.name.as_deref().unwrap_or(&self.executable)
    }

    /// The ROS arguments this entry stands for, in `namespace`: params files first, then the
    /// entry's parameters (which therefore win), then the remaps.
    pub fn ros_args(&self, namespace: &str) -> RosArgs {
        let mut args = RosArgs::in_namespace(namespace);
        args.param_rules
            .extend(self.params_files.iter().cloned().map(ParamRule::File));
        for (name, value) in &self.params {
            // Checked by `LaunchFile::check`.
            if let Ok(value) = ParamValue::from_yaml(value) {
                args = args.with_param(name, value);
            }
        }
        args.remaps = self
            .remaps
            .iter()
            .map(|(from, to)| {
                everywhere(Remap {
                    from: from.clone(),
                    to: to.clone(),
                })
            })
            .collect();
        args.node_names = self.name.clone().map(everywhere).into_iter().collect();
        args
    }

    /// The same as a command line after `--ros-args`.
    pub fn command_line(&self, namespace: &str) -> Vec<String> {
        let args = self.ros_args(namespace);
        let mut line = vec![
            "--ros-args".to_owned(),
            "-r".to_owned(),
            format!("__ns:={namespace}"),
        ];
        if let Some(name) = &self.name {
            line.extend(["-r".to_owned(), format!("__node:={name}")]);
        }
        for rule in &args.param_rules {
            match rule {
                ParamRule::File(file) => {
                    line.extend(["--params-file".to_owned(), file.display().to_string()])
                }
                ParamRule::Value(Scoped {
                    rule: (name, value),
                    ..
                }) => {
                    line.extend([
                        "-p".to_owned(),
                        format!("{name}:={}", value.to_command_line()),
                    ]);
                }
            }
        }
        for Scoped { rule, .. } in &args.remaps {
            line.extend(["-r".to_owned(), format!("{}:={}", rule.from, rule.to)]);
        }
        line
    }
}

/// A rule for every node.
fn everywhere<T>(rule: T) -> Scoped<T> {
    Scoped { node: None, rule }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<LaunchFile, String> {
        let file = tempfile::NamedTempFile::new().unwrap();
        std::fs::write(file.path(), text).unwrap();
        LaunchFile::load(file.path())
            .map_err(|e| e.replacen(&file.path().display().to_string(), "F", 1))
    }

    #[test]
    fn command_lines_parse_back_to_the_same_arguments() {
        let launch = parse(
            "nodes:\n  - executable: cdpm_plant\n    name: plant2\n    params: {ticks: 200, rate_hz: 10.0, \
             robot_file: r.yaml, initial_pose: [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]}\n    remaps: {estop: /stop}\n\
             scenario: {ends_with: cdpm_plant}\n",
        )
        .unwrap();
        let entry = &launch.nodes[0];
        let parsed = cdpm_ros::args::parse(entry.command_line(&launch.namespace)).unwrap();
        assert_eq!(parsed.ros, entry.ros_args(&launch.namespace));
        // Its four parameters and the time base the launcher adds (lockstep: sim time).
        assert_eq!(parsed.ros.param_rules.len(), 5);
        assert_eq!(entry.node_name(), "plant2");
    }

    #[test]
    fn errors_name_the_field() {
        let unknown_key = parse("nodes: []\nscenario: {ends_with: x}\nextra: 1\n").unwrap_err();
        assert!(
            unknown_key.starts_with("launch file F: extra: unknown field `extra`"),
            "{unknown_key}"
        );
        let bad_exe = parse("nodes:\n  - executable: cdpm_fly\nscenario: {ends_with: cdpm_fly}\n")
            .unwrap_err();
        assert!(
            bad_exe.starts_with("launch file F: nodes[0].executable: unknown \"cdpm_fly\""),
            "{bad_exe}"
        );
        let bad_value = parse(
            "nodes:\n  - executable: cdpm_plant\n    params: {gains: [1, a]}\nscenario: {ends_with: cdpm_plant}\n",
        )
        .unwrap_err();
        assert_eq!(
            bad_value,
            "launch file F: nodes[0].params.gains: an array mixes types; ROS arrays hold one type"
        );
        let no_end =
            parse("nodes:\n  - executable: cdpm_plant\nscenario: {ends_with: cdpm_tension}\n")
                .unwrap_err();
        assert_eq!(
            no_end,
            "launch file F: scenario.ends_with: no node runs \"cdpm_tension\""
        );
    }

    #[test]
    fn every_node_runs_on_the_plants_time_base() {
        let plant = |mode: &str, extra: &str| {
            format!(
                "nodes:\n  - executable: cdpm_plant\n    params: {{mode: {mode}}}\n  - executable: cdpm_tension\n{extra}scenario: {{ends_with: cdpm_plant}}\n"
            )
        };
        let sim_time = |launch: &LaunchFile| -> Vec<Option<bool>> {
            launch
                .nodes
                .iter()
                .map(|n| n.params.get("use_sim_time").and_then(|v| v.as_bool()))
                .collect()
        };
        let lockstep = parse(&plant("lockstep", "")).unwrap();
        assert_eq!(sim_time(&lockstep), [Some(true), Some(true)]);
        let realtime = parse(&plant("realtime", "")).unwrap();
        assert_eq!(sim_time(&realtime), [Some(false), Some(false)]);
        assert!(
            realtime.nodes[1]
                .command_line("/cdpm")
                .contains(&"use_sim_time:=false".to_owned())
        );
        let mut processes = realtime.clone();
        processes.wait_for_readers().unwrap();
        // The tension node's one reader of joint_states, and the recorder's.
        assert_eq!(
            processes.nodes[0].params["wait_for_readers"],
            serde_norway::Value::from(2_u64)
        );
        let agrees = parse(&plant("realtime", "    params: {use_sim_time: false}\n")).unwrap();
        assert_eq!(sim_time(&agrees), [Some(false), Some(false)]);
        assert_eq!(
            parse(&plant("realtime", "    params: {use_sim_time: true}\n")).unwrap_err(),
            "launch file F: nodes[1].params.use_sim_time: true contradicts the plant's mode: \
             a realtime run is on the system clock (use_sim_time: false)"
        );
        assert_eq!(
            parse(&plant("fast", "")).unwrap_err(),
            "launch file F: nodes[0].params.mode: \"fast\" is not one of lockstep, realtime"
        );
    }
}
