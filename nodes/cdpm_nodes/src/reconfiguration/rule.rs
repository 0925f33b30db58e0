//! The reconfiguration rule with its state, no DDS: from the commanded pose, the measured
//! carriages and the pairs the collision monitor measured, the carriage set-points, the rule's
//! actions, and whether the trajectory should pause.

use cdpm_core::distance::PairDistance;
use cdpm_core::predictive::Lookahead;
use cdpm_core::reconfig::{Action, Decision};
use cdpm_core::simulate::{Policy, Rule, TickInput};
use cdpm_core::{Pose, Robot};

use super::MotionAhead;

/// What the rule says at one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome<'a> {
    /// Carriage set-points, m.
    pub setpoints: &'a [f64],
    /// Moves and held carriages of this tick (empty when no decision was due).
    pub actions: &'a [Action],
    /// The carriage furthest from its previous set-point, and how far (m), when past the
    /// tolerance: the trajectory should pause.
    pub lagging: Option<(usize, f64)>,
    /// The carriages were just placed for the start: the trajectory should pause.
    pub positioning: bool,
}

/// The rule with its state.
#[derive(Debug)]
pub struct Reconfigurator {
    policy: Policy,
    /// Made on the first tick, from the carriages where they are then.
    rule: Option<Rule>,
    setpoints: Option<Vec<f64>>,
    decision: Decision,
    actions: Vec<Action>,
    hold_tolerance_m: f64,
    motion: MotionAhead,
    lookahead_step_s: f64,
    ahead: Vec<Pose>,
    last_t: Option<f64>,
}

impl Reconfigurator {
    /// The rule of `policy` (validated by the caller), looking ahead along `motion` in steps
    /// of `lookahead_step_s`; made for a robot on its first tick.
    pub fn new(
        policy: &Policy,
        hold_tolerance_m: f64,
        motion: MotionAhead,
        lookahead_step_s: f64,
    ) -> Self {
        Self {
            policy: *policy,
            rule: None,
            setpoints: None,
            decision: Decision::default(),
            actions: Vec::new(),
            hold_tolerance_m,
            motion,
            lookahead_step_s,
            ahead: Vec::new(),
            last_t: None,
        }
    }

    /// Tick at time `t` (s): the commanded `pose`, the `measured` carriage heights and the cable
    /// `pairs` the collision monitor measured there.
    pub fn tick(
        &mut self,
        robot: &Robot,
        t: f64,
        pose: &Pose,
        measured: &[f64],
        pairs: &[PairDistance],
    ) -> Outcome<'_> {
        let lagging = self.setpoints.as_ref().and_then(|previous| {
            previous
                .iter()
                .zip(measured)
                .map(|(set, now)| (set - now).abs())
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .filter(|(_, gap)| *gap > self.hold_tolerance_m)
        });
        let spacing_s = self.lookahead_step_s;
        let policy = &self.policy;
        let rule = self
            .rule
            .get_or_insert_with(|| Rule::new(robot, policy, measured));
        let count = rule.poses_ahead(spacing_s);
        self.motion.fill(t, pose, count, spacing_s, &mut self.ahead);
        let dt = self
            .last_t
            .map(|last| t - last)
            .filter(|dt| *dt > 0.0)
            .unwrap_or(spacing_s);
        self.last_t = Some(t);
        self.actions.clear();
        let first = self.setpoints.is_none();
        let setpoints = self.setpoints.get_or_insert_with(|| measured.to_vec());
        if first {
            rule.start(robot, &self.ahead, setpoints, &mut self.decision);
            self.actions.extend_from_slice(&self.decision.actions);
        }
        let positioning = first && setpoints.as_slice() != measured;
        let input = TickInput {
            t,
            dt,
            pairs,
            ahead: Lookahead {
                poses: &self.ahead,
                spacing_s,
            },
        };
        self.decision.actions.clear();
        if rule.tick(robot, &input, setpoints, &mut self.decision) {
            self.actions.extend_from_slice(&self.decision.actions);
        }
        Outcome {
            setpoints,
            actions: &self.actions,
            lagging,
            positioning,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::thesis;
    use cdpm_core::distance::CablePairs;
    use cdpm_core::reconfig::ThesisRuleConfig;

    #[test]
    fn a_lagging_carriage_asks_for_a_pause() {
        let robot = thesis();
        let mut node = Reconfigurator::new(
            &Policy::Thesis(ThesisRuleConfig::new(0.132)),
            0.01,
            MotionAhead::Velocity(None),
            0.1,
        );
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let home = robot.home_heights();
        let mut monitor = CablePairs::new(&robot);
        let pairs = monitor.at(&robot, &pose, &home).to_vec();
        let commanded = node
            .tick(&robot, 0.0, &pose, &home, &pairs)
            .setpoints
            .to_vec();
        // The next measurement: every carriage at its set-point but cable_3's, 4 cm short.
        let mut lagging = commanded.clone();
        lagging[2] -= 0.04;
        let pairs = monitor.at(&robot, &pose, &lagging).to_vec();
        let outcome = node.tick(&robot, 0.1, &pose, &lagging, &pairs);
        let (cable, gap) = outcome.lagging.unwrap();
        assert_eq!(cable, 2);
        assert!((gap - 0.04).abs() < 1e-12);
    }
}
