//! The thesis' online reconfiguration rule (Fig. 15, eq. 4-5 and 4-6).
//!
//! Every decision period, with the platform at the commanded pose and the carriages where they
//! are, every cable pair is measured. For each pair `i < j` closer than the threshold the higher
//! carriage (ties: `i`) is raised by `Δq`, at most once per cable per decision. Rails are ideal:
//! a carriage is at its set-point at once. A carriage that cannot rise (mechanical limit, or
//! the minimum gap below the next carriage on a shared rail) holds and is reported; with
//! [`OnLimit::Repulsive`] the platform is also pushed away along the gradient of the pair's
//! distance (Meziane et al., thesis ref. 47) and so leaves the commanded trajectory.

use nalgebra::Vector3;

use crate::Robot;
use crate::choice::Choice;
use crate::distance::PairDistance;

/// What to do when the carriage that should rise cannot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OnLimit {
    /// Keep the carriage where it is and report it; the trajectory stays as commanded.
    Hold,
    /// Hold, and offset the platform by `gain · (threshold − d) · ∇ₚd` summed over the blocked
    /// pairs, at most `max_offset_m` long: a repulsive force through a unit compliance. `∇ₚd`
    /// is the gradient of the pair distance with respect to the platform position.
    Repulsive {
        /// Offset per metre of missing clearance per unit gradient (dimensionless).
        gain: f64,
        /// Longest offset from the commanded position (m).
        max_offset_m: f64,
    },
}

/// Which [`OnLimit`] behaviour, without its gains: what a config or the CLI chooses by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnLimitKind {
    /// [`OnLimit::Hold`].
    Hold,
    /// [`OnLimit::Repulsive`].
    Repulsive,
}

impl Choice for OnLimitKind {
    const ALL: &'static [Self] = &[Self::Hold, Self::Repulsive];

    fn name(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::Repulsive => "repulsive",
        }
    }
}

/// Parameters of the thesis rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisRuleConfig {
    /// Pairs closer than this trigger a move (m).
    pub threshold_m: f64,
    /// Step `Δq` of one move (m).
    pub step_m: f64,
    /// Time between decisions (s).
    pub decision_period_s: f64,
    /// Behaviour at a carriage limit.
    pub on_limit: OnLimit,
}

/// A rule parameter that makes no sense.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct ConfigError {
    /// Parameter name.
    pub field: &'static str,
    /// What is wrong.
    pub reason: String,
}

impl ThesisRuleConfig {
    /// The thesis' settings for a given threshold: Δq = 0.1 m, 0.1 s decisions, hold at limits.
    pub fn new(threshold_m: f64) -> Self {
        Self {
            threshold_m,
            step_m: 0.1,
            decision_period_s: 0.1,
            on_limit: OnLimit::Hold,
        }
    }

    /// Refuses non-finite or non-positive values, naming the parameter.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError {
                    field,
                    reason: format!("must be a finite number > 0, got {v}"),
                })
            }
        };
        positive("threshold", self.threshold_m)?;
        positive("dq", self.step_m)?;
        positive("decision_period", self.decision_period_s)?;
        if let OnLimit::Repulsive { gain, max_offset_m } = self.on_limit {
            positive("repulsive_gain", gain)?;
            positive("repulsive_max_offset", max_offset_m)?;
        }
        Ok(())
    }
}

/// One outcome of a decision for a pair below the threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action {
    /// The pair `(i, j)`, 0-based, `i < j`.
    pub pair: (usize, usize),
    /// Measured distance that triggered it (m).
    pub distance: f64,
    /// The carriage chosen to rise (0-based).
    pub cable: usize,
    /// Its height after the decision (m).
    pub z: f64,
    /// True if it rose; false if it was held at its limit.
    pub moved: bool,
}

/// The outcome of one decision. Buffers are reused between decisions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Decision {
    /// Moves and held carriages, in pair order.
    pub actions: Vec<Action>,
    /// Offset of the platform from its commanded position (m); zero unless
    /// [`OnLimit::Repulsive`] acted.
    pub platform_offset: Vector3<f64>,
    /// Whether the platform should wait for the carriages (the predictive rule only).
    pub wait: Option<Wait>,
    /// Carriages moved (or held at a limit) away from a person's limb this tick.
    pub human_actions: Vec<crate::human::HumanAction>,
    /// A cable is closer to a limb than the human threshold: the platform holds.
    pub human_hold: Option<crate::human::HumanHold>,
}

/// The carriages, following their set-points, would reach the heights that clear a pair only
/// after the platform gets there: the platform should wait.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wait {
    /// The pair `(i, j)`, 0-based, `i < j`.
    pub pair: (usize, usize),
    /// How far ahead along the motion it would be below the threshold (s; 0: now).
    pub ahead_s: f64,
    /// Its distance there with the carriages where they would be (m).
    pub distance: f64,
}

/// The rule with its state (time of the last decision, which carriages moved in it).
#[derive(Debug, Clone)]
pub struct ThesisRule {
    config: ThesisRuleConfig,
    last_decision_t: Option<f64>,
    moved: Vec<bool>,
    measured: Vec<f64>,
}

impl ThesisRule {
    /// A rule for `robot`; `config` must have passed [`ThesisRuleConfig::validate`].
    pub fn new(robot: &Robot, config: ThesisRuleConfig) -> Self {
        Self {
            config,
            last_decision_t: None,
            moved: vec![false; robot.cable_count()],
            measured: vec![0.0; robot.cable_count()],
        }
    }

    /// Whether a decision is due at time `t` (s). The first call always is.
    pub fn is_due(&self, t: f64) -> bool {
        // A thousandth of the period absorbs the rounding of sample times such as 0.1·k.
        self.last_decision_t
            .is_none_or(|last| t - last >= self.config.decision_period_s * (1.0 - 1e-3))
    }

    /// Decides at time `t` from `pairs` (all pairs, measured at the commanded pose with the
    /// carriages at `heights`), raising carriages in `heights` in place.
    pub fn decide(
        &mut self,
        robot: &Robot,
        t: f64,
        pairs: &[PairDistance],
        heights: &mut [f64],
        decision: &mut Decision,
    ) {
        self.last_decision_t = Some(t);
        self.moved.fill(false);
        // Which carriage is higher is judged at the heights that were measured, not at heights
        // this decision has already raised.
        self.measured.copy_from_slice(heights);
        decision.actions.clear();
        decision.platform_offset = Vector3::zeros();
        let threshold = self.config.threshold_m;
        for pair in pairs.iter().filter(|p| p.closest.distance < threshold) {
            // Eq. 4-5: the carriage that is higher rises (ties: the lower-numbered cable).
            let cable = if self.measured[pair.i] >= self.measured[pair.j] {
                pair.i
            } else {
                pair.j
            };
            // At most one move per cable per decision; a held carriage reports every pair.
            if self.moved[cable] {
                continue;
            }
            let limit = robot.raise_limit(cable, heights);
            let current = heights[cable];
            let moved = current < limit - 1e-9;
            self.moved[cable] = moved;
            if moved {
                // Eq. 4-6, stopping at the limit if the full step would pass it.
                let target = (current + self.config.step_m).min(limit);
                heights[cable] = crate::round_to_nano(target);
            } else if matches!(self.config.on_limit, OnLimit::Repulsive { .. }) {
                // Summed relative to the threshold so that no gain or threshold can overflow
                // the sum; each term is at most one gradient long.
                decision.platform_offset +=
                    (threshold - pair.closest.distance) / threshold * distance_gradient(pair);
            }
            decision.actions.push(Action {
                pair: (pair.i, pair.j),
                distance: pair.closest.distance,
                cable,
                z: heights[cable],
                moved,
            });
        }
        if let OnLimit::Repulsive { gain, max_offset_m } = self.config.on_limit {
            let direction = decision.platform_offset;
            let length = direction.norm() * gain * threshold;
            decision.platform_offset = if length > max_offset_m {
                // Also covers an infinite product: the direction is kept at full length.
                direction.normalize() * max_offset_m
            } else {
                direction * (gain * threshold)
            };
        }
    }
}

/// Gradient of a pair's distance with respect to a translation of the platform. The closest
/// point at parameter `s` from the carriage moves by `s·δp`, so `∇ₚd = (s − t)·n` with `n` the
/// unit vector from the point on cable j to the point on cable i.
fn distance_gradient(pair: &PairDistance) -> Vector3<f64> {
    let c = &pair.closest;
    let between = c.on_first - c.on_second;
    if c.distance <= 0.0 {
        return Vector3::zeros();
    }
    between / c.distance * (c.s - c.t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CableGeometry, Pose, distance::all_cable_pairs};

    fn thesis() -> Robot {
        Robot::from_yaml(include_str!("../../../params/robots/thesis_8cable.yaml")).unwrap()
    }

    /// The thesis robot with cable 1's carriage unable to rise above its home height.
    fn thesis_with_cable_1_capped_at_home() -> Robot {
        let yaml = include_str!("../../../params/robots/thesis_8cable.yaml").replacen(
            "z_limits: [0.0, 10.0]",
            "z_limits: [0.0, 7.5]",
            1,
        );
        Robot::from_yaml(&yaml).unwrap()
    }

    fn decide_at(
        robot: &Robot,
        config: ThesisRuleConfig,
        pose: &Pose,
        heights: &mut [f64],
    ) -> Decision {
        let geometry = CableGeometry::compute(robot, pose, heights);
        let mut pairs = Vec::new();
        all_cable_pairs(&geometry, &mut pairs);
        let mut rule = ThesisRule::new(robot, config);
        let mut decision = Decision::default();
        rule.decide(robot, 0.0, &pairs, heights, &mut decision);
        decision
    }

    #[test]
    fn raises_the_higher_carriage_once_per_decision() {
        // At the circular run's first pose all four same-rail pairs are at ≈ 0.1315 m.
        let robot = thesis();
        let mut heights = robot.home_heights();
        let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let d = decide_at(&robot, ThesisRuleConfig::new(0.132), &pose, &mut heights);
        let moved: Vec<_> = d
            .actions
            .iter()
            .map(|a| (a.pair, a.cable, a.moved))
            .collect();
        assert_eq!(
            moved,
            vec![
                ((0, 1), 0, true),
                ((2, 3), 2, true),
                ((4, 5), 4, true),
                ((6, 7), 6, true)
            ]
        );
        assert_eq!(heights, vec![7.6, 0.5, 7.6, 0.5, 7.6, 0.5, 7.6, 0.5]);
    }

    #[test]
    fn the_higher_carriage_is_judged_at_the_measured_heights() {
        // Pairs (1, 2) and (1, 3) both close; cable 3 starts 5 cm above cable 1. Cable 3 must
        // rise for pair (1, 3) even though cable 1 has just risen above it for pair (1, 2).
        let robot = thesis();
        let mut heights = robot.home_heights();
        heights[2] = 7.55;
        let geometry = CableGeometry::compute(
            &robot,
            &Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]),
            &heights,
        );
        let mut pairs = Vec::new();
        all_cable_pairs(&geometry, &mut pairs);
        // Keep only the two pairs under test, both "below the threshold".
        pairs.retain(|p| (p.i, p.j) == (0, 1) || (p.i, p.j) == (0, 2));
        for p in &mut pairs {
            p.closest.distance = 0.05;
        }
        let mut rule = ThesisRule::new(&robot, ThesisRuleConfig::new(0.1));
        let mut decision = Decision::default();
        rule.decide(&robot, 0.0, &pairs, &mut heights, &mut decision);
        let moves: Vec<_> = decision
            .actions
            .iter()
            .map(|a| (a.pair, a.cable, a.moved))
            .collect();
        assert_eq!(moves, vec![((0, 1), 0, true), ((0, 2), 2, true)]);
        assert_eq!((heights[0], heights[2]), (7.6, 7.65));
    }

    #[test]
    fn holds_at_the_mechanical_limit_and_reports() {
        let robot = thesis_with_cable_1_capped_at_home();
        let mut heights = robot.home_heights();
        let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let d = decide_at(&robot, ThesisRuleConfig::new(0.132), &pose, &mut heights);
        assert_eq!(d.actions[0].pair, (0, 1));
        assert!(!d.actions[0].moved);
        assert_eq!(heights[0], 7.5);
        assert_eq!(d.platform_offset, Vector3::zeros());
    }

    #[test]
    fn repulsive_offset_increases_the_blocked_pair_distance() {
        let robot = thesis_with_cable_1_capped_at_home();
        let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let mut config = ThesisRuleConfig::new(0.132);
        config.on_limit = OnLimit::Repulsive {
            gain: 50.0,
            max_offset_m: 0.05,
        };
        let mut heights = robot.home_heights();
        let d = decide_at(&robot, config, &pose, &mut heights);
        let offset = d.platform_offset;
        assert!(offset.norm() > 0.0 && offset.norm() <= 0.05 + 1e-15);
        let distance_of_pair_1_2 = |p: &Pose| {
            let g = CableGeometry::compute(&robot, p, &heights);
            crate::distance::segment_segment(&g.segment(0), &g.segment(1)).distance
        };
        let moved = Pose::from_position(pose.position + offset);
        assert!(distance_of_pair_1_2(&moved) > distance_of_pair_1_2(&pose));
    }

    #[test]
    fn a_held_carriage_reports_every_blocked_pair() {
        // Cable 1 cannot rise; with a threshold above every distance it blocks several pairs.
        let robot = thesis_with_cable_1_capped_at_home();
        let mut heights = robot.home_heights();
        let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        // A threshold above every pair's distance: each pair involving cable 1 is blocked.
        let d = decide_at(&robot, ThesisRuleConfig::new(10.0), &pose, &mut heights);
        let held: Vec<_> = d
            .actions
            .iter()
            .filter(|a| !a.moved)
            .map(|a| a.pair)
            .collect();
        assert!(held.len() > 1, "{held:?}");
        assert!(held.iter().all(|p| p.0 == 0 || p.1 == 0));
        // Moving carriages still move once.
        for cable in 1..8 {
            assert!(
                d.actions
                    .iter()
                    .filter(|a| a.moved && a.cable == cable)
                    .count()
                    <= 1
            );
        }
    }

    #[test]
    fn huge_repulsive_gain_gives_a_finite_capped_offset() {
        let robot = thesis_with_cable_1_capped_at_home();
        let mut config = ThesisRuleConfig::new(1e300);
        config.on_limit = OnLimit::Repulsive {
            gain: 1e308,
            max_offset_m: 0.05,
        };
        let mut heights = robot.home_heights();
        let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let d = decide_at(&robot, config, &pose, &mut heights);
        assert!(d.platform_offset.iter().all(|v| v.is_finite()));
        assert!((d.platform_offset.norm() - 0.05).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_parameter() {
        let mut c = ThesisRuleConfig::new(0.0);
        assert_eq!(c.validate().unwrap_err().field, "threshold");
        c.threshold_m = 0.1;
        c.step_m = f64::NAN;
        assert_eq!(c.validate().unwrap_err().field, "dq");
        c.step_m = 0.1;
        c.on_limit = OnLimit::Repulsive {
            gain: 1.0,
            max_offset_m: -1.0,
        };
        assert_eq!(c.validate().unwrap_err().field, "repulsive_max_offset");
    }

    #[test]
    fn decisions_follow_the_period() {
        let robot = thesis();
        let mut config = ThesisRuleConfig::new(0.132);
        config.decision_period_s = 0.2;
        let mut rule = ThesisRule::new(&robot, config);
        let mut heights = robot.home_heights();
        let mut decision = Decision::default();
        let due: Vec<bool> = (0..5)
            .map(|k| {
                let t = 0.1 * k as f64;
                let due = rule.is_due(t);
                if due {
                    rule.decide(&robot, t, &[], &mut heights, &mut decision);
                }
                due
            })
            .collect();
        assert_eq!(due, vec![true, false, true, false, true]);
    }
}
