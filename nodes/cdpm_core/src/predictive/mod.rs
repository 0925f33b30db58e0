//! A predictive reconfiguration rule (past the thesis): it looks at the commanded motion ahead
//! and moves the carriages *before* two cables come closer than the threshold.
//!
//! Each tick it keeps a *target* height per carriage. It checks every cable pair at every pose
//! ahead with the carriages at their targets; for the closest pair that would come within
//! `threshold + margin / 2`, it moves the target of one of the pair's two carriages, up or
//! down, to where the pair is `threshold + margin` apart (a search on the true distance whose
//! first step is the gradient's linear estimate), and repeats until nothing ahead is that
//! close. Of the four moves it takes the cheapest: travel, plus the tension margin it would
//! cost, plus penalties for nearing a limit and for arriving late. If no move clears the pair
//! before a z limit or a gap, the carriage goes to the limit that leaves the pair below the
//! threshold at the fewest poses ahead. A target is never set past a z limit or a carriage gap,
//! nor where the carriages, moving there as fast as they may, would leave a pose ahead
//! wrench-infeasible that is not already; targets that come to do so (new poses ahead) go back
//! toward home until they do not. Then the carriages move toward their targets as fast as their
//! speed and acceleration limits allow, braking to arrive; a step that would break a limit, a
//! gap or the feasibility of this tick's pose is not committed (the carriages brake or hold
//! instead, or, if every choice is infeasible, take the least infeasible). Targets only change
//! when a pair ahead gets close, so nothing chatters; with `return_home` the targets go back to
//! the home heights once they clear everything ahead by two margins. Before the first tick the
//! rule chooses targets for the start.
//!
//! The carriages do not sit at their set-points: second-order drives trail them. The rule
//! predicts where the carriages will really be at every pose ahead, from where they are and how
//! fast they move (measured), with the plant's own model of the drives following the set-points
//! it will send; feasibility is checked along that predicted path. Where the targets keep every
//! pair clear ahead but the predicted carriages would leave one below, they would be late: the
//! decision asks the platform to wait ([`crate::reconfig::Wait`]) until they will be in time.
//! That is also how the platform waits at the start while the carriages take their places.
//!
//! The gradient of a pair's distance with respect to a carriage height: the closest point at
//! parameter `s` from the carriage moves by `(1 − s)·δz·ẑ`, so `∂d/∂zᵢ = (1 − s)·n_z` and
//! `∂d/∂zⱼ = −(1 − t)·n_z`, with `n` the unit vector from the point on cable j to the one on i.
//! Near the platform, where crossed cables meet, it is about 10⁻³: a metre of travel buys a
//! millimetre of clearance.

mod config;
mod rule;
mod search;

pub use config::PredictiveConfig;

use crate::carriages::RailModel;
use crate::distance::PairDistance;
use crate::tension::TensionAllocator;
use crate::{CableGeometry, Pose};

/// The most poses ahead a tick checks (a 2 s horizon at 5 kHz).
pub const MAX_POSES_AHEAD: usize = 10_000;

/// The commanded motion from this tick on: `poses[0]` is this tick's pose, `poses[k]` the
/// pose `k · spacing_s` later.
#[derive(Debug, Clone, Copy)]
pub struct Lookahead<'a> {
    /// The poses.
    pub poses: &'a [Pose],
    /// Time between them (s).
    pub spacing_s: f64,
}

/// Where the carriages are this tick and how fast they move, as measured (m, m/s).
#[derive(Debug, Clone, Copy)]
pub struct Carriages<'a> {
    /// Heights.
    pub heights: &'a [f64],
    /// Rates.
    pub rates: &'a [f64],
}

/// The closest approach ahead.
#[derive(Debug, Clone, Copy)]
struct Approach {
    /// Index of the pose ahead.
    pose: usize,
    pair: PairDistance,
}

// Declared here, beside its submodules, so that the tick (`rule`) and the target search
// (`search`) both reach its state.
/// The predictive rule and its state: targets and carriage velocities.
#[derive(Debug)]
pub struct PredictiveRule {
    config: PredictiveConfig,
    home: Vec<f64>,
    target: Vec<f64>,
    /// Carriages the avoidance of people has in hand: their targets are its, and neither the
    /// cable pairs nor the return home move them.
    pinned: Vec<bool>,
    /// Carriage velocities over the last tick (m/s).
    velocity: Vec<f64>,
    geometry: CableGeometry,
    pairs: Vec<PairDistance>,
    allocator: TensionAllocator,
    candidate: Vec<f64>,
    /// While planning: the set-points and the time between poses ahead (`None` before the
    /// first tick, when only where the carriages go counts, not when).
    start: Vec<f64>,
    spacing: Option<f64>,
    /// How the carriages follow their set-points.
    rails: RailModel,
    /// Where the carriages are this tick and how fast they move.
    carriages: Vec<f64>,
    carriage_rates: Vec<f64>,
    /// Where the carriages will be along the motion ahead: after `m` steps, the `m`-th row of
    /// one height per carriage.
    path: Vec<f64>,
}

/// The thesis robot, which the tests drive.
#[cfg(test)]
fn thesis() -> crate::Robot {
    crate::Robot::from_yaml(include_str!("../../../../params/robots/thesis_8cable.yaml")).unwrap()
}
