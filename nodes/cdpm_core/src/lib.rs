//! Pure math of the reconfigurable cable-driven parallel mechanism (CDPM) of Youssef (UQAC 2020):
//! robot model, inverse and forward kinematics, cable distances, wrench feasibility, the
//! thesis' online reconfiguration rule, a predictive one, and an offline simulation.
//!
//! No ROS, no async, no I/O beyond reading the files the caller names. Units are SI (m, rad, N,
//! s); every world quantity is in the robot's fixed frame, Z up (REP-103). Cables are numbered
//! from 0 here and from 1 in every user-facing output.

pub mod carriages;
pub mod choice;
pub mod command_check;
pub mod distance;
pub mod fk;
pub mod human;
pub mod kinematics;
pub mod plant;
pub mod player;
pub mod pose;
pub mod predictive;
pub mod reconfig;
pub mod robot;
pub mod simulate;
pub mod tension;
pub mod trajectory;
pub mod workspace;

pub use fk::{FkOptions, FkSolution, ForwardKinematics, forward_kinematics};
pub use kinematics::CableGeometry;
pub use pose::Pose;
pub use robot::{Aabb, Actuators, Cable, Interval, Rail, Robot, RobotError};

/// Rounds to the nanometre (or nanosecond). Set-points, travel sums and sampling periods are
/// kept on this grid so that repeated 0.1 steps read 8.3, not 8.299999999999999; no physical
/// quantity here is meaningful below it.
pub fn round_to_nano(value: f64) -> f64 {
    (value * 1e9).round() / 1e9
}

/// Nanoseconds of `seconds`, rounded: a run's clock is kept in integer nanoseconds so that tick
/// k of a 0.1 s run is exactly the time a trajectory file writes as `0.1·k`.
pub fn nanos(seconds: f64) -> i64 {
    (seconds * 1e9).round() as i64
}

/// The robots the unit tests use.
#[cfg(test)]
pub(crate) mod test_robots {
    use crate::Robot;

    /// The thesis robot (Tables 2 and 4).
    pub fn thesis() -> Robot {
        Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap()
    }
}
