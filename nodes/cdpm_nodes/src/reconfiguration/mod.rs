//! `cdpm_reconfiguration`: a reconfiguration rule on the commanded pose, the measured carriages
//! and the collision monitor's `clearance(k)`, giving the carriage set-points, the rule's events
//! and `motion_hold`. The rule is the `policy` parameter: `thesis` (Fig. 15, eq. 4-5/4-6) or
//! `predictive` ([`cdpm_core::predictive`]).
//!
//! The rule decides from the previous set-points (the carriages it commanded), with the pair
//! distances the collision monitor measured at the measured heights; with ideal rails the two are
//! the same, and the run is step for step that of `cdpm simulate`. While any carriage is further
//! than `hold_tolerance_m` from its set-point, the rule asks the trajectory to pause; so it does
//! on the first tick when the predictive rule pre-positions the carriages.
//!
//! The predictive rule looks ahead along `trajectory_file` when one is given, else along the
//! commanded velocity ([`MotionAhead`]).

mod config;
mod lookahead;
mod rule;
mod serve;
mod tick;

pub use config::ReconfigurationConfig;
pub use lookahead::MotionAhead;
pub use rule::{Outcome, Reconfigurator};
pub use serve::serve;
pub use tick::{ReconfigurationOutput, ReconfigurationTick, event_message, motion_ahead};
