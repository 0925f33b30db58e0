//! The offline reference the graph's runs are compared with, and the comparison.

use cdpm_core::reconfig::ThesisRuleConfig;
use cdpm_core::simulate::{Policy, simulate};
use cdpm_core::trajectory::Trajectory;
use serde_json::Value;

use super::{repo, thesis_robot};

/// The offline reference: `cdpm simulate` of the circular run at 0.132 m.
pub fn circular_offline() -> Value {
    let robot = thesis_robot();
    let trajectory = Trajectory::load(repo().join("params/trajectories/circular.csv")).unwrap();
    let run = simulate(
        &robot,
        &trajectory,
        &Policy::Thesis(ThesisRuleConfig::new(0.132)),
        &robot.home_heights(),
    );
    summary_as_launched(&robot, run.summary)
}

/// An offline summary as the launcher writes it: with the workspace volumes it maps.
pub fn summary_as_launched(
    robot: &cdpm_core::Robot,
    mut summary: cdpm_core::simulate::Summary,
) -> Value {
    summary.map_workspace(robot).unwrap();
    serde_json::to_value(&summary).unwrap()
}

/// Differences between two summaries: integers, strings and list lengths exactly, floats within
/// `tolerance`.
pub fn differences(a: &Value, b: &Value, path: &str, tolerance: f64, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for key in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                match (x.get(key), y.get(key)) {
                    (Some(p), Some(q)) => {
                        differences(p, q, &format!("{path}.{key}"), tolerance, out)
                    }
                    _ => out.push(format!("{path}.{key}: only on one side")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                differences(p, q, &format!("{path}[{i}]"), tolerance, out);
            }
        }
        (Value::Number(p), Value::Number(q)) if p.is_f64() || q.is_f64() => {
            let (p, q) = (p.as_f64().unwrap(), q.as_f64().unwrap());
            if (p - q).abs() > tolerance {
                out.push(format!("{path}: {p} vs {q}"));
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{path}: {a} vs {b}")),
    }
}
