//! The managed nodes' lifecycle, driven by a client of its services as `ros2 lifecycle` would:
//! the plant alone through every transition, and the plant and the kinematics of a running
//! graph deactivated and activated again, the platform standing still while either is inactive.

mod support;

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use cdpm_msgs::lifecycle_msgs::{
    ChangeStateRequest, ChangeStateResponse, EmptyRequest, GetAvailableTransitionsResponse,
    GetStateResponse, Transition, TransitionEvent, service_type,
};
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_srvs::{TriggerRequest, TriggerResponse, trigger_type};
use cdpm_msgs::{RosMessage, cdpm::WinchCommand};
use cdpm_ros::args::RosArgs;
use cdpm_ros::discovery::{DdsEnvironment, DiscoveryRange};
use cdpm_ros::{RosContext, RosNode, names};
use cdpm_test_harness::isolation::rerun_isolated;
use futures::StreamExt;
use ros2_client::dds::Client;
use support::{edited_launch_file, launcher_for, node_binary, read_mcap, repo};

const DOMAIN: u16 = 85;
const PLANT: &str = "/cdpm/cdpm_plant";
const KINEMATICS: &str = "/cdpm/cdpm_kinematics";
/// Longest wait for one answer (discovery included).
const ANSWER_LIMIT: Duration = Duration::from_secs(20);

/// The realtime graphs take turns: two at once on a 2-core machine start ticks late.
static ONE_GRAPH: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A client of one managed node's lifecycle and, for the plant, its e-stop reset.
struct Managed {
    get_state: Client<EmptyRequest, GetStateResponse>,
    change_state: Client<ChangeStateRequest, ChangeStateResponse>,
    available: Client<EmptyRequest, GetAvailableTransitionsResponse>,
    reset: Option<Client<TriggerRequest, TriggerResponse>>,
}

/// Sends `call()`, a query, until an answer comes (one sent or answered before discovery has
/// matched the client and the server both ways is lost), within [`ANSWER_LIMIT`].
async fn answered<T, E: std::fmt::Debug, F: Future<Output = Result<T, E>>>(
    what: &str,
    call: impl Fn() -> F,
) -> T {
    let asking = async {
        loop {
            match tokio::time::timeout(Duration::from_millis(500), call()).await {
                Ok(Ok(answer)) => return answer,
                Ok(Err(_)) => tokio::time::sleep(Duration::from_millis(200)).await,
                Err(_) => {}
            }
        }
    };
    tokio::time::timeout(ANSWER_LIMIT, asking)
        .await
        .unwrap_or_else(|_| panic!("{what}: no answer within {ANSWER_LIMIT:?}"))
}

/// The answer to a request that must go once (a change, a reset), its services matched first.
async fn once<T, E: std::fmt::Debug>(what: &str, call: impl Future<Output = Result<T, E>>) -> T {
    tokio::time::timeout(ANSWER_LIMIT, call)
        .await
        .unwrap_or_else(|_| panic!("{what}: no answer within {ANSWER_LIMIT:?}"))
        .unwrap_or_else(|e| panic!("{what}: {e:?}"))
}

impl Managed {
    /// Once discovery has matched every service with this client.
    async fn matched(&self, node: &mut RosNode<()>) {
        let matching = async {
            self.get_state.wait_for_service(node.inner()).await;
            self.change_state.wait_for_service(node.inner()).await;
            self.available.wait_for_service(node.inner()).await;
            if let Some(reset) = &self.reset {
                reset.wait_for_service(node.inner()).await;
            }
        };
        tokio::time::timeout(ANSWER_LIMIT, matching)
            .await
            .expect("the node's services within the limit");
    }

    /// A client of `target`'s lifecycle, and of its `~/reset_estop` if it has one.
    fn of(node: &mut RosNode<()>, target: &str, has_reset: bool) -> Self {
        let service = |name: &str| format!("{target}/{name}");
        Self {
            get_state: node
                .client(&service("get_state"), &service_type("GetState"))
                .unwrap(),
            change_state: node
                .client(&service("change_state"), &service_type("ChangeState"))
                .unwrap(),
            available: node
                .client(
                    &service("get_available_transitions"),
                    &service_type("GetAvailableTransitions"),
                )
                .unwrap(),
            reset: has_reset.then(|| {
                node.client(&service("reset_estop"), &trigger_type())
                    .unwrap()
            }),
        }
    }

    async fn state(&self) -> String {
        answered("get_state", || {
            self.get_state.async_call_service(EmptyRequest::default())
        })
        .await
        .current_state
        .label
    }

    /// Asks for `label` (as `ros2 lifecycle set` does, id and label both given); whether it
    /// succeeded.
    async fn change(&self, label: &str) -> bool {
        let id = answered("get_available_transitions", || {
            self.available.async_call_service(EmptyRequest::default())
        })
        .await
        .available_transitions
        .iter()
        .find(|t| t.transition.label == label)
        .map_or(0, |t| t.transition.id);
        let request = ChangeStateRequest {
            transition: Transition {
                id,
                label: label.to_owned(),
            },
        };
        once(
            "change_state",
            self.change_state.async_call_service(request),
        )
        .await
        .success
    }

    async fn reset(&self) -> TriggerResponse {
        once(
            "reset_estop",
            self.reset
                .as_ref()
                .expect("a node with an e-stop")
                .async_call_service(TriggerRequest::default()),
        )
        .await
    }
}

fn client(name: &str) -> RosNode<()> {
    let environment = DdsEnvironment {
        domain_id: DOMAIN,
        range: DiscoveryRange::Localhost,
    };
    let context = RosContext::new(environment).unwrap();
    RosNode::<()>::start(&context, name, &RosArgs::in_namespace("/cdpm")).unwrap()
}

/// A subscription to `target`'s `~/transition_event`.
fn transition_events(
    node: &mut RosNode<()>,
    target: &str,
) -> ros2_client::Subscription<TransitionEvent> {
    let inner = node.inner();
    let name = ros2_client::Name::parse(&format!("{target}/transition_event")).unwrap();
    let qos = cdpm_ros::qos::Purpose::Command.subscription();
    let topic = inner
        .create_topic(&name, TransitionEvent::type_name(), &qos)
        .unwrap();
    inner
        .create_subscription::<TransitionEvent>(&topic, None)
        .unwrap()
}

/// Whether `stream` yields within `within`.
async fn yields<S: futures::Stream + Unpin>(stream: &mut S, within: Duration) -> bool {
    tokio::time::timeout(within, stream.next()).await.is_ok()
}

/// The plant alone, not brought up by anyone: unconfigured and silent until a client configures
/// and activates it; refusing transitions not valid from where it is, and resets while not
/// active; ticking only once active and reset; silent again once deactivated; unconfigured after
/// a cleanup; and gone, exit 0, after a shutdown. Each step is on `~/transition_event`.
#[test]
fn a_client_drives_the_plant_through_its_lifecycle_and_it_ticks_only_while_active() {
    if rerun_isolated(
        "a_client_drives_the_plant_through_its_lifecycle_and_it_ticks_only_while_active",
        "",
    ) {
        return;
    }
    let robot_file = repo().join("params/robots/thesis_8cable.yaml");
    // Whatever a failed test leaves goes with its PID namespace.
    let mut plant: Child = Command::new(node_binary("cdpm_plant"))
        .args(["--ros-args", "-r", "__ns:=/cdpm", "-p"])
        .arg(format!("robot_file:={}", robot_file.display()))
        .args(["-p", "mode:=realtime", "-p", "estop_listen_s:=0.0"])
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    cdpm_test_harness::runtime().block_on(async {
        let mut node = client("lifecycle_test");
        let managed = Managed::of(&mut node, PLANT, true);
        // Taken as they come, as (start, goal) labels.
        let events = transition_events(&mut node, PLANT);
        let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let taking = tokio::spawn({
            let seen = seen.clone();
            async move {
                let mut stream = std::pin::pin!(events.async_stream());
                while let Some(event) = stream.next().await {
                    match event {
                        Ok((e, _)) => seen
                            .lock()
                            .unwrap()
                            .push((e.start_state.label, e.goal_state.label)),
                        Err(e) => eprintln!("transition_event: {e:?}"),
                    }
                }
            }
        });
        let ticks = node
            .subscription::<JointState>(&names::JOINT_STATES)
            .unwrap();
        let mut ticks = Box::pin(ticks.async_stream());
        let quiet = Duration::from_secs(1);

        assert_eq!(managed.state().await, "unconfigured");
        managed.matched(&mut node).await;
        assert!(!managed.change("activate").await, "activated unconfigured");
        assert!(managed.change("configure").await);
        assert_eq!(managed.state().await, "inactive");
        let refused = managed.reset().await;
        assert!(
            !refused.success && refused.message.contains("not active"),
            "{refused:?}"
        );
        assert!(!yields(&mut ticks, quiet).await, "ticks while inactive");

        assert!(managed.change("activate").await);
        assert_eq!(managed.state().await, "active");
        // Active but latched, as after power-up: no tick before the reset.
        assert!(!yields(&mut ticks, quiet).await, "ticks before the reset");
        let released = managed.reset().await;
        assert!(released.success, "{released:?}");
        assert!(
            yields(&mut ticks, Duration::from_secs(5)).await,
            "no tick once active and reset"
        );

        assert!(managed.change("deactivate").await);
        assert_eq!(managed.state().await, "inactive");
        // What was in flight arrives; then nothing.
        while yields(&mut ticks, Duration::from_millis(300)).await {}
        assert!(!yields(&mut ticks, quiet).await, "ticks once deactivated");

        assert!(managed.change("cleanup").await);
        assert_eq!(managed.state().await, "unconfigured");
        assert!(managed.change("shutdown").await);
        // A finalized plant leaves.
        let exited = tokio::time::timeout(Duration::from_secs(10), async {
            loop {
                if let Ok(Some(status)) = plant.try_wait() {
                    return status;
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        })
        .await
        .expect("the plant did not exit after shutdown");
        assert!(exited.success(), "{exited}");

        // Each transition in two steps; the first ones may have come before discovery matched
        // this reader, so from the activation on. The last are in once the plant is gone.
        taking.abort();
        let seen = seen.lock().unwrap().clone();
        let expected: Vec<(String, String)> = [
            ("inactive", "activating"),
            ("activating", "active"),
            ("active", "deactivating"),
            ("deactivating", "inactive"),
            ("inactive", "cleaningup"),
            ("cleaningup", "unconfigured"),
            ("unconfigured", "shuttingdown"),
            ("shuttingdown", "finalized"),
        ]
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
        let from = seen
            .iter()
            .position(|e| e == &expected[0])
            .unwrap_or_else(|| panic!("no activation among {seen:?}"));
        assert_eq!(seen[from..], expected[..]);
        node.shutdown().await;
    });
}

/// `default.yaml` started, recording into `runs`.
fn default_graph(runs: &std::path::Path) -> Child {
    let file = edited_launch_file(runs, "default", |text| text);
    launcher_for(&file, runs, &DOMAIN.to_string())
        .spawn()
        .unwrap()
}

/// The plant of a running realtime graph (`default.yaml`), deactivated by a client mid-run and,
/// a second later, activated and reset again: while inactive it publishes nothing and the
/// platform stands still (the pose after equals the pose before); then the run goes on to its
/// 210 ticks and ends normally.
#[test]
fn a_deactivated_plant_stands_still_and_goes_on_once_activated_and_reset() {
    let _alone = ONE_GRAPH.lock();
    if rerun_isolated(
        "a_deactivated_plant_stands_still_and_goes_on_once_activated_and_reset",
        "",
    ) {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    let launcher = default_graph(runs.path());
    let inactive_for = Duration::from_secs(1);
    cdpm_test_harness::runtime().block_on(async {
        let mut node = client("lifecycle_test");
        let managed = Managed::of(&mut node, PLANT, true);
        let commands = node
            .subscription::<WinchCommand>(&names::WINCH_CMD)
            .unwrap();
        // Well under way: 20 winch commands.
        let heard = tokio::time::timeout(
            Duration::from_secs(60),
            commands
                .async_stream()
                .filter(|r| std::future::ready(r.is_ok()))
                .take(20)
                .count(),
        )
        .await;
        assert_eq!(heard, Ok(20), "the graph did not get going");
        managed.matched(&mut node).await;
        assert!(managed.change("deactivate").await);
        assert_eq!(managed.state().await, "inactive");
        tokio::time::sleep(inactive_for).await;
        assert!(managed.change("activate").await);
        let released = managed.reset().await;
        assert!(
            released.success && released.message.contains("deactivated"),
            "{released:?}"
        );
        node.shutdown().await;
    });
    let output = launcher.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let found = read_mcap(&runs.path().join("default/run.mcap"));
    // One state a tick: the tick the deactivation cut short ended as a stop.
    assert_eq!(found["counts"]["/cdpm/joint_states"], 210, "{stderr}");
    let stamps = support::tick_stamps(&found);
    let gaps: Vec<(usize, i64)> = stamps
        .windows(2)
        .enumerate()
        .map(|(k, pair)| (k, pair[1] - pair[0]))
        .filter(|(_, gap)| *gap > 500_000_000)
        .collect();
    assert_eq!(gaps.len(), 1, "one pause: {gaps:?}");
    let (before, gap) = gaps[0];
    assert!(
        gap >= inactive_for.as_nanos() as i64,
        "paused {gap} ns, shorter than it was inactive"
    );
    // Where the platform stood on the tick before the pause and on the first after it.
    let pose_at = |stamp: i64| {
        found["poses"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p[0] == stamp)
            .map(|p| {
                p.as_array().unwrap()[1..4]
                    .iter()
                    .map(|v| v.as_f64().unwrap())
                    .collect::<Vec<f64>>()
            })
            .unwrap_or_else(|| panic!("no pose stamped {stamp}"))
    };
    let (stood, went_on) = (pose_at(stamps[before]), pose_at(stamps[before + 1]));
    for (a, b) in stood.iter().zip(&went_on) {
        assert!(
            (a - b).abs() < 1e-9,
            "moved while inactive: {stood:?} -> {went_on:?}"
        );
    }
}

/// The kinematics of a running realtime graph (`default.yaml`), deactivated by a client mid-run
/// and activated again a second later: while inactive it sends no winch command and the
/// platform stands still (the plant holds on the lost commands); once active again the commands
/// come back and the run goes on to its 210 ticks and ends normally.
#[test]
fn a_deactivated_kinematics_sends_nothing_and_the_graph_goes_on_once_activated() {
    let _alone = ONE_GRAPH.lock();
    if rerun_isolated(
        "a_deactivated_kinematics_sends_nothing_and_the_graph_goes_on_once_activated",
        "",
    ) {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    let launcher = default_graph(runs.path());
    let quiet = cdpm_test_harness::runtime().block_on(async {
        let mut node = client("lifecycle_test");
        let managed = Managed::of(&mut node, KINEMATICS, false);
        let commands = node
            .subscription::<WinchCommand>(&names::WINCH_CMD)
            .unwrap();
        let mut commands = Box::pin(commands.async_stream());
        // Well under way: 20 winch commands.
        for _ in 0..20 {
            assert!(
                yields(&mut commands, Duration::from_secs(60)).await,
                "the graph did not get going"
            );
        }
        managed.matched(&mut node).await;
        assert!(managed.change("deactivate").await);
        assert_eq!(managed.state().await, "inactive");
        // What was in flight arrives; then nothing for a second.
        while yields(&mut commands, Duration::from_millis(300)).await {}
        let from = cdpm_ros::clock::wall_time().to_nanos();
        assert!(
            !yields(&mut commands, Duration::from_secs(1)).await,
            "a winch command while inactive"
        );
        let until = cdpm_ros::clock::wall_time().to_nanos();
        assert!(managed.change("activate").await);
        assert!(
            yields(&mut commands, Duration::from_secs(5)).await,
            "no winch command once active again"
        );
        node.shutdown().await;
        (from, until)
    });
    let output = launcher.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let found = read_mcap(&runs.path().join("default/run.mcap"));
    assert_eq!(found["counts"]["/cdpm/joint_states"], 210, "{stderr}");
    // The platform where the measured lengths put it, at every tick of the quiet second.
    let stood: Vec<Vec<f64>> = found["poses"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| (quiet.0..quiet.1).contains(&p[0].as_i64().unwrap()))
        .map(|p| support::floats(p)[1..4].to_vec())
        .collect();
    assert!(
        stood.len() >= 5,
        "{} ticks in the quiet second",
        stood.len()
    );
    for pose in &stood {
        for (a, b) in pose.iter().zip(&stood[0]) {
            assert!((a - b).abs() < 1e-9, "moved while inactive: {stood:?}");
        }
    }
}
