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
//! carriages go straight to targets for the start (the platform waits).
//!
//! The gradient of a pair's distance with respect to a carriage height: the closest point at
//! parameter `s` from the carriage moves by `(1 − s)·δz·ẑ`, so `∂d/∂zᵢ = (1 − s)·n_z` and
//! `∂d/∂zⱼ = −(1 − t)·n_z`, with `n` the unit vector from the point on cable j to the one on i.
//! Near the platform, where crossed cables meet, it is about 10⁻³: a metre of travel buys a
//! millimetre of clearance.

use crate::distance::{PairDistance, all_cable_pairs, segment_segment};
use crate::reconfig::{Action, ConfigError, Decision};
use crate::tension::{Method, Objective, TensionAllocator};
use crate::{CableGeometry, Pose, Robot};

/// Parameters of the predictive rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictiveConfig {
    /// No pair may come closer than this (m).
    pub threshold_m: f64,
    /// Clearance aimed for above the threshold (m); half of it is the trigger band.
    pub margin_m: f64,
    /// How far ahead the commanded motion is checked (s).
    pub horizon_s: f64,
    /// Return toward the home heights once clear of everything ahead by two margins.
    pub return_home: bool,
}

impl PredictiveConfig {
    /// Defaults for a threshold: 0.1 mm margin, 2 s ahead, no return home. The margin is small
    /// because clearance is dear: where crossed cables come close, near the platform, a metre
    /// of carriage travel buys about a millimetre (thesis robot).
    pub fn new(threshold_m: f64) -> Self {
        Self {
            threshold_m,
            margin_m: 1e-4,
            horizon_s: 2.0,
            return_home: false,
        }
    }

    /// Refuses non-finite or non-positive values, naming the parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (field, value) in [
            ("threshold", self.threshold_m),
            ("margin", self.margin_m),
            ("horizon", self.horizon_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError {
                    field,
                    reason: format!("must be a finite number > 0, got {value}"),
                });
            }
        }
        Ok(())
    }
}

/// The most poses ahead a tick checks (a 2 s horizon at 5 kHz).
pub const MAX_POSES_AHEAD: usize = 10_000;
/// How many target corrections one tick may make: each fixes the closest pair ahead.
const MAX_CORRECTIONS: usize = 32;
/// Gradients below this are taken as this, so that the first search step stays finite.
const MIN_GRADIENT: f64 = 1e-3;
/// Bounds of the search's first step (m).
const MIN_SEARCH_STEP_M: f64 = 1e-3;
const MAX_SEARCH_STEP_M: f64 = 0.5;
/// How far back toward home infeasible targets are tried, in order.
const RETURN_SHARES: [f64; 4] = [0.25, 0.5, 0.75, 1.0];
/// Bisections after the pair first clears: the move is then known to 2⁻²⁰ of its bracket.
const SEARCH_BISECTIONS: usize = 20;
/// Cost, in metres of travel, of one newton of tension margin lost.
const COST_PER_MARGIN_N: f64 = 1e-3;
/// Cost, in metres of travel, of each metre a carriage would still be short of its target when
/// the pose that needs it comes.
const COST_PER_LATE_M: f64 = 10.0;
/// Cost scale of ending near a limit: this many metre·metres over the room left.
const COST_OF_LITTLE_ROOM: f64 = 1e-3;

/// The commanded motion from this tick on: `poses[0]` is this tick's pose, `poses[k]` the
/// pose `k · spacing_s` later.
#[derive(Debug, Clone, Copy)]
pub struct Lookahead<'a> {
    /// The poses.
    pub poses: &'a [Pose],
    /// Time between them (s).
    pub spacing_s: f64,
}

/// The closest approach ahead.
#[derive(Debug, Clone, Copy)]
struct Approach {
    /// Index of the pose ahead.
    pose: usize,
    pair: PairDistance,
}

/// The predictive rule and its state: targets and carriage velocities.
#[derive(Debug)]
pub struct PredictiveRule {
    config: PredictiveConfig,
    home: Vec<f64>,
    target: Vec<f64>,
    /// Carriage velocities over the last tick (m/s).
    velocity: Vec<f64>,
    geometry: CableGeometry,
    pairs: Vec<PairDistance>,
    allocator: TensionAllocator,
    candidate: Vec<f64>,
    /// While planning: where the carriages are and the time between poses ahead (`None`
    /// before the first tick, when they go straight to their targets).
    start: Vec<f64>,
    spacing: Option<f64>,
}

impl PredictiveRule {
    /// A rule for `robot` (validated `config`) whose carriages stand at `heights`, which are
    /// also the home heights it may return to.
    pub fn new(robot: &Robot, config: PredictiveConfig, heights: &[f64]) -> Self {
        Self {
            config,
            home: heights.to_vec(),
            target: heights.to_vec(),
            velocity: vec![0.0; heights.len()],
            geometry: CableGeometry::new(robot),
            pairs: Vec::new(),
            allocator: TensionAllocator::new(robot, Objective::MinimumNorm),
            candidate: heights.to_vec(),
            start: heights.to_vec(),
            spacing: None,
        }
    }

    /// The carriage targets.
    pub fn targets(&self) -> &[f64] {
        &self.target
    }

    /// How many poses ahead to pass to [`Self::decide`], `spacing_s` apart (at most
    /// [`MAX_POSES_AHEAD`]; just this tick's without a positive spacing, as for a trajectory of
    /// one sample).
    pub fn poses_ahead(&self, spacing_s: f64) -> usize {
        if spacing_s.is_nan() || spacing_s <= 0.0 {
            return 1;
        }
        let steps = (self.config.horizon_s / spacing_s).ceil();
        if steps.is_finite() && steps < MAX_POSES_AHEAD as f64 {
            steps as usize + 1
        } else {
            MAX_POSES_AHEAD
        }
    }

    /// Before the first tick: the carriages go straight to targets that clear `ahead` (the
    /// plant holds the platform meanwhile). `heights` is set to them.
    pub fn preposition(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
        heights: &mut [f64],
        decision: &mut Decision,
    ) {
        decision.actions.clear();
        decision.platform_offset = nalgebra::Vector3::zeros();
        self.plan(robot, ahead, heights, None, decision);
        heights.copy_from_slice(&self.target);
        self.velocity.fill(0.0);
    }

    /// One tick of `dt` s along the commanded motion `ahead`; `heights` (where the carriages
    /// are) becomes where they are this tick.
    pub fn decide(
        &mut self,
        robot: &Robot,
        dt: f64,
        ahead: &Lookahead<'_>,
        heights: &mut [f64],
        decision: &mut Decision,
    ) {
        decision.actions.clear();
        decision.platform_offset = nalgebra::Vector3::zeros();
        self.plan(robot, ahead.poses, heights, Some(ahead.spacing_s), decision);
        let Some(now) = ahead.poses.first() else {
            return;
        };
        let limits = &robot.actuators;
        let (v_max, a_max) = (limits.carriage_max_speed, limits.carriage_max_accel);
        // Toward the targets at full speed, braking to arrive; else braking; else holding; and
        // if none of them keeps this tick's pose feasible, the least infeasible. Holding from
        // more than `a_max·dt` of speed exceeds the acceleration limit: the drive then lags.
        let mut least_bad: Option<(f64, Vec<f64>)> = None;
        for attempt in [Step::Toward, Step::Brake, Step::Hold] {
            let carriages = self.candidate.iter_mut().zip(heights.iter());
            for ((next, z), (v, target)) in carriages.zip(self.velocity.iter().zip(&self.target)) {
                let v_new = match attempt {
                    Step::Toward => toward(target - z, *v, v_max, a_max, dt),
                    Step::Brake => v - v.signum() * v.abs().min(a_max * dt),
                    Step::Hold => 0.0,
                };
                *next = crate::round_to_nano(z + v_new * dt);
            }
            let margin = self.step_margin(robot, now);
            if margin >= 0.0 {
                least_bad = None;
                break;
            }
            // Ties (all past a limit) go to the later, gentler choice: holding last.
            if least_bad.as_ref().is_none_or(|(m, _)| margin >= *m) {
                least_bad = Some((margin, self.candidate.clone()));
            }
        }
        if let Some((_, least_bad)) = least_bad {
            self.candidate = least_bad;
        }
        for (c, z) in self.candidate.iter().enumerate() {
            self.velocity[c] = (z - heights[c]) / dt;
        }
        heights.copy_from_slice(&self.candidate);
    }

    /// The tension margin at `pose` with the candidate heights (negative: infeasible), −∞ past
    /// a limit or a gap.
    fn step_margin(&mut self, robot: &Robot, pose: &Pose) -> f64 {
        if robot.check_heights(&self.candidate).is_err() {
            return f64::NEG_INFINITY;
        }
        let candidate = self.candidate.clone();
        self.margin_at(robot, pose, &candidate)
    }

    fn margin_at(&mut self, robot: &Robot, pose: &Pose, heights: &[f64]) -> f64 {
        self.geometry.update(robot, pose, heights);
        let margin = self
            .allocator
            .solve(&self.geometry.structure, Method::Fast)
            .margin;
        if margin.is_nan() {
            f64::NEG_INFINITY
        } else {
            margin
        }
    }

    /// Moves the targets until no pair ahead comes within the trigger band. `spacing` is the
    /// time between poses ahead, to judge what the carriages at `heights` can reach in time
    /// (`None`: anything).
    fn plan(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
        heights: &[f64],
        spacing: Option<f64>,
        decision: &mut Decision,
    ) {
        self.start.copy_from_slice(heights);
        self.spacing = spacing;
        let threshold = self.config.threshold_m;
        let margin = self.config.margin_m;
        if self.config.return_home
            && self.target != self.home
            && self
                .closest(robot, ahead, &self.target.clone())
                .is_none_or(|a| a.pair.closest.distance >= threshold + 2.0 * margin)
        {
            let home = self.home.clone();
            let clear = self
                .closest(robot, ahead, &home)
                .is_none_or(|a| a.pair.closest.distance >= threshold + margin);
            if clear && self.margin_ahead(robot, ahead, &home) >= 0.0 {
                self.target = home;
            }
        }
        self.restore_feasibility(robot, ahead);
        let mut unfixable: Vec<(usize, usize)> = Vec::new();
        for _ in 0..MAX_CORRECTIONS {
            let target = self.target.clone();
            let Some(approach) = self.closest_excluding(robot, ahead, &target, &unfixable) else {
                break;
            };
            let d = approach.pair.closest.distance;
            if d >= threshold + margin / 2.0 {
                break;
            }
            let pair = (approach.pair.i, approach.pair.j);
            match self.cheapest_fix(robot, ahead, heights, spacing, &approach) {
                Some(fix) => {
                    self.target[fix.cable] = fix.z;
                    decision.actions.push(Action {
                        pair,
                        distance: d,
                        cable: fix.cable,
                        z: fix.z,
                        moved: true,
                    });
                    if !fix.clears {
                        unfixable.push(pair);
                    }
                }
                None => {
                    unfixable.push(pair);
                    decision.actions.push(Action {
                        pair,
                        distance: d,
                        cable: pair.0,
                        z: self.target[pair.0],
                        moved: false,
                    });
                }
            }
        }
    }

    /// If a pose ahead is wrench-infeasible with the carriages at their targets, brings the
    /// targets back toward home, as little as makes every pose ahead feasible (clearance comes
    /// second to tensions).
    fn restore_feasibility(&mut self, robot: &Robot, ahead: &[Pose]) {
        if self.margin_ahead(robot, ahead, &self.target.clone()) >= 0.0 {
            return;
        }
        let from = self.target.clone();
        for share in RETURN_SHARES {
            let back: Vec<f64> = from
                .iter()
                .zip(&self.home)
                .map(|(z, home)| crate::round_to_nano(z + share * (home - z)))
                .collect();
            if robot.check_heights(&back).is_ok() && self.margin_ahead(robot, ahead, &back) >= 0.0 {
                self.target = back;
                return;
            }
        }
    }

    /// Of the pair's two carriages, each up or down, the cheapest admissible new target that
    /// clears the pair; if none does, the one that brings it farthest apart, at a limit or gap.
    fn cheapest_fix(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
        heights: &[f64],
        spacing: Option<f64>,
        approach: &Approach,
    ) -> Option<Fix> {
        let c = &approach.pair.closest;
        let aim = self.config.threshold_m + self.config.margin_m;
        let n_z = (c.on_first.z - c.on_second.z) / c.distance.max(f64::MIN_POSITIVE);
        let gradients = [
            (approach.pair.i, (1.0 - c.s) * n_z),
            (approach.pair.j, -(1.0 - c.t) * n_z),
        ];
        let margin_before = self.margin_ahead(robot, ahead, &self.target.clone());
        let v_max = robot.actuators.carriage_max_speed;
        let pose = ahead[approach.pose];
        let mut best: Option<(f64, usize, f64)> = None;
        // Without a clearing move: the fewest poses ahead below the threshold, then the widest
        // distance, with the carriage and its height; to beat standing still.
        let standing = self.pair_ahead(robot, ahead, &self.target.clone(), approach);
        let mut widest: Option<((usize, f64), usize, f64)> = None;
        for (cable, gradient) in gradients {
            // The linear estimate of the move needed, as the search's first step.
            let first_step = ((aim - c.distance) / gradient.abs().max(MIN_GRADIENT))
                .clamp(MIN_SEARCH_STEP_M, MAX_SEARCH_STEP_M);
            for direction in [1.0, -1.0] {
                let clearing =
                    self.clearing_height(robot, &pose, approach, cable, direction, first_step);
                let z = match clearing {
                    Some(z) => z,
                    None => crate::round_to_nano(robot.travel_limit(
                        cable,
                        &self.target,
                        direction > 0.0,
                    )),
                };
                let mut moved = self.target.clone();
                moved[cable] = z;
                if robot.check_heights(&moved).is_err() {
                    continue;
                }
                // Feasible ahead, or at least no less so than without the move.
                let margin_after = self.margin_ahead(robot, ahead, &moved);
                if margin_after < margin_before.min(0.0) {
                    continue;
                }
                if clearing.is_none() {
                    let reached = self.pair_ahead(robot, ahead, &moved, approach);
                    if better(reached, widest.map_or(standing, |(w, _, _)| w)) {
                        widest = Some((reached, cable, z));
                    }
                    continue;
                }
                let reach = spacing.map_or(f64::INFINITY, |s| v_max * s * approach.pose as f64);
                let late = ((z - heights[cable]).abs() - reach).max(0.0);
                let cost = (z - self.target[cable]).abs()
                    + COST_PER_MARGIN_N * (margin_before - margin_after).max(0.0)
                    + COST_PER_LATE_M * late
                    + COST_OF_LITTLE_ROOM / room(robot, &moved, cable).max(1e-6);
                if best.is_none_or(|(b, _, _)| cost < b) {
                    best = Some((cost, cable, z));
                }
            }
        }
        match (best, widest) {
            (Some((_, cable, z)), _) => Some(Fix {
                cable,
                z,
                clears: true,
            }),
            (None, Some((_, cable, z))) => Some(Fix {
                cable,
                z,
                clears: false,
            }),
            (None, None) => None,
        }
    }

    /// For the approach's pair over the poses ahead with the carriages at `heights`: how many
    /// poses it is below the threshold at, and its smallest distance.
    fn pair_ahead(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
        heights: &[f64],
        approach: &Approach,
    ) -> (usize, f64) {
        let (i, j) = (approach.pair.i, approach.pair.j);
        let mut below = 0;
        let mut smallest = f64::INFINITY;
        for pose in ahead {
            self.geometry.update(robot, pose, heights);
            let d = segment_segment(&self.geometry.segment(i), &self.geometry.segment(j)).distance;
            below += usize::from(d < self.config.threshold_m);
            smallest = smallest.min(d);
        }
        (below, smallest)
    }

    /// The height, moving carriage `cable` from its target in `direction` (±1), at which the
    /// approach's pair is `threshold + margin` apart at its pose: steps that double from
    /// `first_step`, the last one at the z limit or carriage gap, until the pair clears, then
    /// bisection. `None` if it does not clear even at the limit.
    fn clearing_height(
        &mut self,
        robot: &Robot,
        pose: &Pose,
        approach: &Approach,
        cable: usize,
        direction: f64,
        first_step: f64,
    ) -> Option<f64> {
        let aim = self.config.threshold_m + self.config.margin_m;
        let (i, j) = (approach.pair.i, approach.pair.j);
        let start = self.target[cable];
        let mut moved = self.target.clone();
        let mut distance_at = |rule: &mut Self, z: f64| -> Option<f64> {
            moved[cable] = z;
            robot.check_heights(&moved).ok()?;
            rule.geometry.update(robot, pose, &moved);
            Some(segment_segment(&rule.geometry.segment(i), &rule.geometry.segment(j)).distance)
        };
        // The farthest the carriage may go this way: the last step is the limit itself.
        let limit = robot.travel_limit(cable, &self.target, direction > 0.0);
        let room = (limit - start) * direction;
        if room <= 0.0 {
            return None;
        }
        let (mut short, mut step) = (0.0, first_step.min(room));
        let mut clear = loop {
            if distance_at(self, start + direction * step)? >= aim {
                break step;
            }
            if step >= room {
                return None;
            }
            short = step;
            step = (step * 2.0).min(room);
        };
        for _ in 0..SEARCH_BISECTIONS {
            let middle = 0.5 * (short + clear);
            if distance_at(self, start + direction * middle)? >= aim {
                clear = middle;
            } else {
                short = middle;
            }
        }
        Some(crate::round_to_nano(start + direction * clear))
    }

    /// The smallest tension margin (N) over the poses ahead while the carriages go from where
    /// they are to `target` as fast as they may (straight there before the first tick):
    /// negative if a pose is wrench-infeasible on the way, −∞ if one admits no equilibrium.
    fn margin_ahead(&mut self, robot: &Robot, ahead: &[Pose], target: &[f64]) -> f64 {
        let limits = &robot.actuators;
        let (v_max, a_max) = (limits.carriage_max_speed, limits.carriage_max_accel);
        let mut heights = self.start.clone();
        let mut velocity = self.velocity.clone();
        let mut smallest = f64::INFINITY;
        for pose in ahead {
            match self.spacing {
                // Pose k is k steps after this tick's, which is itself one step on.
                Some(spacing) => {
                    for ((z, v), goal) in heights.iter_mut().zip(&mut velocity).zip(target) {
                        *v = toward(goal - *z, *v, v_max, a_max, spacing);
                        *z += *v * spacing;
                    }
                }
                None => heights.copy_from_slice(target),
            }
            smallest = smallest.min(self.margin_at(robot, pose, &heights));
        }
        smallest
    }

    fn closest(&mut self, robot: &Robot, ahead: &[Pose], heights: &[f64]) -> Option<Approach> {
        self.closest_excluding(robot, ahead, heights, &[])
    }

    /// The closest pair over the poses ahead with the carriages at `heights`, leaving out
    /// `excluded` pairs.
    fn closest_excluding(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
        heights: &[f64],
        excluded: &[(usize, usize)],
    ) -> Option<Approach> {
        let mut closest: Option<Approach> = None;
        for (index, pose) in ahead.iter().enumerate() {
            self.geometry.update(robot, pose, heights);
            all_cable_pairs(&self.geometry, &mut self.pairs);
            for pair in &self.pairs {
                if excluded.contains(&(pair.i, pair.j)) {
                    continue;
                }
                if closest.is_none_or(|a| pair.closest.distance < a.pair.closest.distance) {
                    closest = Some(Approach {
                        pose: index,
                        pair: *pair,
                    });
                }
            }
        }
        closest
    }
}

/// A new target for one carriage.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fix {
    cable: usize,
    z: f64,
    /// Whether it clears the pair, or only brings it as far apart as a limit allows.
    clears: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Step {
    Toward,
    Brake,
    Hold,
}

/// The velocity for the next tick of a carriage `error` m from its target at velocity `v`:
/// as fast as allowed while it can still brake to a stop at the target, within `a_max` of `v`.
fn toward(error: f64, v: f64, v_max: f64, a_max: f64, dt: f64) -> f64 {
    // Covering `error` takes this tick's step plus the braking distance: e ≥ v·dt + v²/(2a).
    let distance = error.abs();
    // Close enough to land this tick, within the speed limit, and stop the next.
    if distance <= a_max * dt * dt && distance / dt <= v_max && (error / dt - v).abs() <= a_max * dt
    {
        return error / dt;
    }
    let brakeable = a_max * (-dt + (dt * dt + 2.0 * distance / a_max).sqrt());
    let wanted = error.signum() * brakeable.min(v_max).min(distance / dt);
    wanted.clamp(v - a_max * dt, v + a_max * dt)
}

/// Whether `(poses below, smallest distance)` is better than `than`: fewer poses below, or as
/// many and wider apart by more than rounding (a nanometre).
fn better((below, distance): (usize, f64), (than_below, than_distance): (usize, f64)) -> bool {
    below < than_below || (below == than_below && distance > than_distance + 1e-9)
}

/// Room (m) carriage `cable` has left at `heights` to its nearest z limit or neighbour gap.
fn room(robot: &Robot, heights: &[f64], cable: usize) -> f64 {
    let z = heights[cable];
    (robot.raise_limit(cable, heights) - z).min(z - robot.lower_limit(cable, heights))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis() -> Robot {
        Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap()
    }

    #[test]
    fn a_carriage_accelerates_cruises_and_brakes_onto_its_target() {
        // 1 m/s, 10 m/s², 0.1 s ticks: one tick to full speed, and e ≥ v·dt + v²/2a to brake.
        let (v_max, a_max, dt) = (1.0, 10.0, 0.1);
        assert_eq!(toward(1.0, 0.0, v_max, a_max, dt), 1.0);
        // 5 cm to go at 1 m/s: it lands (0.5 m/s), and stops the tick after.
        assert_eq!(toward(0.05, 1.0, v_max, a_max, dt), 0.5);
        // At 100 Hz it brakes: 10·(−0.01 + √(0.0001 + 0.01)) m/s.
        let braking = toward(0.05, 1.0, v_max, a_max, 0.01);
        assert!((braking - 10.0 * (-0.01 + 0.0101_f64.sqrt())).abs() < 1e-12);
        // Never past the target in one step, and within a·dt of the last velocity.
        assert_eq!(toward(0.001, 0.0, v_max, a_max, dt), 0.01);
        assert_eq!(toward(-1.0, 1.0, v_max, a_max, 0.01), 0.9);
        assert_eq!(toward(0.0, 0.0, v_max, a_max, dt), 0.0);
        // A late tick (0.2 s) may not land 0.3 m away: that would be 1.5 m/s.
        assert!(toward(0.3, 1.0, v_max, a_max, 0.2) <= v_max);
    }

    #[test]
    fn a_start_pose_already_too_close_is_cleared_before_the_first_tick() {
        // The circular run starts with the four same-rail pairs at 0.1315 m.
        let robot = thesis();
        let start = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let mut heights = robot.home_heights();
        let mut rule = PredictiveRule::new(&robot, PredictiveConfig::new(0.132), &heights);
        let mut decision = Decision::default();
        rule.preposition(&robot, &[start], &mut heights, &mut decision);
        let closest = rule.closest(&robot, &[start], &heights).unwrap();
        assert!(closest.pair.closest.distance >= 0.132);
        assert!(robot.check_heights(&heights).is_ok());
        assert_eq!(decision.actions.len(), 4, "{:?}", decision.actions);
        assert!(decision.actions.iter().all(|a| a.moved));
    }

    #[test]
    fn targets_stay_where_they_are_until_asked_to_return_home() {
        let robot = thesis();
        // At home, cables 3 and 4 pass at 0.1201 m there, and every pair at 0.1320 m or more
        // at the centre.
        let close = Pose::from_xyz_rpy([2.0, 2.0, 4.0], [0.0; 3]);
        let clear = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        for return_home in [false, true] {
            let mut heights = robot.home_heights();
            let config = PredictiveConfig {
                return_home,
                ..PredictiveConfig::new(0.1205)
            };
            let mut rule = PredictiveRule::new(&robot, config, &heights);
            let mut decision = Decision::default();
            rule.preposition(&robot, &[close], &mut heights, &mut decision);
            let moved = rule.targets().to_vec();
            assert_ne!(moved, robot.home_heights());
            // Far from every close pair, twice: the first decision may return, the second
            // must not move the targets again (no chatter).
            for _ in 0..2 {
                let ahead = Lookahead {
                    poses: &[clear],
                    spacing_s: 0.1,
                };
                rule.decide(&robot, 0.1, &ahead, &mut heights, &mut decision);
            }
            let expected = if return_home {
                robot.home_heights()
            } else {
                moved
            };
            assert_eq!(
                rule.targets(),
                expected.as_slice(),
                "return_home {return_home}"
            );
        }
    }

    #[test]
    fn a_senseless_parameter_is_refused_by_name() {
        let bad = PredictiveConfig {
            horizon_s: 0.0,
            ..PredictiveConfig::new(0.132)
        };
        assert_eq!(bad.validate().unwrap_err().field, "horizon");
        let nan = PredictiveConfig {
            margin_m: f64::NAN,
            ..PredictiveConfig::new(0.132)
        };
        assert_eq!(nan.validate().unwrap_err().field, "margin");
        assert!(PredictiveConfig::new(0.132).validate().is_ok());
    }
}
