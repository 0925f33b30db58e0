//! One tick of the predictive rule: plan the targets, then move the set-points toward them.

use super::{Approach, Carriages, Lookahead, MAX_POSES_AHEAD, PredictiveConfig, PredictiveRule};
use crate::carriages::RailModel;
use crate::distance::all_cable_pairs;
use crate::reconfig::{Action, Decision, Wait};
use crate::tension::{Method, Objective, TensionAllocator};
use crate::{CableGeometry, Pose, Robot};

/// How many target corrections one tick may make: each fixes the closest pair ahead.
const MAX_CORRECTIONS: usize = 32;
/// How far back toward home infeasible targets are tried, in order.
const RETURN_SHARES: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

impl PredictiveRule {
    /// A rule for `robot` (validated `config`) whose carriages stand at `heights`, which are
    /// also the home heights it may return to.
    pub fn new(robot: &Robot, config: PredictiveConfig, heights: &[f64]) -> Self {
        Self {
            config,
            home: heights.to_vec(),
            target: heights.to_vec(),
            pinned: vec![false; heights.len()],
            velocity: vec![0.0; heights.len()],
            geometry: CableGeometry::new(robot),
            pairs: Vec::new(),
            allocator: TensionAllocator::new(robot, Objective::MinimumNorm),
            candidate: heights.to_vec(),
            start: heights.to_vec(),
            spacing: None,
            rails: RailModel::of(config.rails, robot),
            carriages: heights.to_vec(),
            carriage_rates: vec![0.0; heights.len()],
            path: Vec::new(),
        }
    }

    /// The carriage targets.
    pub fn targets(&self) -> &[f64] {
        &self.target
    }

    /// Sends carriage `cable` to `z` (checked by the caller against its limits): a move for a
    /// person, which the set-points then follow within the carriages' speed and acceleration.
    pub fn set_target(&mut self, cable: usize, z: f64) {
        self.target[cable] = z;
    }

    /// Whether carriage `cable` is the avoidance of people's (see [`Self::set_target`]): while
    /// it is, the rule keeps its target, so that a cable pair or the way home cannot bring the
    /// cable back onto a limb.
    pub fn pin(&mut self, cable: usize, pinned: bool) {
        self.pinned[cable] = pinned;
    }

    /// `heights` with the pinned carriages at their targets.
    fn keeping_pinned(&self, mut heights: Vec<f64>) -> Vec<f64> {
        for ((z, target), pinned) in heights.iter_mut().zip(&self.target).zip(&self.pinned) {
            if *pinned {
                *z = *target;
            }
        }
        heights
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

    /// Before the first tick: targets for the carriages, standing at `heights`, that clear
    /// `ahead`; they go there from the first tick on, the platform waiting for them.
    pub fn preposition(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
        heights: &[f64],
        decision: &mut Decision,
    ) {
        decision.actions.clear();
        decision.platform_offset = nalgebra::Vector3::zeros();
        decision.wait = None;
        self.carriages.copy_from_slice(heights);
        self.carriage_rates.fill(0.0);
        self.plan(robot, ahead, heights, None, decision);
    }

    /// One tick of `dt` s along the commanded motion `ahead`, the carriages `measured` (`None`:
    /// at `setpoints`, moving as the rule moved them): `setpoints` become this tick's.
    pub fn decide(
        &mut self,
        robot: &Robot,
        dt: f64,
        ahead: &Lookahead<'_>,
        measured: Option<Carriages<'_>>,
        setpoints: &mut [f64],
        decision: &mut Decision,
    ) {
        decision.actions.clear();
        decision.platform_offset = nalgebra::Vector3::zeros();
        decision.wait = None;
        match measured {
            Some(carriages) => {
                self.carriages.copy_from_slice(carriages.heights);
                self.carriage_rates.copy_from_slice(carriages.rates);
            }
            None => {
                self.carriages.copy_from_slice(setpoints);
                self.carriage_rates.copy_from_slice(&self.velocity);
            }
        }
        self.plan(
            robot,
            ahead.poses,
            setpoints,
            Some(ahead.spacing_s),
            decision,
        );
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
            let profile = self.candidate.iter_mut().zip(setpoints.iter());
            for ((next, z), (v, target)) in profile.zip(self.velocity.iter().zip(&self.target)) {
                let v_new = match attempt {
                    Step::Toward => toward(target - z, *v, v_max, a_max, dt),
                    Step::Brake => v - v.signum() * v.abs().min(a_max * dt),
                    Step::Hold => 0.0,
                };
                *next = crate::round_to_nano(z + v_new * dt);
            }
            let margin = self.step_margin(robot, now, dt);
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
            self.velocity[c] = (z - setpoints[c]) / dt;
        }
        setpoints.copy_from_slice(&self.candidate);
    }

    /// The tension margin at `pose` with the carriages where the candidate set-points take
    /// them in `dt` (negative: infeasible), −∞ past a limit or a gap.
    fn step_margin(&mut self, robot: &Robot, pose: &Pose, dt: f64) -> f64 {
        if robot.check_heights(&self.candidate).is_err() {
            return f64::NEG_INFINITY;
        }
        let (mut heights, mut rates) = (self.carriages.clone(), self.carriage_rates.clone());
        self.rails
            .advance(robot, &mut heights, &mut rates, &self.candidate, dt);
        self.margin_at(robot, pose, &heights)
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

    /// Moves the targets until no pair ahead comes within the trigger band, then says whether
    /// the platform should wait for the carriages. `setpoints` are this tick's before its step;
    /// `spacing` is the time between poses ahead, to judge what the carriages can reach in time
    /// (`None`: anything, and no waiting).
    fn plan(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
        setpoints: &[f64],
        spacing: Option<f64>,
        decision: &mut Decision,
    ) {
        self.start.copy_from_slice(setpoints);
        self.spacing = spacing;
        let threshold = self.config.threshold_m;
        let margin = self.config.margin_m;
        if self.config.return_home
            && self.target != self.home
            && self
                .closest(robot, ahead, &self.target.clone())
                .is_none_or(|a| a.pair.closest.distance >= threshold + 2.0 * margin)
        {
            let home = self.keeping_pinned(self.home.clone());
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
            match self.cheapest_fix(robot, ahead, spacing, &approach) {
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
        if let Some(spacing) = spacing {
            decision.wait = self.late(robot, ahead, spacing);
        }
    }

    /// If a pose ahead is wrench-infeasible on the way to the targets, brings the targets back
    /// toward home, as little as makes every pose ahead feasible (clearance comes second to
    /// tensions).
    fn restore_feasibility(&mut self, robot: &Robot, ahead: &[Pose]) {
        if self.margin_ahead(robot, ahead, &self.target.clone()) >= 0.0 {
            return;
        }
        let from = self.target.clone();
        for share in RETURN_SHARES {
            let back = self.keeping_pinned(
                from.iter()
                    .zip(&self.home)
                    .map(|(z, home)| crate::round_to_nano(z + share * (home - z)))
                    .collect(),
            );
            if robot.check_heights(&back).is_ok() && self.margin_ahead(robot, ahead, &back) >= 0.0 {
                self.target = back;
                return;
            }
        }
    }

    /// Fills [`Self::path`] with where the carriages will be over `steps` steps ahead while
    /// their set-points go toward `target` as fast as they may (straight there before the
    /// first tick), the drives following them as the plant's do.
    fn predict(&mut self, robot: &Robot, steps: usize, target: &[f64]) {
        self.path.clear();
        self.path.extend_from_slice(&self.carriages);
        let Some(spacing) = self.spacing else {
            for _ in 0..steps {
                self.path.extend_from_slice(target);
            }
            return;
        };
        let limits = &robot.actuators;
        let (v_max, a_max) = (limits.carriage_max_speed, limits.carriage_max_accel);
        let (mut setpoints, mut velocity) = (self.start.clone(), self.velocity.clone());
        let (mut heights, mut rates) = (self.carriages.clone(), self.carriage_rates.clone());
        for _ in 0..steps {
            for ((s, v), goal) in setpoints.iter_mut().zip(&mut velocity).zip(target) {
                *v = toward(goal - *s, *v, v_max, a_max, spacing);
                *s += *v * spacing;
            }
            self.rails
                .advance(robot, &mut heights, &mut rates, &setpoints, spacing);
            self.path.extend_from_slice(&heights);
        }
    }

    /// The smallest tension margin (N) over the poses ahead while the carriages go from where
    /// they are toward `target`: negative if a pose is wrench-infeasible on the way, −∞ if one
    /// admits no equilibrium.
    pub(super) fn margin_ahead(&mut self, robot: &Robot, ahead: &[Pose], target: &[f64]) -> f64 {
        self.predict(robot, ahead.len(), target);
        let path = std::mem::take(&mut self.path);
        let n = self.carriages.len();
        let mut smallest = f64::INFINITY;
        // Pose k comes after this tick's step and k more.
        for (pose, heights) in ahead.iter().zip(path.chunks_exact(n).skip(1)) {
            smallest = smallest.min(self.margin_at(robot, pose, heights));
        }
        self.path = path;
        smallest
    }

    /// The first pair ahead that the predicted carriages would leave below the threshold, and
    /// when, where the targets keep every pair clear at every pose ahead: the carriages would
    /// be late, and waiting for them keeps the motion clear. Where the targets leave a pair
    /// below somewhere ahead anyway (at a limit), waiting would not: slowed down, the platform
    /// would only spend more ticks there.
    fn late(&mut self, robot: &Robot, ahead: &[Pose], spacing: f64) -> Option<Wait> {
        let threshold = self.config.threshold_m;
        let target = self.target.clone();
        if self
            .closest(robot, ahead, &target)
            .is_some_and(|a| a.pair.closest.distance < threshold)
        {
            return None;
        }
        self.predict(robot, ahead.len(), &target);
        let path = std::mem::take(&mut self.path);
        let n = self.carriages.len();
        let mut late = None;
        // The pairs are measured at a pose with the carriages where its tick finds them.
        for (k, (pose, heights)) in ahead.iter().zip(path.chunks_exact(n)).enumerate() {
            self.geometry.update(robot, pose, heights);
            all_cable_pairs(&self.geometry, &mut self.pairs);
            if let Some(pair) = self.pairs.iter().find(|p| p.closest.distance < threshold) {
                late = Some(Wait {
                    pair: (pair.i, pair.j),
                    ahead_s: k as f64 * spacing,
                    distance: pair.closest.distance,
                });
                break;
            }
        }
        self.path = path;
        late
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::predictive::thesis;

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
        rule.preposition(&robot, &[start], &heights, &mut decision);
        heights.copy_from_slice(rule.targets());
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
            rule.preposition(&robot, &[close], &heights, &mut decision);
            let moved = rule.targets().to_vec();
            assert_ne!(moved, robot.home_heights());
            // Far from every close pair, twice: the first decision may return, the second
            // must not move the targets again (no chatter).
            for _ in 0..2 {
                let ahead = Lookahead {
                    poses: &[clear],
                    spacing_s: 0.1,
                };
                rule.decide(&robot, 0.1, &ahead, None, &mut heights, &mut decision);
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
}
