//! The `cdpm_description` binary as a user runs it: over DDS it serves late joiners the robot
//! file and the rail frames, reports on `/diagnostics` and `/rosout`, and leaves the graph
//! cleanly on SIGTERM or SIGINT; bad input stops it with a message naming what was wrong.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use cdpm_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus};
use cdpm_msgs::std_msgs;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_ros::RosContext;
use cdpm_ros::args::RosArgs;
use cdpm_ros::discovery::{DdsEnvironment, DiscoveryRange};
use cdpm_ros::names::{
    DIAGNOSTICS, PLATFORM_DESCRIPTION, ROBOT_CONFIG, ROBOT_DESCRIPTION, TF_STATIC,
};
use cdpm_ros::node::NodeSetup;
use cdpm_test_harness::isolation::rerun_isolated;
use ros2_client::dds::Subscription;
use ros2_client::log::Log;

const BINARY: &str = env!("CARGO_BIN_EXE_cdpm_description");
const DOMAIN: u16 = 41;

fn robot_file() -> String {
    format!(
        "{}/../../params/robots/thesis_8cable.yaml",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// The node process, with its stderr collected as it comes.
struct Running {
    child: Child,
    stderr: Arc<Mutex<String>>,
    reader: Option<std::thread::JoinHandle<()>>,
}

fn spawn(args: &[&str], domain: &str) -> Running {
    let mut child = Command::new(BINARY)
        .args(args)
        .env("ROS_DOMAIN_ID", domain)
        .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
        .env_remove("ROS_LOCALHOST_ONLY")
        .env_remove("RUST_LOG")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pipe = child.stderr.take().unwrap();
    let stderr = Arc::new(Mutex::new(String::new()));
    let sink = Arc::clone(&stderr);
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines().map_while(Result::ok) {
            let mut text = sink.lock().unwrap();
            text.push_str(&line);
            text.push('\n');
        }
    });
    Running {
        child,
        stderr,
        reader: Some(reader),
    }
}

impl Running {
    /// Waits until the node has written `text` on stderr.
    fn wait_for(&self, text: &str, limit: Duration) {
        let deadline = Instant::now() + limit;
        while !self.stderr.lock().unwrap().contains(text) {
            assert!(
                Instant::now() < deadline,
                "no {text:?} on stderr within {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

/// Waits for exit (at most `limit`) and returns the status and stderr.
fn finish(mut running: Running, limit: Duration) -> (ExitStatus, String) {
    let deadline = Instant::now() + limit;
    let status = loop {
        if let Some(status) = running.child.try_wait().unwrap() {
            break status;
        }
        assert!(
            Instant::now() < deadline,
            "cdpm_description did not exit within {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    if let Some(reader) = running.reader.take() {
        reader.join().unwrap();
    }
    let stderr = running.stderr.lock().unwrap().clone();
    (status, stderr)
}

/// Everything available on `subscription` within `limit`, polled until `enough` says so.
async fn collect<M: serde::de::DeserializeOwned + 'static>(
    subscription: &Subscription<M>,
    limit: Duration,
    enough: impl Fn(&[M]) -> bool,
) -> Vec<M> {
    let deadline = Instant::now() + limit;
    let mut messages = Vec::new();
    while Instant::now() < deadline && !enough(&messages) {
        while let Ok(Some((message, _))) = subscription.take() {
            messages.push(message);
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    messages
}

fn kill(running: &Running, signal: &str) {
    let status = Command::new("kill")
        .args([signal, &running.child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn serves_late_joiners_reports_and_leaves_cleanly_on_each_signal() {
    if rerun_isolated(
        "serves_late_joiners_reports_and_leaves_cleanly_on_each_signal",
        "",
    ) {
        return;
    }
    cdpm_test_harness::runtime().block_on(async {
        let expected_text = std::fs::read_to_string(robot_file()).unwrap();
        let robot = cdpm_core::Robot::from_yaml(&expected_text).unwrap();
        let expected = [
            (
                ROBOT_DESCRIPTION,
                cdpm_description::urdf::robot_urdf(&robot),
            ),
            (
                PLATFORM_DESCRIPTION,
                cdpm_description::urdf::platform_urdf(&robot),
            ),
            (ROBOT_CONFIG, expected_text.clone()),
        ];
        for (signal, said) in [
            ("-TERM", "stopping on SIGTERM"),
            ("-INT", "stopping on SIGINT"),
        ] {
            let args = [
                "--ros-args",
                "-r",
                "__ns:=/cdpm",
                "-p",
                &format!("robot_file:={}", robot_file()),
            ];
            let child = spawn(
                &args.iter().map(|a| a.as_ref()).collect::<Vec<&str>>(),
                &DOMAIN.to_string(),
            );
            // The observer joins after the node has published: transient-local serves it.
            child.wait_for("published thesis_8cable", Duration::from_secs(30));
            let environment = DdsEnvironment {
                domain_id: DOMAIN,
                range: DiscoveryRange::Localhost,
            };
            let context = RosContext::new(environment).unwrap();
            let observer_args = RosArgs::in_namespace("/cdpm");
            let mut observer = NodeSetup::<()>::resolve("observer", &observer_args)
                .unwrap()
                .graph_events(true)
                .start(&context)
                .unwrap();
            let texts: Vec<_> = expected
                .iter()
                .map(|(spec, _)| observer.subscription::<std_msgs::String>(spec).unwrap())
                .collect();
            let description = &texts[0];
            let tf_static = observer.subscription::<TFMessage>(&TF_STATIC).unwrap();
            let diagnostics = observer
                .subscription::<DiagnosticArray>(&DIAGNOSTICS)
                .unwrap();
            let rosout_topic = context.inner().get_rosout_topic();
            let rosout: Subscription<Log> = observer
                .inner()
                .create_subscription(&rosout_topic, None)
                .unwrap();

            for (subscription, (spec, text)) in texts.iter().zip(&expected) {
                let heard = collect(subscription.dds(), Duration::from_secs(15), |m| {
                    !m.is_empty()
                })
                .await;
                assert_eq!(
                    heard.first().map(|m| m.data.as_str()),
                    Some(text.as_str()),
                    "{}",
                    spec.name
                );
            }
            let frames = collect(tf_static.dds(), Duration::from_secs(5), |m| !m.is_empty()).await;
            let names: Vec<&str> = frames[0]
                .transforms
                .iter()
                .map(|t| t.child_frame_id.as_str())
                .collect();
            let anchors: Vec<String> = (1..=8).map(|i| format!("anchor_{i}")).collect();
            let anchors: Vec<&str> = anchors.iter().map(String::as_str).collect();
            assert_eq!(names[..4], ["rail_1", "rail_2", "rail_3", "rail_4"]);
            assert_eq!(names[4..], anchors[..]);
            let mine = |s: &DiagnosticStatus| s.name == "cdpm/cdpm_description";
            let statuses = collect(diagnostics.dds(), Duration::from_secs(5), |m| {
                m.iter()
                    .flat_map(|a| &a.status)
                    .any(|s| mine(s) && s.message.starts_with("publishing"))
            })
            .await;
            let status = statuses
                .iter()
                .flat_map(|a| &a.status)
                .rfind(|s| mine(s))
                .unwrap()
                .clone();
            assert_eq!(
                (status.level, status.message.as_str()),
                (DiagnosticStatus::OK, "publishing thesis_8cable")
            );
            assert!(
                status
                    .values
                    .iter()
                    .any(|kv| kv.key == "cables" && kv.value == "8"),
                "{status:?}"
            );

            assert_eq!(description.dds().get_publisher_count(observer.inner()), 1);
            kill(&child, signal);
            let logs = collect(&rosout, Duration::from_secs(5), |m| {
                m.iter().any(|l| l.get_msg() == said)
            })
            .await;
            let seen: Vec<&str> = logs.iter().map(|l| l.get_msg()).collect();
            let line = logs
                .iter()
                .find(|l| l.get_msg() == said)
                .unwrap_or_else(|| panic!("the stop is not on /rosout: {seen:?}"));
            assert_eq!(line.name(), "cdpm.cdpm_description");

            let (status, stderr) = finish(child, Duration::from_secs(5));
            assert!(status.success(), "{signal}: exit {status}\n{stderr}");
            assert!(
                stderr.contains(&format!("] [cdpm.cdpm_description]: {said}")),
                "{stderr}"
            );
            assert!(stderr.contains("[INFO] ["), "ROS console format: {stderr}");
            assert!(
                !stderr.contains("ERROR"),
                "a clean stop reports no error: {stderr}"
            );

            // An orderly leave: the observer stops counting the publisher at once, not after a
            // lease of many seconds.
            let left = Instant::now();
            while description.dds().get_publisher_count(observer.inner()) > 0 {
                assert!(
                    left.elapsed() < Duration::from_secs(3),
                    "the node did not leave the graph"
                );
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            observer.shutdown().await;
        }
    });
}

fn params_file(text: &str) -> tempfile::NamedTempFile {
    let file = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(file.path(), text).unwrap();
    file
}

/// Runs the binary with `args` in `domain` and returns its exit code and last stderr line.
fn run_failing(args: &[&str], domain: &str) -> (i32, String) {
    let (status, stderr) = finish(spawn(args, domain), Duration::from_secs(10));
    let last = stderr.lines().last().unwrap_or_default().to_owned();
    (status.code().unwrap(), last)
}

#[test]
fn bad_input_stops_it_with_a_message_naming_the_problem() {
    if rerun_isolated("bad_input_stops_it_with_a_message_naming_the_problem", "") {
        return;
    }
    // Given to the node by name: a typo (under `/**` it would be ignored, as rclcpp does).
    let unknown = params_file("/cdpm/cdpm_description:\n  ros__parameters:\n    robot: x.yaml\n");
    let unknown_arg = format!("{}", unknown.path().display());
    let (code, message) = run_failing(
        &[
            "--ros-args",
            "-r",
            "__ns:=/cdpm",
            "--params-file",
            &unknown_arg,
        ],
        "41",
    );
    assert_eq!(code, 1);
    assert_eq!(
        message,
        format!(
            "cdpm_description: params file {unknown_arg}: unknown parameter 'robot' for node \
             /cdpm/cdpm_description (it has: robot_file)"
        )
    );

    let (code, message) = run_failing(&["--ros-args", "-p", "robot_file:=3"], "41");
    assert_eq!(
        (code, message.as_str()),
        (
            1,
            "cdpm_description: -p: parameter 'robot_file': expected string, got integer"
        )
    );

    let (code, message) = run_failing(&[], "41");
    assert_eq!(code, 1);
    assert!(
        message.ends_with(
            "parameter 'robot_file': not set; give the robot YAML file with -p robot_file:=FILE"
        ),
        "{message}"
    );

    let (code, message) = run_failing(&["--ros-args", "--param"], "41");
    assert_eq!(
        (code, message.as_str()),
        (2, "cdpm_description: ROS argument --param needs a value")
    );

    let good_robot = format!("robot_file:={}", robot_file());
    let (code, message) = run_failing(&["--ros-args", "-p", &good_robot], "300");
    assert_eq!(code, 1);
    assert_eq!(
        message,
        "cdpm_description: environment variable ROS_DOMAIN_ID=\"300\": expected an integer from 0 to 232"
    );

    let (code, message) = run_failing(&["--ros-args", "-p", "robot_file:=missing.yaml"], "41");
    assert_eq!(code, 1);
    assert!(
        message.starts_with(
            "cdpm_description: config: parameter 'robot_file': missing.yaml: No such file"
        ),
        "{message}"
    );

    // A robot file with a bad value: named down to the field, before the node joins the graph.
    let text = std::fs::read_to_string(robot_file()).unwrap();
    let bad = params_file(&text.replacen(
        "tension_limits: [20.0, 120.0]",
        "tension_limits: [130.0, 120.0]",
        1,
    ));
    let robot_arg = format!("robot_file:={}", bad.path().display());
    let (code, message) = run_failing(&["--ros-args", "-p", &robot_arg], "41");
    assert_eq!(code, 1);
    assert_eq!(
        message,
        format!(
            "cdpm_description: config: parameter 'robot_file': {}: cables[0].tension_limits: min 130 > max 120",
            bad.path().display()
        )
    );
}
