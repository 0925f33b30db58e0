//! Offline simulation: run a commanded trajectory under a reconfiguration rule, tick by tick,
//! as the graph does in lockstep.
//!
//! The trajectory is played as the trajectory node plays it: tick k at sample k's time while
//! nothing holds it, slowed to a stop and set off again within `max_speed_change_per_s` when
//! the rule asks the platform to wait (the ask of tick k holds tick k + 1). In one tick: the
//! platform arrives at the commanded pose with the carriages where they are; every pair is
//! measured (that is the clearance the robot has); the rule sets the carriages' set-points (the
//! thesis rule when a decision is due, the predictive one every tick within the carriages'
//! speed and acceleration) and the thesis rule may offset the platform; the carriages follow
//! their set-points for one tick as the plant's `rail_model` makes them (ideal ones are there);
//! the resulting configuration gets its minimum-norm tensions (fast method) and margin. The
//! predictive rule chooses targets for the start before the first tick, and the platform waits
//! at its start until the carriages are there in time.

mod clearance;
mod run;

pub use clearance::{ClearanceSummary, ClearanceTally};
pub use run::{SimOptions, Simulation, simulate, simulate_with};

use nalgebra::Vector3;
use serde::Serialize;

use crate::choice::Choice;
use crate::distance::PairDistance;
use crate::human::{HumanAvoidance, HumanPair, HumanStep, too_close};
use crate::predictive::{Carriages, Lookahead, PredictiveConfig, PredictiveRule};
use crate::reconfig::{ConfigError, Decision, ThesisRule, ThesisRuleConfig};
use crate::{Pose, Robot};

/// Summary of a run. Field names are part of the CLI's contract; cables are numbered from 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Number of ticks (trajectory samples).
    pub ticks: usize,
    /// Mean time between ticks (s).
    pub dt: f64,
    /// Reconfiguration policy.
    pub policy: &'static str,
    /// Trigger threshold (m).
    pub threshold_m: f64,
    /// Carriage heights.
    pub rails: RailsSummary,
    /// One entry per carriage move.
    pub events: Vec<Event>,
    /// One entry per pair whose chosen carriage could not move.
    pub at_limit: Vec<Event>,
    /// How long the platform was held: waiting for the carriages or for a person (s).
    pub hold_s: f64,
    /// Cable–cable clearance.
    pub clearance: ClearanceSummary,
    /// Wrench feasibility.
    pub tension: TensionSummary,
    /// Trajectory fidelity.
    pub trajectory: TrajectorySummary,
    /// Ticks the plant refused to carry out, by the kind of refusal
    /// ([`crate::plant::Refusal::KINDS`]); none offline, where no plant refuses.
    pub refused_ticks: std::collections::BTreeMap<&'static str, u64>,
    /// The workspace before and after (thesis recommendation 6); `None` until
    /// [`Summary::map_workspace`] maps it.
    pub workspace: Option<WorkspaceSummary>,
}

/// The constant-orientation (level) wrench-feasible workspace at the start's and the end's
/// carriages, on the robot's workspace box at [`crate::workspace::SUMMARY_STEP_M`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorkspaceSummary {
    /// Grid spacing (m).
    pub step_m: f64,
    /// Volume at `rails.initial_z` (m³).
    pub initial_volume_m3: f64,
    /// Volume at `rails.final_z` (m³).
    pub final_volume_m3: f64,
}

impl Summary {
    /// Fills in [`Summary::workspace`]: two maps, a fraction of a second each for the thesis
    /// robot on this machine's cores; or says why the box cannot be mapped at that step.
    pub fn map_workspace(&mut self, robot: &Robot) -> Result<(), crate::workspace::GridError> {
        let step_m = crate::workspace::SUMMARY_STEP_M;
        let grid = crate::workspace::Grid::new(robot.workspace_box, step_m)?;
        let volume = |heights: &[f64]| {
            let level = nalgebra::UnitQuaternion::identity();
            crate::workspace::map_workspace(robot, heights, level, &grid, false, &|_| {}).volume_m3
        };
        self.workspace = Some(WorkspaceSummary {
            step_m,
            initial_volume_m3: volume(&self.rails.initial_z),
            final_volume_m3: volume(&self.rails.final_z),
        });
        Ok(())
    }
}

/// No tick refused, of any kind.
pub fn no_refused_ticks() -> std::collections::BTreeMap<&'static str, u64> {
    crate::plant::Refusal::KINDS
        .iter()
        .map(|kind| (*kind, 0))
        .collect()
}

/// Carriage heights over the run (m), in cable order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RailsSummary {
    /// Heights at the start.
    pub initial_z: Vec<f64>,
    /// Heights at the end.
    pub final_z: Vec<f64>,
    /// Sum of |Δz| per carriage.
    pub travel_m: Vec<f64>,
}

/// A carriage move (or, in `at_limit`, a carriage that could not move).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// Tick time (s).
    pub t: f64,
    /// What triggered it: `cable_cable` or `cable_human`.
    pub kind: &'static str,
    /// What came too close.
    #[serde(flatten)]
    pub trigger: Trigger,
    /// Measured distance that triggered it (m).
    pub distance: f64,
    /// The carriage chosen (1-based).
    pub moved: usize,
    /// Its height after the decision (m).
    pub z: f64,
}

impl Event {
    /// The cable pair (1-based), if two cables came too close.
    pub fn pair(&self) -> Option<[usize; 2]> {
        match self.trigger {
            Trigger::Pair { pair } => Some(pair),
            Trigger::Human { .. } => None,
        }
    }
}

/// What came too close in an [`Event`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Trigger {
    /// Two cables, 1-based.
    Pair {
        /// The pair.
        pair: [usize; 2],
    },
    /// A cable and a person's limb.
    Human {
        /// The cable, 1-based.
        cable: usize,
        /// The person's id.
        person: String,
        /// The limb.
        limb: String,
    },
}

/// How far each carriage travelled and how often it turned back.
#[derive(Debug, Clone, PartialEq)]
pub struct CarriageTravel {
    /// Sum of |Δz| per carriage (m).
    pub travel_m: Vec<f64>,
    /// Direction changes per carriage.
    pub reversals: Vec<usize>,
    /// Per carriage, the sign of its first and of its last move (0 before any).
    first_direction: Vec<f64>,
    last_direction: Vec<f64>,
}

impl CarriageTravel {
    /// No move yet, for `n` carriages.
    pub fn new(n: usize) -> Self {
        Self {
            travel_m: vec![0.0; n],
            reversals: vec![0; n],
            first_direction: vec![0.0; n],
            last_direction: vec![0.0; n],
        }
    }

    /// The carriages went from `before` to `after`.
    pub fn step(&mut self, before: &[f64], after: &[f64]) {
        for (c, (was, now)) in before.iter().zip(after).enumerate() {
            let change = now - was;
            // Below the nanometre grid of set-points nothing moved.
            if change.abs() < 1e-9 {
                continue;
            }
            self.travel_m[c] += change.abs();
            let direction = change.signum();
            if self.last_direction[c] == -direction {
                self.reversals[c] += 1;
            }
            if self.first_direction[c] == 0.0 {
                self.first_direction[c] = direction;
            }
            self.last_direction[c] = direction;
        }
    }

    /// The travel per carriage on the nanometre grid, as summaries report it.
    pub fn rounded_travel_m(&self) -> Vec<f64> {
        self.travel_m
            .iter()
            .copied()
            .map(crate::round_to_nano)
            .collect()
    }

    /// These moves, then `later`'s.
    pub fn then(&self, later: &Self) -> Self {
        let mut joined = later.clone();
        for c in 0..self.travel_m.len() {
            joined.travel_m[c] += self.travel_m[c];
            joined.reversals[c] += self.reversals[c];
            let (last, next) = (self.last_direction[c], later.first_direction[c]);
            if last != 0.0 && next == -last {
                joined.reversals[c] += 1;
            }
            if self.first_direction[c] != 0.0 {
                joined.first_direction[c] = self.first_direction[c];
            }
            if later.last_direction[c] == 0.0 {
                joined.last_direction[c] = last;
            }
        }
        joined
    }
}

/// The reconfiguration rule of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Policy {
    /// The thesis' rule (Fig. 15).
    Thesis(ThesisRuleConfig),
    /// The predictive rule ([`crate::predictive`]).
    Predictive(PredictiveConfig),
}

/// Which [`Policy`], without its config: what a config or the CLI chooses by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PolicyKind {
    /// [`Policy::Thesis`].
    Thesis,
    /// [`Policy::Predictive`].
    Predictive,
}

impl Choice for PolicyKind {
    const ALL: &'static [Self] = &[Self::Thesis, Self::Predictive];

    fn name(self) -> &'static str {
        match self {
            Self::Thesis => "thesis",
            Self::Predictive => "predictive",
        }
    }
}

impl Policy {
    /// Which rule it is.
    pub fn kind(&self) -> PolicyKind {
        match self {
            Self::Thesis(_) => PolicyKind::Thesis,
            Self::Predictive(_) => PolicyKind::Predictive,
        }
    }

    /// Its name in summaries and parameters: `thesis` or `predictive`.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// Pairs closer than this are below the threshold (m).
    pub fn threshold_m(&self) -> f64 {
        match self {
            Self::Thesis(config) => config.threshold_m,
            Self::Predictive(config) => config.threshold_m,
        }
    }

    /// Refuses a parameter that makes no sense, naming it.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self {
            Self::Thesis(config) => config.validate(),
            Self::Predictive(config) => config.validate(),
        }
    }
}

/// Minimum-norm tension allocation (fast method) after each tick's moves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TensionSummary {
    /// Ticks where tensions within limits balance the wrench.
    pub feasible_ticks: usize,
    /// Ticks where no such tensions exist.
    pub infeasible_ticks: usize,
    /// Smallest allocated tension over all cables and ticks (N).
    pub min_n: f64,
    /// Largest allocated tension over all cables and ticks (N).
    pub max_n: f64,
    /// Largest change of one cable's tension between consecutive ticks (N).
    pub max_step_n: f64,
    /// Smallest margin over the run (N); negative: infeasible by that much. `null` if some tick
    /// admits no equilibrium at all.
    #[serde(serialize_with = "finite_or_null")]
    pub min_margin_n: f64,
}

impl TensionSummary {
    /// Before any tick.
    pub fn empty() -> Self {
        Self {
            feasible_ticks: 0,
            infeasible_ticks: 0,
            min_n: f64::INFINITY,
            max_n: f64::NEG_INFINITY,
            max_step_n: 0.0,
            min_margin_n: f64::INFINITY,
        }
    }
}

fn finite_or_null<S: serde::Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if value.is_finite() {
        serializer.serialize_f64(*value)
    } else {
        serializer.serialize_none()
    }
}

/// How far the platform left the commanded trajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrajectorySummary {
    /// Largest distance between commanded and actual platform position at one tick (m).
    pub max_deviation_m: f64,
}

/// The state after one tick, for plots and logs.
#[derive(Debug, Clone, PartialEq)]
pub struct TickRecord {
    /// Tick time (s).
    pub t: f64,
    /// Carriage heights after the tick's decision (m).
    pub heights: Vec<f64>,
    /// Cable lengths in the tick's final configuration (m).
    pub lengths: Vec<f64>,
    /// Closest pair (1-based) and its distance (m), measured before the decision.
    pub closest_pair: ([usize; 2], f64),
    /// The closest cable to a person's limb (1-based) and its distance (m), measured before
    /// the decision; `None` with nobody there.
    pub closest_limb: Option<(usize, f64)>,
    /// Where the platform was.
    pub pose: Pose,
    /// Allocated tensions after the decision (N).
    pub tensions: Vec<f64>,
    /// Tension margin after the decision (N).
    pub margin_n: f64,
    /// Wrench-feasible after the decision.
    pub feasible: bool,
    /// Distance of the platform from its commanded position (m).
    pub deviation_m: f64,
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The summary.
    pub summary: Summary,
    /// One record per tick.
    pub ticks: Vec<TickRecord>,
}

fn event(t: f64, action: &crate::reconfig::Action) -> Event {
    Event {
        t,
        kind: "cable_cable",
        trigger: Trigger::Pair {
            pair: [action.pair.0 + 1, action.pair.1 + 1],
        },
        distance: action.distance,
        moved: action.cable + 1,
        z: action.z,
    }
}

fn human_event(t: f64, action: &crate::human::HumanAction, person: &str, limb: &str) -> Event {
    Event {
        t,
        kind: "cable_human",
        trigger: Trigger::Human {
            cable: action.cable + 1,
            person: person.to_owned(),
            limb: limb.to_owned(),
        },
        distance: action.distance,
        moved: action.cable + 1,
        z: action.z,
    }
}

fn closest(pairs: &[PairDistance]) -> ([usize; 2], f64) {
    pairs
        .iter()
        .min_by(|a, b| a.closest.distance.total_cmp(&b.closest.distance))
        .map_or(([0, 0], f64::INFINITY), |p| {
            ([p.i + 1, p.j + 1], p.closest.distance)
        })
}

/// How far above the human threshold the predictive policy already moves a carriage away from
/// a limb, and aims for (m): an arm coming closer slowly is kept off the threshold, and the
/// carriage is the avoidance's, not the cable pairs', until the limb is twice this past it.
const PREDICTIVE_HUMAN_BAND_M: f64 = 0.1;

/// A reconfiguration rule with its state, as its policy makes it, and the avoidance of people
/// that goes with it.
#[derive(Debug)]
pub struct Rule {
    cables: CableRule,
    human: HumanAvoidance,
    /// The carriages' set-points at the start of the tick.
    before: Vec<f64>,
    /// The predictive rule's targets, as the avoidance of people moves them.
    targets: Vec<f64>,
}

/// The rule for cable pairs.
#[derive(Debug)]
enum CableRule {
    Thesis(ThesisRule),
    Predictive(Box<PredictiveRule>),
}

/// What a rule sees at one tick.
#[derive(Debug, Clone, Copy)]
pub struct TickInput<'a> {
    /// Tick time (s).
    pub t: f64,
    /// Tick period (s).
    pub dt: f64,
    /// Every cable pair at the commanded pose with the carriages where they are.
    pub pairs: &'a [PairDistance],
    /// The commanded motion from this tick on (only the predictive rule looks at it).
    pub ahead: Lookahead<'a>,
    /// Where the carriages are and how fast they move (`None`: at their set-points).
    pub carriages: Option<Carriages<'a>>,
    /// Every cable against every limb of the people beside the robot, measured as `pairs`;
    /// `None` when the people are not known (the platform holds for that).
    pub humans: Option<&'a [HumanPair]>,
}

impl Rule {
    /// The rule of `policy` (validated) on `robot`, carriages at `heights`, keeping cables
    /// `human_threshold_m` from people's limbs: by the thesis' step Δq, or the predictive
    /// rule's chosen move.
    pub fn new(robot: &Robot, policy: &Policy, human_threshold_m: f64, heights: &[f64]) -> Self {
        let (cables, step) = match policy {
            Policy::Thesis(config) => (
                CableRule::Thesis(ThesisRule::new(robot, *config)),
                HumanStep::By(config.step_m),
            ),
            Policy::Predictive(config) => (
                CableRule::Predictive(Box::new(PredictiveRule::new(robot, *config, heights))),
                HumanStep::Clearing(PREDICTIVE_HUMAN_BAND_M),
            ),
        };
        Self {
            cables,
            human: HumanAvoidance::new(robot, human_threshold_m, step),
            before: heights.to_vec(),
            targets: heights.to_vec(),
        }
    }

    /// How many poses ahead, `spacing_s` apart, the rule wants (just this tick's for the
    /// thesis rule).
    pub fn poses_ahead(&self, spacing_s: f64) -> usize {
        match &self.cables {
            CableRule::Thesis(_) => 1,
            CableRule::Predictive(rule) => rule.poses_ahead(spacing_s),
        }
    }

    /// Before the first tick: the predictive rule chooses where the carriages, standing at
    /// `heights`, go for the motion `ahead` (the platform waits for them); the thesis rule does
    /// nothing.
    pub fn start(
        &mut self,
        robot: &Robot,
        ahead: &[Pose],
        heights: &[f64],
        decision: &mut Decision,
    ) {
        match &mut self.cables {
            CableRule::Predictive(rule) => rule.preposition(robot, ahead, heights, decision),
            CableRule::Thesis(_) => {
                decision.actions.clear();
                decision.platform_offset = Vector3::zeros();
            }
        }
    }

    /// One tick, moving the carriage `setpoints` in place; whether the cable rule decided
    /// (the thesis rule only when a decision is due). People are looked after every tick: the
    /// decision's `human_actions` and `human_hold` are this tick's.
    pub fn tick(
        &mut self,
        robot: &Robot,
        input: &TickInput<'_>,
        setpoints: &mut [f64],
        decision: &mut Decision,
    ) -> bool {
        match &mut self.cables {
            CableRule::Thesis(rule) => {
                let due = rule.is_due(input.t);
                if due {
                    rule.decide(robot, input.t, input.pairs, setpoints, decision);
                }
                // The thesis steps from where the cable rule left the set-points.
                self.before.copy_from_slice(setpoints);
                let actions = &mut decision.human_actions;
                let humans = input.humans.unwrap_or_default();
                decision.human_hold =
                    self.human
                        .decide(robot, humans, &self.before, setpoints, actions);
                due
            }
            CableRule::Predictive(rule) => {
                // People first: the carriages that move for a limb get their targets from the
                // avoidance and are pinned there, and the rule's step then takes every carriage
                // toward its target within speed, acceleration and wrench feasibility. While
                // the people are not known, the pins stay as they were: only fresh data showing
                // a cable clear releases its carriage.
                decision.human_actions.clear();
                decision.human_hold = None;
                if let Some(humans) = input.humans {
                    self.before.copy_from_slice(setpoints);
                    let now = input.carriages.map_or(&self.before[..], |c| c.heights);
                    self.targets.copy_from_slice(rule.targets());
                    let actions = &mut decision.human_actions;
                    decision.human_hold =
                        self.human
                            .decide(robot, humans, now, &mut self.targets, actions);
                    let near = self.human.threshold_m() + 2.0 * self.human.band_m();
                    for cable in 0..robot.cable_count() {
                        let pinned = humans
                            .iter()
                            .any(|p| p.cable == cable && too_close(p.closest.distance, near));
                        rule.pin(cable, pinned);
                    }
                    for action in decision.human_actions.iter().filter(|a| a.moved) {
                        rule.set_target(action.cable, action.z);
                    }
                }
                let ahead = &input.ahead;
                rule.decide(robot, input.dt, ahead, input.carriages, setpoints, decision);
                true
            }
        }
    }
}
