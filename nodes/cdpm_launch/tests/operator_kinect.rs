//! Issue 19 with a real tracker's messages: during a `launch_scripts/operator_kinect.yaml` run
//! (realtime, predictive rule, 0.35 m from people) an independent Cyclone DDS peer
//! (`tests/interop/cyclone_kinect.py`) publishes Azure Kinect body tracking as the Azure Kinect
//! ROS driver does: the operator of `params/operators/reach_under_cable_8.yaml`, whose forearm
//! comes within 0.25 m of cable 8 were its carriage to stay put. Cable 8's carriage moves, the
//! hold is raised and released, and the recorded clearance after the reaction time stays above
//! 0.35 m. Then the peer goes silent, sends stale, NaN and future-stamped markers: each holds
//! the motion within `skeleton_timeout_s`, fresh markers release it, and no node dies. All read
//! back from the run's MCAP by an independent reader.

mod support;

use cdpm_core::human::{Joint, ScriptedOperator};
use cdpm_nodes::collision_monitor::kinect::k4abt_index;
use cdpm_test_harness::isolation::rerun_isolated;
use cdpm_test_harness::python;
use serde_json::{Value, json};
use support::peers::peer_lines;
use support::{launcher_for, read_mcap, repo};

const S: i64 = 1_000_000_000;
/// The collision monitor's `skeleton_timeout_s` in the launch file, and the tick period.
const TIMEOUT_NS: i64 = S / 2;
const PERIOD_NS: i64 = S / 10;
/// From the first tick that sees the arm within reach of the predictive rule (the threshold
/// plus its 0.1 m band) until the cable must be clear: the carriage's way up (about 0.4 m at
/// 1 m/s, behind its second-order drive) and a tick of pairing.
const REACTION_NS: i64 = 8 * S / 10;
/// The peer's faults, in run seconds.
const FAULTS: [(f64, f64, &str); 4] = [
    (15.5, 17.0, "silent"),
    (18.0, 19.0, "stale"),
    (19.5, 20.5, "nan"),
    (21.0, 22.0, "future"),
];

/// The peer's plan: the operator's still joints at their k4abt numbers (the rest of the 32
/// stand at the pelvis) and the right arm every half second, which is where its keyframes are.
fn plan() -> Value {
    let operator =
        ScriptedOperator::load(repo().join("params/operators/reach_under_cable_8.yaml")).unwrap();
    let at = |t: f64, joint: Joint| {
        let p = operator.skeleton_at(t).joint(joint).unwrap();
        json!([p.x, p.y, p.z])
    };
    let body: serde_json::Map<String, Value> = Joint::ALL
        .iter()
        .map(|&joint| (k4abt_index(joint).to_string(), at(0.0, joint)))
        .collect();
    let arm: Vec<Value> = (0..=60)
        .map(|k| {
            let t = k as f64 * 0.5;
            json!({"after_s": t, "elbow": at(t, Joint::RightElbow), "wrist": at(t, Joint::RightWrist)})
        })
        .collect();
    let faults: Vec<Value> = FAULTS
        .iter()
        .map(|(from, until, kind)| json!({"after_s": from, "until_s": until, "kind": kind}))
        .collect();
    json!({"body": body, "arm": arm, "faults": faults})
}

fn nanos(value: &Value) -> i64 {
    value.as_i64().unwrap()
}

#[test]
fn an_azure_kinect_peer_moves_cable_8_and_its_silence_and_bad_markers_hold_the_motion() {
    if rerun_isolated(
        "an_azure_kinect_peer_moves_cable_8_and_its_silence_and_bad_markers_hold_the_motion",
        "",
    ) {
        return;
    }
    let runs = tempfile::tempdir().unwrap();
    let plan_file = runs.path().join("plan.json");
    std::fs::write(&plan_file, plan().to_string()).unwrap();
    let file = repo().join("launch_scripts/operator_kinect.yaml");
    let launcher = launcher_for(&file, runs.path(), "84").spawn().unwrap();
    let mut peer = python::command();
    peer.arg(repo().join("tests/interop/cyclone_kinect.py"))
        .args(["--domain", "84", "--until-run-ns", "27000000000"])
        .arg("--plan")
        .arg(&plan_file);
    let sent = peer_lines(launcher, &mut peer);
    let found = read_mcap(&runs.path().join("operator_kinect/run.mcap"));

    // The peer's clock: run second t is system time `start + t`.
    let first = &sent[0];
    let start = nanos(&first["now_ns"]) - (first["run_s"].as_f64().unwrap() * 1e9) as i64;
    let run_ns = |t: f64| start + (t * 1e9) as i64;
    let holds = found["motion_holds"].as_array().unwrap();
    let held_at = |stamp: i64| {
        holds
            .iter()
            .rfind(|h| nanos(&h[0]) <= stamp)
            .is_some_and(|h| h[1].as_bool().unwrap())
    };

    // Cable 8's carriage goes up, from under the arm, while the platform holds for it.
    let rails = found["rails"].as_array().unwrap();
    let cable_8 = |r: &Value| r[1][7].as_f64().unwrap();
    let before = rails
        .iter()
        .rfind(|r| nanos(&r[0]) < run_ns(9.0))
        .map(cable_8);
    let reached = rails
        .iter()
        .filter(|r| (run_ns(9.0)..run_ns(15.5)).contains(&nanos(&r[0])))
        .map(cable_8)
        .fold(f64::NEG_INFINITY, f64::max);
    let before = before.expect("rail commands before the reach");
    assert!(
        reached > before + 0.2,
        "cable 8 from {before} m to {reached} m"
    );
    let for_the_arm: Vec<&Value> = holds
        .iter()
        .filter(|h| h[1].as_bool().unwrap() && h[2].as_str().unwrap().starts_with("cable_8 is"))
        .collect();
    assert!(!for_the_arm.is_empty(), "no hold for the arm: {holds:?}");
    let raised = nanos(&for_the_arm[0][0]);
    // The reaction-time budget's measured part (docs/safety.md): the markers that raised the
    // hold were the newest sent before its tick.
    let markers = sent
        .iter()
        .map(|s| nanos(&s["now_ns"]))
        .filter(|&n| n <= raised)
        .max()
        .unwrap();
    eprintln!(
        "reaction: markers sent to the hold's tick {} ms; the hold is obeyed from the next tick",
        (raised - markers) / 1_000_000
    );
    assert!(raised - markers <= PERIOD_NS + PERIOD_NS / 10);
    // And the carriage's part: how far cable 8's carriage, as measured, went in the 1.0 s after
    // the hold was raised.
    let heights = found["carriage_heights"].as_array().unwrap();
    let carriage_8 = |h: &Value| h[1]["cable_8_carriage"].as_f64().unwrap();
    let at_raise = heights
        .iter()
        .rfind(|h| nanos(&h[0]) <= raised)
        .map(carriage_8)
        .unwrap();
    let within_a_second = heights
        .iter()
        .filter(|h| (raised..=raised + 1_000_000_000).contains(&nanos(&h[0])))
        .map(carriage_8)
        .fold(at_raise, f64::max);
    eprintln!(
        "reaction: cable 8's carriage rose {:.3} m in the 1.0 s after the hold was raised",
        within_a_second - at_raise
    );
    assert!(within_a_second - at_raise > 0.1);
    assert!(
        holds
            .iter()
            .any(|h| nanos(&h[0]) > raised && !h[1].as_bool().unwrap()),
        "the hold for the arm is released"
    );

    // The clearance: the arm comes within reach of the rule, and after the reaction time every
    // recorded distance while the people were known is above the threshold.
    let limbs = found["closest_limbs"].as_array().unwrap();
    let distance = |l: &Value| l[4].as_f64().unwrap_or(f64::NAN);
    let detected = limbs
        .iter()
        .find(|l| l[1] == "cable_8" && distance(l) < 0.45)
        .map(|l| nanos(&l[0]))
        .expect("the arm comes within 0.45 m of cable 8");
    let unknown: Vec<i64> = found["people_unknown"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| nanos(&u[0]))
        .collect();
    let known_after: Vec<&Value> = limbs
        .iter()
        .filter(|l| nanos(&l[0]) >= detected + REACTION_NS && !unknown.contains(&nanos(&l[0])))
        .collect();
    assert!(known_after.len() > 50, "{} ticks", known_after.len());
    for l in known_after {
        assert!(distance(l) > 0.35, "after the reaction time: {l}");
    }

    // Each fault holds the motion within skeleton_timeout_s (and a tick) of the last good
    // markers before it, with the people unknown; fresh markers release it before the next.
    for (k, &(from, until, kind)) in FAULTS.iter().enumerate() {
        let last_good = sent
            .iter()
            .filter(|s| s["fault"].is_null() && nanos(&s["now_ns"]) < run_ns(from + 0.05))
            .map(|s| nanos(&s["now_ns"]))
            .max()
            .unwrap();
        let hold = holds
            .iter()
            .find(|h| {
                nanos(&h[0]) > last_good
                    && h[1].as_bool().unwrap()
                    && h[2].as_str().unwrap().starts_with("people unknown")
            })
            .unwrap_or_else(|| panic!("{kind}: no hold"));
        let after = nanos(&hold[0]) - last_good;
        assert!(
            after <= TIMEOUT_NS + PERIOD_NS + PERIOD_NS / 10,
            "{kind}: held {after} ns after the last good markers"
        );
        let next = FAULTS.get(k + 1).map_or(run_ns(27.0), |f| run_ns(f.0));
        let released = holds
            .iter()
            .any(|h| (run_ns(until)..next).contains(&nanos(&h[0])) && !h[1].as_bool().unwrap());
        assert!(released, "{kind}: fresh markers after it release the hold");
        assert!(
            held_at(run_ns(until) - PERIOD_NS),
            "{kind}: held to its end"
        );
    }
}
