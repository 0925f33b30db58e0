//! A live parameter set over DDS while a node runs, as `ros2 param set` does, takes effect at the
//! node's next tick: the collision monitor's `threshold_m` (carried in every `clearance` pair; a
//! safety parameter, so named in `live_parameters` at start) and the tension node's `method`
//! (carried in every `tensions`). The ticks' own tests show each live parameter's effect; this
//! shows that the nodes' DDS layer hands the change to them. A safety parameter not so named,
//! the plant's `command_timeout_s`, is refused, and so is one beyond its hard bounds.

use std::time::Duration;

use cdpm_core::{Pose, Robot};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, RailCommand};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_nodes::collision_monitor::{self, CollisionConfig};
use cdpm_nodes::plant::PlantConfig;
use cdpm_nodes::tension::{self, TensionConfig};
use cdpm_ros::args::RosArgs;
use cdpm_ros::discovery::{DdsEnvironment, DiscoveryRange};
use cdpm_ros::params::ParamValue;
use cdpm_ros::{RosContext, RosNode, names};
use cdpm_test_harness::isolation::rerun_isolated;
use cdpm_test_harness::parameters;
use futures::{Stream, StreamExt};
use ros2_client::{MessageInfo, ParameterValue as WireValue};

const ROBOT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../params/robots/thesis_8cable.yaml"
);

/// The next sample of `samples`, within 20 s.
async fn next<M>(samples: &mut (impl Stream<Item = (M, MessageInfo)> + Unpin)) -> M {
    tokio::time::timeout(Duration::from_secs(20), samples.next())
        .await
        .expect("a sample within 20 s")
        .expect("the subscription goes on")
        .0
}

/// Tick k's inputs for both nodes: the commanded pose, the measured state, the rail command.
fn tick(robot: &Robot, k: i64) -> (PoseStamped, JointState, RailCommand) {
    let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
    let stamp = Time::from_nanos(k * 100_000_000);
    let (pose, rail, state) = cdpm_nodes::joints::standing_tick(robot, stamp, &pose, &pose);
    (pose, state, rail)
}

#[test]
fn a_live_parameter_set_over_dds_takes_effect_at_the_next_tick() {
    if rerun_isolated(
        "a_live_parameter_set_over_dds_takes_effect_at_the_next_tick",
        "",
    ) {
        return;
    }
    cdpm_test_harness::runtime().block_on(async {
        let environment = DdsEnvironment {
            domain_id: 48,
            range: DiscoveryRange::Localhost,
        };
        let context = || RosContext::new(environment).unwrap();
        let args = RosArgs::in_namespace("/cdpm")
            .with_param("robot_file", ParamValue::String(ROBOT.into()))
            .with_param("threshold_m", ParamValue::Double(0.1))
            .with_param(
                "live_parameters",
                ParamValue::StringArray(vec!["threshold_m".into()]),
            );
        let mut monitor: RosNode<CollisionConfig> =
            RosNode::start(&context(), "cdpm_collision_monitor", &args).unwrap();
        let args = RosArgs::in_namespace("/cdpm")
            .with_param("robot_file", ParamValue::String(ROBOT.into()));
        let mut allocation: RosNode<TensionConfig> =
            RosNode::start(&context(), "cdpm_tension", &args).unwrap();
        let args = RosArgs::in_namespace("/cdpm")
            .with_param("robot_file", ParamValue::String(ROBOT.into()));
        // Only asked about its parameters, which its services answer: it need not tick. The
        // test writes its joint_states: the monitor and the allocation take them from no other
        // node.
        let mut plant: RosNode<PlantConfig> =
            RosNode::start(&context(), "cdpm_plant", &args).unwrap();
        tokio::spawn(async move { collision_monitor::serve(&mut monitor).await });
        tokio::spawn(async move { tension::serve(&mut allocation).await });

        // The per-tick inputs from the nodes the tick contract names as their writers.
        let node_named = |name: &str| -> RosNode<()> {
            cdpm_ros::node::NodeSetup::resolve(name, &RosArgs::in_namespace("/cdpm"))
                .unwrap()
                .graph_events(true)
                .start(&context())
                .unwrap()
        };
        let mut trajectory = node_named("cdpm_trajectory");
        let mut reconfiguration = node_named("cdpm_reconfiguration");
        let poses = trajectory
            .publisher::<PoseStamped>(&names::POSE_CMD)
            .unwrap();
        let states = plant.publisher::<JointState>(&names::JOINT_STATES).unwrap();
        let rails = reconfiguration
            .publisher::<RailCommand>(&names::RAIL_CMD)
            .unwrap();
        let mut tool = node_named("param_tool");
        for node in [&mut trajectory, &mut reconfiguration, &mut tool] {
            node.publishers_ready().await.unwrap();
        }
        let clearance_subscription = tool.subscription::<Clearance>(&names::CLEARANCE).unwrap();
        let tension_subscription = tool
            .subscription::<CableTensions>(&names::TENSIONS)
            .unwrap();
        let log = tool.log().clone();
        let mut clearances = std::pin::pin!(clearance_subscription.decoded(&log));
        let mut tensions = std::pin::pin!(tension_subscription.decoded(&log));
        let robot = Robot::load(ROBOT).unwrap();
        let send = |k: i64| {
            let (pose, state, rail) = tick(&robot, k);
            poses.publish(pose).unwrap();
            states.publish(state).unwrap();
            rails.publish(rail).unwrap();
        };

        send(0);
        let before = next(&mut clearances).await;
        assert!(before.pairs.iter().all(|p| p.threshold == 0.1));
        assert_eq!(next(&mut tensions).await.method, "fast");

        let threshold = WireValue::Double(0.5);
        parameters::set(
            tool.inner(),
            "/cdpm/cdpm_collision_monitor",
            "threshold_m",
            threshold,
        )
        .await
        .unwrap();
        let method = WireValue::String("qp".into());
        parameters::set(tool.inner(), "/cdpm/cdpm_tension", "method", method)
            .await
            .unwrap();
        // A fixed parameter is refused, naming why.
        let objective = WireValue::String("centered".into());
        let refused =
            parameters::set(tool.inner(), "/cdpm/cdpm_tension", "objective", objective).await;
        assert!(
            refused
                .unwrap_err()
                .contains("fixed while /cdpm/cdpm_tension runs")
        );
        // A safety parameter not named live at start is refused, naming why; beyond its hard
        // bounds, a named one is refused too.
        let an_hour = || WireValue::Double(3600.0);
        let refused = parameters::set(
            tool.inner(),
            "/cdpm/cdpm_plant",
            "command_timeout_s",
            an_hour(),
        )
        .await
        .unwrap_err();
        assert!(
            refused.contains(
                "'command_timeout_s' is a safety parameter, fixed while /cdpm/cdpm_plant runs"
            ),
            "{refused}"
        );
        let beyond = parameters::set(
            tool.inner(),
            "/cdpm/cdpm_collision_monitor",
            "threshold_m",
            an_hour(),
        )
        .await
        .unwrap_err();
        assert!(beyond.contains("3600 is outside [0.01, 2]"), "{beyond}");

        send(1);
        let after = next(&mut clearances).await;
        assert_eq!(after.header.stamp, Time::from_nanos(100_000_000));
        assert!(
            after.pairs.iter().all(|p| p.threshold == 0.5),
            "{:?}",
            after.pairs[0]
        );
        let after = next(&mut tensions).await;
        assert_eq!(
            (after.header.stamp.to_nanos(), after.method.as_str()),
            (100_000_000, "qp")
        );
    });
}
