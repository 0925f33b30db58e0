//! `cdpm_plant`: the hardware stand-in. Winches follow their length commands at up to
//! `winch_max_speed`; carriages follow their set-points ideally (`rail_model: ideal`) or as
//! second-order drives with speed, acceleration and mechanical limits ([`cdpm_core::plant`]).
//!
//! Each tick the plant publishes `joint_states` (and `/clock`, in lockstep), then applies that
//! tick's winch and rail commands ([`PlantTick`]): it *stops* on an e-stop or lost commands and
//! says so on `plant_hold`, and *refuses* a tick's command it cannot carry out. The e-stop
//! latches until `~/reset_estop` (std_srvs/Trigger), and the plant starts latched.

mod config;
mod estop;
mod inputs;
mod latency;
mod notice;
mod pacer;
mod serve;
mod tick;

pub use config::{PlantConfig, PlantMode};
pub use estop::{Latched, STILL_LISTENING};
pub use pacer::tick_start;
pub use serve::serve;
pub(crate) use serve::{NOT_ACTIVE, Safety, on_safety, refuse_reset, safety_events};
pub use tick::{PlantStep, PlantTick, StopCause, TickOutcome};

/// Longest a realtime plant waits for `wait_for_readers` before its first tick.
pub const READERS_WAIT: std::time::Duration = std::time::Duration::from_secs(10);
