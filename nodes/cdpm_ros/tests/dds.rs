//! Nodes on the runtime over real DDS, each test inside its own network namespace (loopback
//! only): two nodes exchange JointState, an independent peer (Cyclone DDS) reads and writes it,
//! the LOCALHOST range advertises only 127.0.0.1, and domains keep graphs apart.

mod support;

use std::time::Duration;

use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::RosContext;
use cdpm_ros::args::RosArgs;
use cdpm_ros::discovery::{DdsEnvironment, DiscoveryRange};
use cdpm_ros::names::{JOINT_STATES, TopicSpec};
use cdpm_ros::qos::Purpose;
use cdpm_test_harness::isolation::{FAR_HOST, rerun_isolated};
use ros2_client::dds::rustdds::{DomainParticipantStatusEvent, StatusEvented};
use support::{joint_state, localhost, receive, start_node, start_node_on};

const PEER_TOPIC: TopicSpec = TopicSpec {
    name: "peer_joint_states",
    interface: "sensor_msgs/msg/JointState",
    purpose: Purpose::Command,
    description: "test only: what the Cyclone DDS peer publishes",
};

#[test]
fn two_nodes_and_a_cyclone_peer_exchange_joint_states() {
    if rerun_isolated("two_nodes_and_a_cyclone_peer_exchange_joint_states", "") {
        return;
    }
    support::runtime().block_on(async {
        let mut talker = start_node::<()>(localhost(17), "talker", "/cdpm");
        let mut listener = start_node::<()>(localhost(17), "listener", "/cdpm");
        let publisher = talker.publisher::<JointState>(&JOINT_STATES).unwrap();
        let from_talker = listener.subscription::<JointState>(&JOINT_STATES).unwrap();
        let from_peer = listener.subscription::<JointState>(&PEER_TOPIC).unwrap();
        let peer =
            support::cyclone_peer(17, "/cdpm/joint_states", 3, Some("/cdpm/peer_joint_states"));

        // Publish until the listener and the peer have both had enough.
        let sent: Vec<JointState> = (0..400).map(joint_state).collect();
        let mut ours = Vec::new();
        let mut theirs = Vec::new();
        for message in &sent {
            publisher.publish(message.clone()).ok();
            ours.extend(receive(&from_talker, Duration::from_millis(50)).await);
            theirs.extend(receive(&from_peer, Duration::from_millis(0)).await);
            if ours.len() >= 3 && theirs.len() >= 3 && peer.lock().len() >= 3 {
                break;
            }
        }
        assert!(
            ours.len() >= 3,
            "listener got {} joint_states from the talker",
            ours.len()
        );
        for message in &ours {
            assert!(
                sent.contains(message),
                "listener got a message nobody sent: {message:?}"
            );
        }

        let decoded = support::finish_peer(peer);
        assert!(decoded.len() >= 3);
        for value in decoded {
            let message: JointState = serde_json::from_value(value).unwrap();
            assert!(
                sent.contains(&message),
                "Cyclone decoded something else: {message:?}"
            );
        }

        assert!(
            theirs.len() >= 3,
            "listener got {} samples from the Cyclone peer",
            theirs.len()
        );
        for (i, message) in theirs.iter().enumerate() {
            assert_eq!(message.header.frame_id, "cyclone");
            assert_eq!(message.name, ["peer_joint"]);
            assert_eq!(
                message.position,
                [f64::from(message.header.stamp.sec)],
                "sample {i}"
            );
            assert_eq!(
                (
                    message.velocity[0],
                    message.effort[0],
                    message.header.stamp.nanosec
                ),
                (0.5, -1.0, 250)
            );
        }
    });
}

/// Nodes of one process on one participant (`cdpm_launch --compose`): RustDDS delivers nothing
/// between them, so they go through the process; a late subscriber on a transient-local topic
/// still gets what came before, each sample arrives once, and the graph outside (a Cyclone DDS
/// peer) hears them and is heard.
#[test]
fn nodes_sharing_a_participant_hear_each_other_once_and_the_graph_hears_them() {
    if rerun_isolated(
        "nodes_sharing_a_participant_hear_each_other_once_and_the_graph_hears_them",
        "",
    ) {
        return;
    }
    support::runtime().block_on(async {
        let context = RosContext::new(localhost(23)).unwrap();
        let mut talker = start_node_on::<()>(&context, "talker", "/cdpm", RosArgs::default());
        let mut listener = start_node_on::<()>(&context, "listener", "/cdpm", RosArgs::default());
        let publisher = talker.publisher::<JointState>(&JOINT_STATES).unwrap();
        let sent: Vec<JointState> = (0..10).map(joint_state).collect();
        for message in &sent[..5] {
            publisher.publish(message.clone()).unwrap();
        }
        // Joins after five samples: lockstep topics are transient-local.
        let from_talker = listener.subscription::<JointState>(&JOINT_STATES).unwrap();
        let from_peer = listener.subscription::<JointState>(&PEER_TOPIC).unwrap();
        let peer = support::cyclone_peer(
            23,
            "/cdpm/joint_states",
            20,
            Some("/cdpm/peer_joint_states"),
        );
        for message in &sent[5..] {
            publisher.publish(message.clone()).unwrap();
        }
        let mut theirs = Vec::new();
        for k in 10..400 {
            publisher.publish(joint_state(k)).unwrap();
            theirs.extend(receive(&from_peer, Duration::from_millis(50)).await);
            // The peer publishes until it has read its 20.
            if theirs.len() >= 3 && peer.lock().len() >= 20 {
                break;
            }
        }
        let ours = receive(&from_talker, Duration::from_millis(500)).await;
        let expected: Vec<JointState> = (0..ours.len() as i32).map(joint_state).collect();
        assert!(ours.len() >= 10, "the listener got {} samples", ours.len());
        assert_eq!(ours, expected, "every sample once, in order");
        assert!(
            theirs.len() >= 3,
            "the listener got {} from the peer",
            theirs.len()
        );
        assert!(theirs.iter().all(|m| m.header.frame_id == "cyclone"));
        let decoded = support::finish_peer(peer);
        // The peer reads in batches, so it may take a few past its 20.
        assert!(decoded.len() >= 20, "the peer decoded {}", decoded.len());
        for value in decoded {
            let message: JointState = serde_json::from_value(value).unwrap();
            assert_eq!(message, joint_state(message.header.stamp.sec));
        }
    });
}

#[test]
fn localhost_range_advertises_only_loopback_locators() {
    // A second interface with a LAN-like address, inside the namespace: SUBNET must show it, and
    // LOCALHOST must not.
    let veth = "ip link add v0 type veth peer name v1 && ip addr add 10.200.0.1/24 dev v0 \
                && ip link set v0 up && ip link set v1 up";
    if rerun_isolated("localhost_range_advertises_only_loopback_locators", veth) {
        return;
    }
    support::runtime().block_on(async {
        let loopback_only = support::advertised_locators(localhost(21)).await;
        assert!(
            !loopback_only.unicast.is_empty(),
            "no unicast locators seen"
        );
        for address in &loopback_only.unicast {
            assert_eq!(
                address.to_string(),
                "127.0.0.1",
                "LOCALHOST advertised {loopback_only:?}"
            );
        }
        assert!(
            loopback_only.multicast.is_empty(),
            "LOCALHOST advertised multicast: {loopback_only:?}"
        );
        let subnet = DdsEnvironment {
            domain_id: 22,
            range: DiscoveryRange::Subnet,
        };
        let subnet = support::advertised_locators(subnet).await;
        assert!(
            subnet.unicast.iter().any(|a| a.to_string() == "10.200.0.1"),
            "SUBNET should advertise the LAN address too: {subnet:?}"
        );
        println!("LOCALHOST advertises {loopback_only:?}; SUBNET advertises {subnet:?}");
    });
}

#[test]
fn localhost_range_sends_nothing_to_another_host() {
    if rerun_isolated("localhost_range_sends_nothing_to_another_host", FAR_HOST) {
        return;
    }
    let far_host = std::env::var("CDPM_FAR_HOST").expect("set by the setup");
    let nsenter = ["nsenter", "-t", far_host.as_str(), "-n"];
    let peer_on_far_host = ["--interface", "v1", "--peer", "10.200.0.1"];
    support::runtime().block_on(async {
        // SUBNET is the control: the far peer hears it, so silence under LOCALHOST means
        // something.
        for (domain_id, range, heard) in [
            (24, DiscoveryRange::Localhost, false),
            (25, DiscoveryRange::Subnet, true),
        ] {
            let mut talker =
                start_node::<()>(DdsEnvironment { domain_id, range }, "talker", "/cdpm");
            let publisher = talker.publisher::<JointState>(&JOINT_STATES).unwrap();
            let peer = support::cyclone_peer_in(
                &nsenter,
                domain_id,
                "/cdpm/joint_states",
                1,
                None,
                &peer_on_far_host,
            );
            for k in 0..100 {
                publisher.publish(joint_state(k)).ok();
                tokio::time::sleep(Duration::from_millis(50)).await;
                if !peer.lock().is_empty() {
                    break;
                }
            }
            assert_eq!(
                !peer.lock().is_empty(),
                heard,
                "{range:?}: did the far host hear the node?"
            );
        }
    });
}

#[test]
fn localhost_range_processes_nothing_from_another_host() {
    if rerun_isolated(
        "localhost_range_processes_nothing_from_another_host",
        FAR_HOST,
    ) {
        return;
    }
    let far_host = std::env::var("CDPM_FAR_HOST").expect("set by the setup");
    // A Cyclone DDS participant on the far host sends its discovery by unicast to our address on
    // the link, as any host on the LAN may. SUBNET is the control: it takes the far participant
    // in within the same window, so none under LOCALHOST means something.
    for (domain_id, range, matched) in [
        (26, DiscoveryRange::Localhost, false),
        (27, DiscoveryRange::Subnet, true),
    ] {
        // The bare participant every node is built on, so that nobody else reads its events.
        let participant = DdsEnvironment { domain_id, range }.participant().unwrap();
        let events = participant.status_listener();
        let far_participant = std::thread::spawn({
            let far_host = far_host.clone();
            move || support::far_host_discovery(&far_host, domain_id, "rt/nobody")
        });
        let mut discovered = Vec::new();
        while !far_participant.is_finished() {
            while let Some(event) = events.try_recv_status() {
                if let DomainParticipantStatusEvent::ParticipantDiscovered { dpd } = event {
                    discovered.push(dpd.vendor_id);
                }
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        far_participant.join().unwrap();
        assert_eq!(
            !discovered.is_empty(),
            matched,
            "{range:?}: did our participant take in the far host's? It discovered {discovered:?}"
        );
    }
}

#[test]
fn domain_ids_keep_graphs_apart() {
    if rerun_isolated("domain_ids_keep_graphs_apart", "") {
        return;
    }
    support::runtime().block_on(async {
        let mut talker = start_node::<()>(localhost(5), "talker", "/cdpm");
        let mut same = start_node::<()>(localhost(5), "same_domain", "/cdpm");
        let mut other = start_node::<()>(localhost(6), "other_domain", "/cdpm");
        let publisher = talker.publisher::<JointState>(&JOINT_STATES).unwrap();
        let in_same = same.subscription::<JointState>(&JOINT_STATES).unwrap();
        let in_other = other.subscription::<JointState>(&JOINT_STATES).unwrap();
        let (mut same_count, mut other_count) = (0, 0);
        for k in 0..100 {
            publisher.publish(joint_state(k)).ok();
            same_count += receive(&in_same, Duration::from_millis(50)).await.len();
            other_count += receive(&in_other, Duration::from_millis(0)).await.len();
            if same_count >= 5 {
                break;
            }
        }
        // Keep listening a while longer on the other domain: discovery there would take as long.
        for _ in 0..20 {
            other_count += receive(&in_other, Duration::from_millis(50)).await.len();
        }
        assert!(same_count >= 5, "the same domain got {same_count} messages");
        assert_eq!(other_count, 0, "domain 6 heard domain 5");
    });
}

#[test]
fn discovery_off_keeps_other_processes_out() {
    if rerun_isolated("discovery_off_keeps_other_processes_out", "") {
        return;
    }
    support::runtime().block_on(async {
        let off = DdsEnvironment {
            domain_id: 9,
            range: DiscoveryRange::Off,
        };
        let mut hidden = start_node::<()>(off, "hidden", "/cdpm");
        let hidden_publisher = hidden.publisher::<JointState>(&JOINT_STATES).unwrap();
        let peer = support::cyclone_peer(9, "/cdpm/joint_states", 1, None);
        // The peer is up (its reader exists): 3 s is ample for loopback discovery.
        for k in 0..60 {
            hidden_publisher.publish(joint_state(k)).ok();
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        assert_eq!(
            peer.lock().len(),
            0,
            "a peer outside the process heard a node with discovery OFF"
        );

        // The control: the same peer, still running, hears a LOCALHOST node at once.
        let mut visible = start_node::<()>(localhost(9), "visible", "/cdpm");
        let visible_publisher = visible.publisher::<JointState>(&JOINT_STATES).unwrap();
        // Within the same 3 s window the OFF node had: so that window was long enough.
        for k in 100..160 {
            visible_publisher.publish(joint_state(k)).ok();
            tokio::time::sleep(Duration::from_millis(50)).await;
            if !peer.lock().is_empty() {
                break;
            }
        }
        assert!(
            !peer.lock().is_empty(),
            "the peer did not hear a LOCALHOST node within 3 s either"
        );
        let heard = support::finish_peer(peer);
        let first: JointState = serde_json::from_value(heard[0].clone()).unwrap();
        assert!(
            first.header.stamp.sec >= 100,
            "the peer heard the OFF node: {first:?}"
        );
    });
}
