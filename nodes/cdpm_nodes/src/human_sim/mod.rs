//! `cdpm_human_sim`: a scripted operator ([`cdpm_core::human::ScriptedOperator`]) as a tracker
//! would publish them, one sample per plant tick (`joint_states(k)`), stamped with the tick, in
//! the format of one of the collision monitor's adapters: so each adapter is exercised end to
//! end, and a lockstep run sees the operator its offline twin (`cdpm simulate --human`) sees.

mod config;
mod serve;
mod tick;

pub use config::{HumanSimConfig, TrackerFormat};
pub use serve::serve;
pub use tick::{HumanSample, HumanSimTick};
