//! Sim time and remapping over DDS, each test inside its own network namespace.

mod support;

use std::time::{Duration, Instant};

use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::args::{Remap, RosArgs, Scoped};
use cdpm_ros::names::{CLOCK, JOINT_STATES, TopicSpec};
use cdpm_ros::params::ParamValue;
use cdpm_test_harness::isolation::rerun_isolated;
use support::{joint_state, localhost, receive, start_node, start_node_with};

#[test]
fn use_sim_time_follows_rosgraph_clock() {
    if rerun_isolated("use_sim_time_follows_rosgraph_clock", "") {
        return;
    }
    support::runtime().block_on(async {
        let sim_args = RosArgs::default().with_param("use_sim_time", ParamValue::Bool(true));
        let mut simulator = start_node::<()>(localhost(51), "simulator", "/cdpm");
        let mut on_sim_time =
            start_node_with::<()>(localhost(51), "on_sim_time", "/cdpm", sim_args);
        // No publishers: it follows /clock from here on.
        on_sim_time.publishers_ready().await.unwrap();
        let on_wall_time = start_node::<()>(localhost(51), "on_wall_time", "/cdpm");
        assert_eq!(
            on_sim_time.clock().now(),
            Time::default(),
            "zero before the first /clock"
        );

        let clock = simulator.publisher::<Clock>(&CLOCK).unwrap();
        let tick = Time {
            sec: 42,
            nanosec: 500_000_000,
        };
        let deadline = Instant::now() + Duration::from_secs(15);
        while on_sim_time.clock().now() != tick {
            assert!(Instant::now() < deadline, "/clock never reached the node");
            clock.publish(Clock { clock: tick }).ok();
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        assert_eq!(on_sim_time.header("world").stamp, tick);
        assert!(
            on_wall_time.clock().now().sec > 1_700_000_000,
            "without use_sim_time: wall time"
        );
    });
}

#[test]
fn remapped_topics_go_where_the_rule_says() {
    if rerun_isolated("remapped_topics_go_where_the_rule_says", "") {
        return;
    }
    support::runtime().block_on(async {
        let remap = RosArgs {
            remaps: vec![Scoped {
                node: Some("talker".into()),
                rule: Remap {
                    from: "joint_states".into(),
                    to: "/measured/joint_states".into(),
                },
            }],
            ..RosArgs::default()
        };
        let mut talker = start_node_with::<()>(localhost(52), "talker", "/cdpm", remap);
        assert_eq!(talker.resolve("joint_states"), "/measured/joint_states");
        let mut listener = start_node::<()>(localhost(52), "listener", "/cdpm");
        let remapped = TopicSpec {
            name: "/measured/joint_states",
            ..JOINT_STATES
        };
        let at_remapped = listener.subscription::<JointState>(&remapped).unwrap();
        let at_original = listener.subscription::<JointState>(&JOINT_STATES).unwrap();
        let publisher = talker.publisher::<JointState>(&JOINT_STATES).unwrap();
        let (mut there, mut here) = (0, 0);
        for k in 0..200 {
            publisher.publish(joint_state(k)).ok();
            there += receive(&at_remapped, Duration::from_millis(30)).await.len();
            here += receive(&at_original, Duration::from_millis(0)).await.len();
            if there >= 3 {
                break;
            }
        }
        assert!(there >= 3, "{there} messages on /measured/joint_states");
        assert_eq!(here, 0, "nothing on /cdpm/joint_states");
    });
}
