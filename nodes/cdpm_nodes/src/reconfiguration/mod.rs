//! `cdpm_reconfiguration`: a reconfiguration rule on the commanded pose, the measured carriages
//! and the collision monitor's `clearance(k)`, giving the carriage set-points, the rule's events
//! and `motion_hold`. The rule is the `policy` parameter: `thesis` (Fig. 15, eq. 4-5/4-6) or
//! `predictive` ([`cdpm_core::predictive`]).
//!
//! The rule decides from the previous set-points (the carriages it commanded) and the carriages
//! as measured, with the pair distances the collision monitor measured at the measured heights;
//! given the plant's `rail_model`, the run is step for step that of `cdpm simulate
//! --rail-model`. The trajectory is asked to pause when the predictive rule finds the carriages
//! would be late for a pair ahead (so the platform waits at its start while they take their
//! places), and when a carriage is further than `hold_tolerance_m` from where its drive should
//! have taken it since the last tick.
//!
//! The predictive rule looks ahead along `trajectory_file` when one is given, else along the
//! commanded velocity ([`MotionAhead`]).

mod config;
mod hold;
mod lookahead;
mod rule;
mod serve;
mod tick;

pub use config::ReconfigurationConfig;
pub use lookahead::MotionAhead;
pub use rule::{Outcome, Reconfigurator};
pub use serve::serve;
pub use tick::{ReconfigurationOutput, ReconfigurationTick, event_message, motion_ahead};
