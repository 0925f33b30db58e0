//! The search for a carriage target that clears a pair ahead, and its cost.

use super::{Approach, PredictiveRule};
use crate::distance::segment_segment;
use crate::{Pose, Robot};

/// Gradients below this are taken as this, so that the first search step stays finite.
const MIN_GRADIENT: f64 = 1e-3;
/// Bounds of the search's first step (m).
const MIN_SEARCH_STEP_M: f64 = 1e-3;
const MAX_SEARCH_STEP_M: f64 = 0.5;
/// Bisections after the pair first clears: the move is then known to 2⁻²⁰ of its bracket.
const SEARCH_BISECTIONS: usize = 20;
/// Cost, in metres of travel, of one newton of tension margin lost.
const COST_PER_MARGIN_N: f64 = 1e-3;
/// Cost, in metres of travel, of each metre a carriage would still be short of its target when
/// the pose that needs it comes.
const COST_PER_LATE_M: f64 = 10.0;
/// Cost scale of ending near a limit: this many metre·metres over the room left.
const COST_OF_LITTLE_ROOM: f64 = 1e-3;

impl PredictiveRule {
    /// Of the pair's two carriages not pinned, each up or down, the cheapest admissible new target that
    /// clears the pair; if none does, the one that brings it farthest apart, at a limit or gap.
    pub(super) fn cheapest_fix(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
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
            if self.pinned[cable] {
                continue;
            }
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
                // How far the carriage can go before the pose comes, trailing its set-point.
                let lag = self.rails.lag_s();
                let reach = spacing.map_or(f64::INFINITY, |s| {
                    v_max * (s * approach.pose as f64 - lag).max(0.0)
                });
                let late = ((z - self.carriages[cable]).abs() - reach).max(0.0);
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
}

/// A new target for one carriage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Fix {
    pub(super) cable: usize,
    pub(super) z: f64,
    /// Whether it clears the pair, or only brings it as far apart as a limit allows.
    pub(super) clears: bool,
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
