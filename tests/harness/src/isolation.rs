//! Running a test inside a private network namespace, so its DDS traffic can reach nothing but
//! loopback: the test re-runs itself under `unshare --net` with only `lo` up.
//!
//! ```text
//! #[test]
//! fn talks_over_dds() {
//!     if cdpm_ros::isolation::rerun_isolated("talks_over_dds", "") {
//!         return; // the isolated run passed
//!     }
//!     // … the test body, now inside the namespace …
//! }
//! ```

use std::process::Command;

/// Longest an isolated test may run.
pub const ISOLATED_RUN_LIMIT: std::time::Duration = std::time::Duration::from_secs(600);

/// Set in the environment of the isolated run.
const ISOLATED: &str = "CDPM_ISOLATED_NETWORK";

/// A `setup` that makes a second host: a network namespace behind a veth pair (10.200.0.1 on
/// `v0` here, 10.200.0.2 on `v1` there), its holder's PID in `CDPM_FAR_HOST`, for
/// `nsenter -t $CDPM_FAR_HOST -n` to run commands there. The link moves there once the holder
/// is in its namespace (until `unshare` has run, it is still in ours).
pub const FAR_HOST: &str = "ip link add v0 type veth peer name v1 && { unshare -n sleep 600 & } \
    && export CDPM_FAR_HOST=$! \
    && while [ \"$(readlink /proc/$CDPM_FAR_HOST/ns/net)\" = \"$(readlink /proc/self/ns/net)\" ]; do sleep 0.01; done \
    && ip link set v1 netns $CDPM_FAR_HOST \
    && nsenter -t $CDPM_FAR_HOST -n sh -c 'ip link set lo up && ip addr add 10.200.0.2/24 dev v1 && ip link set v1 up' \
    && ip addr add 10.200.0.1/24 dev v0 && ip link set v0 up";

/// Runs the test `test_name` of the current test binary again inside a new network namespace
/// (after `ip link set lo up` and then `setup`, a shell snippet run inside it), and returns true
/// once that run has passed; panics with its output if it failed. Inside the namespace it
/// returns false, after checking that no interface but `lo` and those `setup` made is up.
pub fn rerun_isolated(test_name: &str, setup: &str) -> bool {
    if let Some(setup) = std::env::var_os(ISOLATED) {
        assert_no_outside_network(&setup.to_string_lossy());
        return false;
    }
    let exe = std::env::current_exe().expect("the test binary's path");
    let script = format!(
        "ip link set lo up && {{ {} true; }} && exec \"$0\" \"$@\"",
        setup_commands(setup)
    );
    // As root a plain network namespace; otherwise a user namespace grants the rights to it.
    // A PID namespace too (with its own /proc, so that PIDs mean the same inside): when the test
    // ends, every process it started (a node it forgot to stop after a failed assertion, say)
    // dies with it instead of holding its output open.
    let mut unshare = vec!["--net", "--pid", "--fork", "--kill-child", "--mount-proc"];
    if !is_root() {
        unshare.push("--map-root-user");
    }
    // A bound on the whole isolated run, so that a deadlock fails the test instead of CI.
    let limit = ISOLATED_RUN_LIMIT.as_secs().to_string();
    let output = Command::new("timeout")
        .args(["--kill-after=10", &limit, "unshare"])
        .args(&unshare)
        .args(["sh", "-c", &script])
        .arg(&exe)
        .args([test_name, "--exact", "--nocapture", "--test-threads=1"])
        .env(ISOLATED, format!("lo {setup}"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run timeout and unshare (coreutils, util-linux): {e}"));
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success() && stdout.contains("1 passed"),
        "isolated run of {test_name} failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
        output.status
    );
    print!("{stdout}");
    eprint!("{stderr}");
    true
}

fn setup_commands(setup: &str) -> String {
    if setup.trim().is_empty() {
        String::new()
    } else {
        format!("{setup} &&")
    }
}

fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            status.lines().find(|l| l.starts_with("Uid:")).map(|l| {
                l.split_whitespace().nth(2) == Some("0") // effective uid
            })
        })
        .unwrap_or(false)
}

/// Panics if this network namespace has an interface other than `lo` and those `setup` made:
/// a sign the test is not isolated. `/proc/self/net/dev` lists the namespace's own interfaces
/// (`/sys/class/net` may still show the host's).
fn assert_no_outside_network(setup: &str) {
    let devices = std::fs::read_to_string("/proc/self/net/dev").expect("/proc/self/net/dev");
    for line in devices.lines().skip(2) {
        let name = line.split(':').next().unwrap_or_default().trim();
        let made_here = setup.split_whitespace().any(|word| word == name);
        assert!(
            made_here,
            "interface {name} is visible: not an isolated network"
        );
    }
}
