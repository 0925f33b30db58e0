//! The command chain against what anyone on the host may publish (issue 17), with independent
//! Cyclone DDS peers as the attackers.

mod support;

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use cdpm_test_harness::isolation::rerun_isolated;
use cdpm_test_harness::python;
use support::{launcher_for, repo};

/// A plant started after an e-stop was published starts stopped: the standing e-stop
/// (transient-local, published once before the graph existed) reaches it, so the launcher's
/// reset is refused and the plant never ticks; Ctrl-C ends the run with nothing to summarize.
#[test]
fn a_plant_started_after_an_estop_starts_stopped() {
    if rerun_isolated("a_plant_started_after_an_estop_starts_stopped", "") {
        return;
    }
    let mut estop = python::command()
        .arg(repo().join("tests/interop/cyclone_estop.py"))
        .args(["--domain", "75"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{} ({e})", python::hint()));
    let mut ready = String::new();
    BufReader::new(estop.stdout.take().unwrap())
        .read_line(&mut ready)
        .unwrap();
    assert_eq!(ready.trim(), r#"{"ready": true}"#);

    let runs = tempfile::tempdir().unwrap();
    let mut launcher = launcher_for(
        &repo().join("launch_scripts/operator.yaml"),
        runs.path(),
        "75",
    )
    .spawn()
    .unwrap();
    let (lines, said) = mpsc::channel();
    let stderr = BufReader::new(launcher.stderr.take().unwrap());
    std::thread::spawn(move || {
        for line in stderr.lines().map_while(Result::ok) {
            if lines.send(line).is_err() {
                break;
            }
        }
    });
    let mut heard = Vec::new();
    let verdict = loop {
        let line = said
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("no word on the plant's reset within 60 s: {heard:#?}"));
        if line.starts_with("cdpm_launch: the plant") {
            break line;
        }
        heard.push(line);
    };
    assert!(
        verdict.contains("e-stop was not reset (estop is still true"),
        "{verdict}"
    );
    let interrupted = Command::new("kill")
        .args(["-INT", &launcher.id().to_string()])
        .status()
        .unwrap();
    assert!(interrupted.success());
    let rest: Vec<String> = said.iter().collect();
    assert_eq!(launcher.wait().unwrap().code(), Some(130));
    assert!(
        rest.iter()
            .any(|l| l.contains("interrupted before the first tick")),
        "the plant never ticked: {rest:#?}"
    );
    estop.stdin.take().unwrap().write_all(b"").unwrap();
    estop.wait().unwrap();
}
