//! Helpers shared by the DDS tests.

#![allow(dead_code)] // each test binary uses its own subset

use std::io::{BufRead, BufReader};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::Subscription;
use cdpm_ros::args::{RosArgs, Scoped};
use cdpm_ros::discovery::DdsEnvironment;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};
use cdpm_ros::{RosContext, RosNode};
use serde_json::Value;

/// Domain `domain_id`, discovery on loopback (the default range).
pub fn localhost(domain_id: u16) -> DdsEnvironment {
    DdsEnvironment {
        domain_id,
        range: cdpm_ros::discovery::DiscoveryRange::Localhost,
    }
}

pub use cdpm_test_harness::runtime;

/// A node with a live rate and a fixed mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    pub rate_hz: f64,
    pub mode: String,
}

impl Default for Tick {
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            mode: "lockstep".into(),
        }
    }
}

impl NodeConfig for Tick {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec::new("rate_hz", ParamValue::Double(self.rate_hz), "tick rate, Hz")
                .double_range(0.1, 2000.0)
                .live(),
            ParamSpec::new(
                "mode",
                ParamValue::String(self.mode.clone()),
                "lockstep or realtime",
            )
            .choices(["lockstep", "realtime"]),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            rate_hz: p.double("rate_hz")?,
            mode: p.string("mode")?,
        })
    }
}

/// A node `name` in `namespace`, on its own participant.
pub fn start_node<C: NodeConfig>(
    environment: DdsEnvironment,
    name: &str,
    namespace: &str,
) -> RosNode<C> {
    start_node_with(environment, name, namespace, RosArgs::default())
}

/// The same, with more ROS arguments.
pub fn start_node_with<C: NodeConfig>(
    environment: DdsEnvironment,
    name: &str,
    namespace: &str,
    args: RosArgs,
) -> RosNode<C> {
    start_node_on(
        &RosContext::new(environment).unwrap(),
        name,
        namespace,
        args,
    )
}

/// A node `name` in `namespace` on `context`, a participant other nodes may share.
pub fn start_node_on<C: NodeConfig>(
    context: &RosContext,
    name: &str,
    namespace: &str,
    args: RosArgs,
) -> RosNode<C> {
    let mut args = args;
    args.namespaces.insert(
        0,
        Scoped {
            node: None,
            rule: namespace.to_owned(),
        },
    );
    RosNode::start(context, name, &args).unwrap()
}

/// A distinct JointState for each `k`.
pub fn joint_state(k: i32) -> JointState {
    JointState {
        header: Header::new(
            Time {
                sec: k,
                nanosec: 1000 + k as u32,
            },
            "world",
        ),
        name: vec!["cable1".into(), "cable1_carriage".into()],
        position: vec![f64::from(k) * 0.5, 8.3],
        velocity: vec![0.25, -0.125],
        effort: vec![25.0 + f64::from(k), 0.0],
    }
}

/// Everything that arrived within `wait`.
pub async fn receive<M: cdpm_msgs::RosMessage>(
    subscription: &Subscription<M>,
    wait: Duration,
) -> Vec<M> {
    tokio::time::sleep(wait).await;
    let mut messages = Vec::new();
    while let Ok(Some((message, _))) = subscription.take() {
        messages.push(message);
    }
    messages
}

/// A running Cyclone DDS peer and the samples it has decoded so far.
pub struct Peer {
    child: Child,
    lines: Arc<Mutex<Vec<Value>>>,
    reader: Option<std::thread::JoinHandle<()>>,
}

impl Peer {
    pub fn lock(&self) -> std::sync::MutexGuard<'_, Vec<Value>> {
        self.lines.lock().unwrap()
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

fn interop_script(name: &str) -> String {
    format!("{}/../../tests/interop/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// How long the peer may take to start (Python and Cyclone DDS on a loaded machine).
const PEER_START_LIMIT: Duration = Duration::from_secs(60);

/// Starts `tests/interop/cyclone_peer.py` reading `count` JointStates from `read` (and
/// publishing on `publish`), and returns once its reader exists.
pub fn cyclone_peer(domain: u16, read: &str, count: usize, publish: Option<&str>) -> Peer {
    cyclone_peer_in(&[], domain, read, count, publish, &[])
}

/// The same, started through `prefix` (such as `nsenter -t PID -n`) and with `extra`
/// arguments for the peer.
pub fn cyclone_peer_in(
    prefix: &[&str],
    domain: u16,
    read: &str,
    count: usize,
    publish: Option<&str>,
    extra: &[&str],
) -> Peer {
    let python = cdpm_test_harness::python::interpreter().0;
    let mut command = match prefix.split_first() {
        Some((program, rest)) => {
            let mut command = Command::new(program);
            command.args(rest).arg(python);
            command
        }
        None => Command::new(python),
    };
    command
        .arg(interop_script("cyclone_peer.py"))
        .args(extra)
        .args([
            "--domain",
            &domain.to_string(),
            "--read",
            read,
            "--count",
            &count.to_string(),
        ])
        .stdout(Stdio::piped());
    if let Some(topic) = publish {
        command.args(["--publish", topic]);
    }
    let mut child = command
        .spawn()
        .unwrap_or_else(|e| panic!("{} ({e})", cdpm_test_harness::python::hint()));
    let stdout = child.stdout.take().unwrap();
    let lines = Arc::new(Mutex::new(Vec::new()));
    let sink = Arc::clone(&lines);
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let value: Value = serde_json::from_str(&line).expect("peer prints JSON");
            if value.get("ready").is_some() {
                ready_tx.send(()).ok();
            } else {
                sink.lock().unwrap().push(value);
            }
        }
    });
    if ready_rx.recv_timeout(PEER_START_LIMIT).is_err() {
        child.kill().ok();
        let status = child.wait().ok();
        panic!(
            "the Cyclone DDS peer did not start ({status:?}): {}",
            cdpm_test_harness::python::hint()
        );
    }
    Peer {
        child,
        lines,
        reader: Some(reader),
    }
}

/// Waits for the peer to exit successfully and returns what it decoded.
pub fn finish_peer(mut peer: Peer) -> Vec<Value> {
    let status = peer.child.wait().unwrap();
    assert!(status.success(), "Cyclone DDS peer failed: {status}");
    // The reader thread ends at the end of the peer's output.
    if let Some(reader) = peer.reader.take() {
        reader.join().unwrap();
    }
    peer.lock().clone()
}

/// Whether a Cyclone DDS participant in the network namespace of `far_host` (a PID), sending its
/// discovery to 10.200.0.1 over `v1`, learns of a subscription to `dds_topic` within 5 s.
pub fn far_host_discovery(far_host: &str, domain: u16, dds_topic: &str) -> bool {
    let python = cdpm_test_harness::python::interpreter().0;
    let output = Command::new("nsenter")
        .args(["-t", far_host, "-n"])
        .arg(python)
        .arg(interop_script("discovered.py"))
        .args(["--interface", "v1", "--peer", "10.200.0.1"])
        .args(["--domain", &domain.to_string(), "--expect-sub", dds_topic])
        .args(["--quiet", "0", "--timeout", "5"])
        .output()
        .unwrap_or_else(|e| panic!("nsenter: {e}"));
    assert!(
        output.status.success(),
        "discovered.py on the far host failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let found: Value = serde_json::from_slice(&output.stdout).expect("discovered.py prints JSON");
    found["subscriptions"].get(dds_topic).is_some()
}

/// Addresses a participant advertises in its SPDP announcements.
#[derive(Debug, Default)]
pub struct Locators {
    /// Default and metatraffic unicast locators.
    pub unicast: Vec<IpAddr>,
    /// Default and metatraffic multicast locators.
    pub multicast: Vec<IpAddr>,
}

/// RTPS well-known SPDP unicast port of participant `pid` in `domain` (RTPS 9.6.1.1).
fn spdp_unicast_port(domain: u16, pid: u16) -> u16 {
    7400 + 250 * domain + 10 + 2 * pid
}

/// Starts a participant for `environment` and reads what it announces to the same-host SPDP
/// ports, decoding the RTPS packets here (independently of RustDDS).
pub async fn advertised_locators(environment: DdsEnvironment) -> Locators {
    // RustDDS announces to the SPDP ports of participants 0..12 on 127.0.0.1; ours takes slot 0,
    // we listen on the last slot.
    let socket = UdpSocket::bind((
        Ipv4Addr::LOCALHOST,
        spdp_unicast_port(environment.domain_id, 11),
    ))
    .unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let _context = RosContext::new(environment).unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut buffer = [0u8; 65536];
    while Instant::now() < deadline {
        let Ok(length) = socket.recv(&mut buffer) else {
            continue;
        };
        if let Some(locators) = spdp_locators(&buffer[..length]) {
            return locators;
        }
    }
    panic!("no SPDP announcement within 10 s");
}

/// The locators in an RTPS packet's SPDP participant DATA, if it holds one.
fn spdp_locators(packet: &[u8]) -> Option<Locators> {
    const DATA: u8 = 0x15;
    const SPDP_WRITER: [u8; 4] = [0x00, 0x01, 0x00, 0xc2];
    if packet.len() < 20 || &packet[..4] != b"RTPS" {
        return None;
    }
    let mut at = 20;
    while at + 4 <= packet.len() {
        let (id, flags) = (packet[at], packet[at + 1]);
        let little = flags & 1 == 1;
        let u16_at = |i: usize, little: bool| {
            let b = [packet[i], packet[i + 1]];
            if little {
                u16::from_le_bytes(b)
            } else {
                u16::from_be_bytes(b)
            }
        };
        let length = usize::from(u16_at(at + 2, little));
        let body = at + 4;
        if id == DATA && packet.get(body + 8..body + 12) == Some(&SPDP_WRITER[..]) {
            let inline_qos_at = body + 4 + usize::from(u16_at(body + 2, little));
            let mut payload = inline_qos_at;
            if flags & 0x02 != 0 {
                payload = skip_parameter_list(packet, payload, little)?;
            }
            return parse_participant_data(&packet[payload..]);
        }
        at = body + length;
    }
    None
}

fn skip_parameter_list(packet: &[u8], mut at: usize, little: bool) -> Option<usize> {
    loop {
        let pid = read_u16(packet.get(at..at + 2)?, little);
        let length = usize::from(read_u16(packet.get(at + 2..at + 4)?, little));
        at += 4 + length;
        if pid == 1 {
            return Some(at);
        }
    }
}

fn read_u16(bytes: &[u8], little: bool) -> u16 {
    let b = [bytes[0], bytes[1]];
    if little {
        u16::from_le_bytes(b)
    } else {
        u16::from_be_bytes(b)
    }
}

/// Reads a PL_CDR participant data payload: encapsulation, then (pid, length, value) to the
/// sentinel.
fn parse_participant_data(payload: &[u8]) -> Option<Locators> {
    const PID_SENTINEL: u16 = 0x0001;
    const UNICAST: [u16; 2] = [0x0031, 0x0032]; // default, metatraffic
    const MULTICAST: [u16; 2] = [0x0048, 0x0033];
    let little = match payload.get(..2)? {
        [0x00, 0x03] => true,
        [0x00, 0x02] => false,
        _ => return None,
    };
    let mut locators = Locators::default();
    let mut at = 4;
    loop {
        let pid = read_u16(payload.get(at..at + 2)?, little);
        let length = usize::from(read_u16(payload.get(at + 2..at + 4)?, little));
        let value = payload.get(at + 4..at + 4 + length)?;
        if pid == PID_SENTINEL {
            return Some(locators);
        }
        if UNICAST.contains(&pid) || MULTICAST.contains(&pid) {
            let kind = if little {
                i32::from_le_bytes(value[..4].try_into().ok()?)
            } else {
                i32::from_be_bytes(value[..4].try_into().ok()?)
            };
            let address: [u8; 16] = value[8..24].try_into().ok()?;
            let ip = match kind {
                1 => IpAddr::V4(Ipv4Addr::new(
                    address[12],
                    address[13],
                    address[14],
                    address[15],
                )),
                2 => IpAddr::V6(Ipv6Addr::from(address)),
                _ => return None,
            };
            let list = if UNICAST.contains(&pid) {
                &mut locators.unicast
            } else {
                &mut locators.multicast
            };
            if !list.contains(&ip) {
                list.push(ip);
            }
        }
        at += 4 + length;
    }
}

/// A node that also tracks the graph (for `wait_for_service` and publisher counts).
pub fn start_tool_node(environment: DdsEnvironment, name: &str, namespace: &str) -> RosNode<()> {
    let context = RosContext::new(environment).unwrap();
    let args = RosArgs::in_namespace(namespace);
    cdpm_ros::node::NodeSetup::resolve(name, &args)
        .unwrap()
        .graph_events(true)
        .start(&context)
        .unwrap()
}
