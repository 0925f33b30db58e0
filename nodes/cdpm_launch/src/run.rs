//! Running a launch file: start the nodes (as processes, or composed in this process on one
//! participant), record, end with the scenario, take everything down, summarise.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::pin::Pin;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use cdpm_core::simulate::Summary;
use cdpm_nodes::{
    collision_monitor, command_guard, human_sim, kinematics, markers, plant, reconfiguration,
    tension, trajectory, workspace,
};
use cdpm_ros::node::NodeSetup;
use cdpm_ros::params::NodeConfig;
use cdpm_ros::shutdown::StopSignals;
use cdpm_ros::{RosContext, RosNode};
use futures::stream::FuturesUnordered;
use futures::{FutureExt, StreamExt};

use crate::launch_file::{LaunchFile, NodeEntry};
use crate::live::StatusLine;
use crate::mcap_file::{McapFile, Metadata};
use crate::recorder::{self, SharedRecording};
use crate::summary;

/// How long the recorder may take to receive the last tick's messages after the run ends.
const RECORDING_GRACE: Duration = Duration::from_secs(5);
/// How long a node may take to stop after SIGINT before it is killed.
const STOP_GRACE: Duration = Duration::from_secs(5);
/// How often child processes are polled.
const POLL: Duration = Duration::from_millis(20);

/// How the nodes run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// One process per node, from the binaries beside the launcher.
    Processes,
    /// All nodes in this process, on one DDS participant.
    Compose,
}

/// What a finished run produced.
#[derive(Debug)]
pub struct Outcome {
    /// The summary (also in `summary.json`); `None` only when Ctrl-C came before the first
    /// tick, with nothing to summarize.
    pub summary: Option<Summary>,
    /// Where the run's files are.
    pub directory: PathBuf,
    /// Whether Ctrl-C ended it (the summary covers what ran until then).
    pub interrupted: bool,
}

/// Why the run ended.
#[derive(Debug, PartialEq)]
enum Ending {
    /// The scenario's node finished.
    Scenario,
    /// A node failed, or the recorder, or the time limit passed.
    Failed(String),
    /// SIGINT or SIGTERM.
    Interrupted,
}

type NodeFuture<'a> = Pin<Box<dyn Future<Output = (String, Result<(), String>)> + 'a>>;

/// The node of `entry` with config `C`, resolved now (a bad parameter fails the launch before
/// anything runs) and started when the returned future is first polled.
fn composed<'a, C: NodeConfig>(
    entry: &NodeEntry,
    namespace: &str,
    context: &RosContext,
    serve: impl AsyncFnOnce(&mut RosNode<C>) -> Result<(), String> + 'a,
) -> Result<NodeFuture<'a>, String> {
    let name = entry.node_name().to_owned();
    let setup = NodeSetup::<C>::resolve(&entry.executable, &entry.ros_args(namespace))
        .map_err(|e| format!("{name}: {e}"))?;
    let context = context.clone();
    Ok(async move {
        let mut node = match setup.start(&context) {
            Ok(node) => node,
            Err(e) => return (name, Err(e.to_string())),
        };
        let result = serve(&mut node).await;
        node.shutdown().await;
        (name, result)
    }
    .boxed_local())
}

/// The node of `entry` running in this process.
fn compose<'a>(
    entry: &NodeEntry,
    namespace: &str,
    context: &RosContext,
) -> Result<NodeFuture<'a>, String> {
    match entry.executable.as_str() {
        "cdpm_plant" => composed(entry, namespace, context, plant::serve),
        "cdpm_command_guard" => composed(entry, namespace, context, command_guard::serve),
        "cdpm_trajectory" => composed(entry, namespace, context, trajectory::serve),
        "cdpm_collision_monitor" => composed(entry, namespace, context, collision_monitor::serve),
        "cdpm_reconfiguration" => composed(entry, namespace, context, reconfiguration::serve),
        "cdpm_kinematics" => composed(entry, namespace, context, kinematics::serve),
        "cdpm_tension" => composed(entry, namespace, context, tension::serve),
        "cdpm_human_sim" => composed(entry, namespace, context, human_sim::serve),
        "cdpm_description" => composed(entry, namespace, context, cdpm_description::serve),
        "cdpm_markers" => composed(entry, namespace, context, markers::serve),
        "cdpm_workspace" => composed(entry, namespace, context, workspace::serve),
        other => Err(format!("{other}: not a cdpm node")),
    }
}

/// A node process and its name.
struct Process {
    name: String,
    executable: String,
    child: Child,
}

fn spawn(entry: &NodeEntry, namespace: &str, binaries: &Path) -> Result<Process, String> {
    let path = binaries.join(&entry.executable);
    let child = Command::new(&path)
        .args(entry.command_line(namespace))
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| {
            format!(
                "{}: cannot start {}: {e}",
                entry.node_name(),
                path.display()
            )
        })?;
    Ok(Process {
        name: entry.node_name().to_owned(),
        executable: entry.executable.clone(),
        child,
    })
}

/// Sends SIGINT to every process still running, waits, then kills what is left; says which
/// nodes did not stop cleanly (killed after [`STOP_GRACE`], or a failing exit).
fn stop(processes: &mut [Process]) -> Result<(), String> {
    for process in processes.iter_mut() {
        if matches!(process.child.try_wait(), Ok(None)) {
            // `kill -INT` rather than a raw signal call: no unsafe code in this crate.
            Command::new("kill")
                .args(["-INT", &process.child.id().to_string()])
                .status()
                .ok();
        }
    }
    let deadline = Instant::now() + STOP_GRACE;
    let mut unclean = Vec::new();
    for process in processes.iter_mut() {
        while matches!(process.child.try_wait(), Ok(None)) && Instant::now() < deadline {
            std::thread::sleep(POLL);
        }
        match process.child.try_wait() {
            Ok(Some(status)) if status.success() => {}
            Ok(Some(status)) => unclean.push(format!("node {} exited: {status}", process.name)),
            _ => {
                process.child.kill().ok();
                process.child.wait().ok();
                unclean.push(format!(
                    "node {} did not stop within {} s of SIGINT: killed",
                    process.name,
                    STOP_GRACE.as_secs()
                ));
            }
        }
    }
    if unclean.is_empty() {
        Ok(())
    } else {
        Err(unclean.join("; "))
    }
}

/// The robot file the plant (or the guard of a real robot) runs on (its `robot_file`).
fn robot_of(launch: &LaunchFile) -> Result<cdpm_core::Robot, String> {
    let holder = launch
        .robot_node_index()
        .map(|i| &launch.nodes[i])
        .ok_or("the launch file has no cdpm_plant (or cdpm_command_guard): nothing to summarise")?;
    let path = holder
        .params
        .get("robot_file")
        .and_then(|v| v.as_str())
        .ok_or_else(|| format!("{}: robot_file not set", holder.executable))?;
    cdpm_nodes::load_robot(path)
}

/// The reconfiguration policy the run's rule node uses (its `policy` parameter).
fn policy_of(launch: &LaunchFile) -> &'static str {
    let chosen = launch
        .nodes
        .iter()
        .find(|n| n.executable == "cdpm_reconfiguration")
        .and_then(|n| n.params.get("policy"))
        .and_then(|v| v.as_str());
    match chosen {
        Some("predictive") => "predictive",
        _ => "thesis",
    }
}

/// The MCAP metadata of a run: the launch file and how it ran, the robot file, the source.
fn run_metadata(launch_path: &Path, launch: &LaunchFile, mode: Mode) -> Metadata {
    let read =
        |path: &Path| std::fs::read_to_string(path).unwrap_or_else(|e| format!("unreadable: {e}"));
    let mut run = BTreeMap::new();
    run.insert("launch_file".to_owned(), launch_path.display().to_string());
    run.insert("launch_file_text".to_owned(), read(launch_path));
    run.insert("mode".to_owned(), format!("{mode:?}").to_lowercase());
    run.insert("namespace".to_owned(), launch.namespace.clone());
    // What the stamps are: sim time from zero on the plant's /clock, or the system clock.
    let time_base = match launch.plant_mode() {
        Ok(cdpm_nodes::plant::PlantMode::Realtime) => "system_clock",
        _ => "sim_time",
    };
    run.insert("time_base".to_owned(), time_base.to_owned());
    let mut robot = BTreeMap::new();
    if let Some(path) = launch
        .nodes
        .iter()
        .find_map(|n| n.params.get("robot_file").and_then(|v| v.as_str()))
    {
        robot.insert("robot_file".to_owned(), path.to_owned());
        robot.insert("robot_file_text".to_owned(), read(Path::new(path)));
    }
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
    };
    let mut source = BTreeMap::new();
    source.insert(
        "git_revision".to_owned(),
        git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into()),
    );
    let dirty = git(&["status", "--porcelain"]).is_some_and(|s| !s.is_empty());
    source.insert("git_dirty".to_owned(), dirty.to_string());
    source.insert(
        "cdpm_version".to_owned(),
        env!("CARGO_PKG_VERSION").to_owned(),
    );
    vec![
        ("cdpm_run", run),
        ("cdpm_robot", robot),
        ("cdpm_source", source),
    ]
}

/// Runs `launch_path` in `mode`, writing `<name>/run.mcap` and `<name>/summary.json` under
/// `runs_root`.
pub async fn launch(launch_path: &Path, mode: Mode, runs_root: &Path) -> Result<Outcome, String> {
    // Caught from here on: a Ctrl-C while the graph starts still takes it down in order.
    let mut signals =
        StopSignals::catch().map_err(|e| format!("cannot catch SIGINT and SIGTERM: {e}"))?;
    let mut launch = LaunchFile::load(launch_path)?;
    if mode == Mode::Processes {
        launch.wait_for_readers()?;
    }
    let robot = robot_of(&launch)?;
    let name = launch_path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("run")
        .to_owned();
    let directory = runs_root.join(&name);
    std::fs::create_dir_all(&directory).map_err(|e| format!("{}: {e}", directory.display()))?;

    let context = RosContext::from_process_environment().map_err(|e| e.to_string())?;
    let context = match mode {
        // The nodes and the recorder.
        Mode::Compose => context.composing(launch.nodes.len() + 1),
        Mode::Processes => context,
    };
    let mut recorder_args = cdpm_ros::args::RosArgs::in_namespace(&launch.namespace);
    // A real robot's states are its driver's: recorded as the graph takes them.
    if let Some(driver) = launch.joint_states_writer() {
        recorder_args = recorder_args.with_param(
            cdpm_ros::params::JOINT_STATES_WRITER,
            cdpm_ros::params::ParamValue::String(driver.to_owned()),
        );
    }
    let mut recorder_node = RosNode::<()>::start(&context, "cdpm_recorder", &recorder_args)
        .map_err(|e| e.to_string())?;
    // Written as the run goes: what was recorded survives a failed or killed launcher.
    let mcap = McapFile::create(
        &directory.join("run.mcap"),
        &run_metadata(launch_path, &launch, mode),
    )?;
    let recording: SharedRecording =
        Arc::new(Mutex::new(summary::Recording::new(robot.cable_count())));
    // Boxed, so that dropping it closes its senders to the file.
    let mut recording_task =
        Box::pin(recorder::record(&mut recorder_node, recording.clone(), mcap.sender()).fuse());

    // The robot's holder's name, from its command line alone: a bad parameter is its own to
    // report.
    let holder = launch
        .robot_node_index()
        .map(|i| &launch.nodes[i])
        .ok_or("the launch file has no cdpm_plant (or cdpm_command_guard)")?;
    let simulated = holder.executable == "cdpm_plant";
    let holder = cdpm_ros::node::node_name(&holder.executable, &holder.ros_args(&launch.namespace))
        .map_err(|e| format!("{}: {e}", holder.node_name()))?
        .fully_qualified_name();
    let mut processes = Vec::new();
    let mut composed_nodes: FuturesUnordered<NodeFuture<'_>> = FuturesUnordered::new();
    let binaries = std::env::current_exe()
        .map_err(|e| format!("where is cdpm_launch? {e}"))?
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    for entry in &launch.nodes {
        match mode {
            Mode::Processes => match spawn(entry, &launch.namespace, &binaries) {
                Ok(process) => processes.push(process),
                Err(e) => {
                    if let Err(unclean) = stop(&mut processes) {
                        eprintln!("cdpm_launch: {unclean}");
                    }
                    return Err(e);
                }
            },
            // The nodes and the recorder share the launcher's participant: the recorder hears
            // every tick through the process, from the first (a lockstep run can be over before
            // discovery between two participants is done), and the graph outside over DDS.
            Mode::Compose => composed_nodes.push(compose(entry, &launch.namespace, &context)?),
        }
    }

    // Brought up as after power-up: the managed nodes activated (the robot's holder last), a
    // simulated plant's e-stop reset; a real robot's guard only by a person who sees the robot.
    // A node that does not come up ends the run; so does one restarted later.
    let managed_name = |entry: &NodeEntry| {
        cdpm_nodes::MANAGED_NODES
            .contains(&entry.executable.as_str())
            .then(|| {
                cdpm_ros::node::node_name(&entry.executable, &entry.ros_args(&launch.namespace))
            })
            .and_then(Result::ok)
            .map(|name| name.fully_qualified_name())
    };
    let mut managed: Vec<String> = launch.nodes.iter().filter_map(managed_name).collect();
    managed.sort_by_key(|name| *name == holder);
    let (bring_up_failures, mut failed_bring_ups) = tokio::sync::mpsc::unbounded_channel();
    let bring_up = {
        let (namespace, failures) = (launch.namespace.clone(), bring_up_failures.clone());
        tokio::spawn(async move {
            let reset_plant = simulated.then_some(holder.as_str());
            match crate::bring_up::bring_up(&namespace, &managed, reset_plant).await {
                Err(e) => {
                    failures.send(e).ok();
                }
                Ok(brought_up) => match brought_up.reset {
                    None => eprintln!(
                        "cdpm_launch: the command guard holds the robot until its e-stop is reset by someone who sees it: `ros2 service call {holder}/reset_estop std_srvs/srv/Trigger`"
                    ),
                    Some(Ok(done)) => eprintln!(
                        "cdpm_launch: the plant starts with its e-stop latched; cdpm_launch reset it: {done}"
                    ),
                    Some(Err(e)) => eprintln!(
                        "cdpm_launch: the plant's e-stop was not reset ({e}): it stays stopped until `ros2 service call {holder}/reset_estop std_srvs/srv/Trigger`"
                    ),
                },
            }
        })
    };
    let mut bring_ups = vec![bring_up];

    let deadline = match launch.scenario.timeout_s {
        0.0 => futures::future::pending().left_future(),
        limit => tokio::time::sleep(Duration::from_secs_f64(limit)).right_future(),
    };
    let mut deadline = std::pin::pin!(deadline.fuse());
    let mut interrupt = std::pin::pin!(signals.next().fuse());
    // Respawning nodes waiting to be started again: when, and which.
    let mut restarts: Vec<(Instant, &NodeEntry)> = Vec::new();
    let mut status = StatusLine::new(launch.plant_ticks());
    let ending = loop {
        status.show(|| recording.lock().unwrap_or_else(|e| e.into_inner()).live());
        // A process that ended: the scenario's end, or a failure.
        let mut exited = None;
        for process in &mut processes {
            if let Ok(Some(status)) = process.child.try_wait() {
                exited = Some((process.name.clone(), process.executable.clone(), status));
                break;
            }
        }
        if let Some((name, executable, status)) = exited {
            processes.retain(|p| p.name != name);
            if status.success() && executable == launch.scenario.ends_with {
                break Ending::Scenario;
            }
            let failure = format!("node {name} ({executable}) exited: {status}");
            match launch.nodes.iter().find(|n| n.node_name() == name) {
                Some(entry) if entry.respawn => {
                    eprintln!(
                        "cdpm_launch: {failure}; restarting it in {} s",
                        entry.respawn_delay_s
                    );
                    let due = Instant::now() + Duration::from_secs_f64(entry.respawn_delay_s);
                    restarts.push((due, entry));
                }
                _ => break Ending::Failed(failure),
            }
        }
        if let Some(position) = restarts.iter().position(|(due, _)| Instant::now() >= *due) {
            let (_, entry) = restarts.swap_remove(position);
            match spawn(entry, &launch.namespace, &binaries) {
                Ok(process) => processes.push(process),
                Err(e) => break Ending::Failed(e),
            }
            if let Some(name) = managed_name(entry) {
                let (namespace, failures) = (launch.namespace.clone(), bring_up_failures.clone());
                bring_ups.push(tokio::spawn(async move {
                    if let Err(e) = crate::bring_up::bring_up(&namespace, &[name], None).await {
                        failures.send(e).ok();
                    }
                }));
            }
        }
        tokio::select! {
            finished = composed_nodes.next(), if !composed_nodes.is_empty() => {
                if let Some((node, result)) = finished {
                    let is_end = launch.nodes.iter().any(|n| n.node_name() == node && n.executable == launch.scenario.ends_with);
                    match result {
                        Ok(()) if is_end => break Ending::Scenario,
                        Ok(()) => break Ending::Failed(format!("node {node} stopped before the scenario ended")),
                        Err(e) => break Ending::Failed(format!("node {node} failed: {e}")),
                    }
                }
            }
            recorded = &mut recording_task => break Ending::Failed(match recorded {
                Ok(()) => "the recorder stopped".into(),
                Err(e) => format!("the recorder failed: {e}"),
            }),
            _ = tokio::time::sleep(POLL) => {}
            failed = failed_bring_ups.recv() => if let Some(failure) = failed {
                break Ending::Failed(failure);
            },
            _ = &mut deadline => break Ending::Failed(format!("the scenario did not end within {} s", launch.scenario.timeout_s)),
            _ = &mut interrupt => break Ending::Interrupted,
        }
    };

    status.finish();
    // Keep recording a while: after the end, until the last tick's messages are in; after a
    // failure, so the recording shows how the rest of the graph reacted.
    let (linger, until_complete) = match &ending {
        Ending::Scenario => (RECORDING_GRACE, true),
        Ending::Failed(failure) => {
            eprintln!(
                "cdpm_launch: {failure}; recording {} s more, then stopping the graph",
                launch.scenario.after_failure_s
            );
            (
                Duration::from_secs_f64(launch.scenario.after_failure_s),
                false,
            )
        }
        Ending::Interrupted => (Duration::ZERO, false),
    };
    let linger_until = Instant::now() + linger;
    while Instant::now() < linger_until {
        if until_complete
            && recording
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .complete(launch.plant_ticks())
        {
            break;
        }
        tokio::select! {
            _ = &mut recording_task => break,
            _ = &mut interrupt => break,
            _ = tokio::time::sleep(POLL) => {}
            _ = composed_nodes.next(), if !composed_nodes.is_empty() => {}
        }
    }
    // The nodes' last messages (their goodbye log lines) are still recorded while they stop.
    let mut stopping = std::pin::pin!(tokio::task::spawn_blocking(move || stop(&mut processes)));
    loop {
        tokio::select! {
            stopped = &mut stopping => {
                if let Ok(Err(e)) = stopped {
                    eprintln!("cdpm_launch: {e}");
                }
                break;
            }
            _ = &mut recording_task => {}
        }
    }
    for bring_up in bring_ups {
        bring_up.abort();
    }
    drop(composed_nodes);
    // With the recording task go its subscriptions and its senders to the file.
    drop(recording_task);
    recorder_node.shutdown().await;
    mcap.finish()?;
    let recorded = recording.lock().unwrap_or_else(|e| e.into_inner()).clone();
    if let Ending::Failed(failure) = ending {
        return Err(failure);
    }

    let interrupted = ending == Ending::Interrupted;
    if interrupted && recorded.ticks() == 0 {
        return Ok(Outcome {
            summary: None,
            directory,
            interrupted,
        });
    }
    let mut summary = summary::summarize(&robot, policy_of(&launch), &recorded)?;
    if let Err(e) = summary.map_workspace(&robot) {
        eprintln!("cdpm_launch: the summary has no workspace volumes: {e}");
    }
    let path = directory.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(&path, json + "\n").map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Outcome {
        summary: Some(summary),
        directory,
        interrupted,
    })
}
