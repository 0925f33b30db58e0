//! The reconfiguration rule with its state, no DDS: from the commanded pose, the measured
//! carriages and the pairs the collision monitor measured, the carriage set-points, the rule's
//! actions, and whether the trajectory should pause.

use cdpm_core::carriages::{RailModel, RailModelKind};
use cdpm_core::distance::PairDistance;
use cdpm_core::human::{HumanAction, HumanHold, HumanPair};
use cdpm_core::predictive::{Carriages, Lookahead};
use cdpm_core::reconfig::{Action, Decision, Wait};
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
    /// The carriage furthest from where the drives' model put it by now, and how far (m), when
    /// past the tolerance: a drive does not follow, and the trajectory should pause.
    pub lagging: Option<(usize, f64)>,
    /// The carriages would be late for a pair ahead: the trajectory should pause.
    pub wait: Option<Wait>,
    /// Carriages moved (or held at a limit) away from a person's limb this tick.
    pub human_actions: &'a [HumanAction],
    /// A cable is too close to a limb: the trajectory should pause.
    pub human_hold: Option<HumanHold>,
}

/// The rule with its state.
#[derive(Debug)]
pub struct Reconfigurator {
    policy: Policy,
    /// Made on the first tick, from the carriages where they are then.
    rule: Option<Rule>,
    rails: RailModelKind,
    setpoints: Option<Vec<f64>>,
    /// The carriages at the last tick (heights, rates) and the set-points they were sent: the
    /// drives' model, over the time to this tick, says where they should be now.
    last_carriages: Option<(Vec<f64>, Vec<f64>)>,
    decision: Decision,
    actions: Vec<Action>,
    hold_tolerance_m: f64,
    motion: MotionAhead,
    lookahead_step_s: f64,
    ahead: Vec<Pose>,
    last_t: Option<f64>,
    human_threshold_m: f64,
}

impl Reconfigurator {
    /// The rule of `policy` (validated by the caller) for carriages following `rails`, looking
    /// ahead along `motion` in steps of `lookahead_step_s`; made for a robot on its first tick.
    pub fn new(
        policy: &Policy,
        rails: RailModelKind,
        hold_tolerance_m: f64,
        motion: MotionAhead,
        lookahead_step_s: f64,
        human_threshold_m: f64,
    ) -> Self {
        Self {
            human_threshold_m,
            policy: *policy,
            rule: None,
            rails,
            setpoints: None,
            last_carriages: None,
            decision: Decision::default(),
            actions: Vec::new(),
            hold_tolerance_m,
            motion,
            lookahead_step_s,
            ahead: Vec::new(),
            last_t: None,
        }
    }

    /// Cables closer than this to a limb move away, the platform holding (m).
    pub fn human_threshold_m(&self) -> f64 {
        self.human_threshold_m
    }

    /// The carriage furthest from where the drives' model takes them in `dt` from the last
    /// tick, toward the set-points sent then, and how far, when past the tolerance. The model
    /// runs over the time that really passed: a late tick's carriages have moved further.
    fn lagging(&self, robot: &Robot, measured: &[f64], dt: f64) -> Option<(usize, f64)> {
        let (heights, rates) = self.last_carriages.as_ref()?;
        let setpoints = self.setpoints.as_ref()?;
        let (mut expected, mut rates) = (heights.clone(), rates.clone());
        RailModel::of(self.rails, robot).advance(robot, &mut expected, &mut rates, setpoints, dt);
        expected
            .iter()
            .zip(measured)
            .map(|(there, now)| (there - now).abs())
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|(_, gap)| *gap > self.hold_tolerance_m)
    }

    /// Tick at time `t` (s): the commanded `pose`, the `measured` carriages, and the cable
    /// `pairs` and cable–limb pairs `humans` the collision monitor measured there (`None`: the
    /// people are not known).
    pub fn tick(
        &mut self,
        robot: &Robot,
        t: f64,
        pose: &Pose,
        measured: Carriages<'_>,
        (pairs, humans): (&[PairDistance], Option<&[HumanPair]>),
    ) -> Outcome<'_> {
        let dt = self
            .last_t
            .map(|last| t - last)
            .filter(|dt| *dt > 0.0)
            .unwrap_or(self.lookahead_step_s);
        let lagging = self.lagging(robot, measured.heights, dt);
        let spacing_s = self.lookahead_step_s;
        let (policy, human_threshold) = (&self.policy, self.human_threshold_m);
        let rule = self
            .rule
            .get_or_insert_with(|| Rule::new(robot, policy, human_threshold, measured.heights));
        let count = rule.poses_ahead(spacing_s);
        self.motion.fill(t, pose, count, spacing_s, &mut self.ahead);
        self.last_t = Some(t);
        self.actions.clear();
        let first = self.setpoints.is_none();
        let setpoints = self
            .setpoints
            .get_or_insert_with(|| measured.heights.to_vec());
        if first {
            rule.start(robot, &self.ahead, measured.heights, &mut self.decision);
            self.actions.extend_from_slice(&self.decision.actions);
        }
        let input = TickInput {
            t,
            dt,
            pairs,
            ahead: Lookahead {
                poses: &self.ahead,
                spacing_s,
            },
            carriages: Some(measured),
            humans,
        };
        self.decision.actions.clear();
        self.decision.wait = None;
        if rule.tick(robot, &input, setpoints, &mut self.decision) {
            self.actions.extend_from_slice(&self.decision.actions);
        }
        let (heights, rates) = self.last_carriages.get_or_insert_with(Default::default);
        heights.clear();
        heights.extend_from_slice(measured.heights);
        rates.clear();
        rates.extend_from_slice(measured.rates);
        Outcome {
            setpoints,
            actions: &self.actions,
            lagging,
            wait: self.decision.wait,
            human_actions: &self.decision.human_actions,
            human_hold: self.decision.human_hold,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::thesis;
    use cdpm_core::distance::CablePairs;
    use cdpm_core::predictive::PredictiveConfig;

    /// Whether tick 1, `dt` s after tick 0, asks for a pause with cable_1's carriage `short`
    /// of where the drives of `rails` take it in that time: tick 0, the circular run's start,
    /// which is too close, sets the carriages moving (the predictive rule).
    fn pauses_with(rails: RailModelKind, dt: f64, short: f64) -> Option<(usize, f64)> {
        let robot = thesis();
        let policy = Policy::Predictive(PredictiveConfig {
            rails,
            ..PredictiveConfig::new(0.132)
        });
        let motion = MotionAhead::Velocity(None);
        let mut node = Reconfigurator::new(&policy, rails, 0.01, motion, 0.1, 0.35);
        let pose = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let home = robot.home_heights();
        let still = vec![0.0; 8];
        let mut monitor = CablePairs::new(&robot);
        let pairs = monitor.at(&robot, &pose, &home).to_vec();
        let at_home = Carriages {
            heights: &home,
            rates: &still,
        };
        let setpoints = node
            .tick(&robot, 0.0, &pose, at_home, (&pairs, Some(&[])))
            .setpoints
            .to_vec();
        assert!(setpoints[0] > home[0], "cable_1's carriage sets off up");
        // Where the drives take the carriages in the tick, as the plant's model does.
        let (mut heights, mut rates) = (home.clone(), still.clone());
        RailModel::of(rails, &robot).advance(&robot, &mut heights, &mut rates, &setpoints, dt);
        heights[0] -= short;
        let pairs = monitor.at(&robot, &pose, &heights).to_vec();
        let measured = Carriages {
            heights: &heights,
            rates: &rates,
        };
        node.tick(&robot, dt, &pose, measured, (&pairs, Some(&[])))
            .lagging
    }

    /// A carriage trailing its set-point as its drive does is not lagging, on time or a tick
    /// late (it has moved further); one 4 cm short of that is, with ideal and with
    /// second-order drives (which trail by far more than 4 cm).
    #[test]
    fn a_lagging_carriage_asks_for_a_pause() {
        for rails in [RailModelKind::Ideal, RailModelKind::SecondOrder] {
            for dt in [0.1, 0.2] {
                assert_eq!(pauses_with(rails, dt, 0.0), None, "{rails:?}, {dt} s");
                let (cable, gap) = pauses_with(rails, dt, 0.04).unwrap();
                assert_eq!(cable, 0);
                assert!((gap - 0.04).abs() < 1e-12, "{rails:?}: {gap}");
            }
        }
    }
}
