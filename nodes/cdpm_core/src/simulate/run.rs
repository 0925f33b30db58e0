//! Running a simulation: the trajectory played tick by tick, as [`super`] describes.

use nalgebra::Vector3;

use super::{
    ClearanceTally, Event, Policy, RailsSummary, Rule, Run, Summary, TensionSummary, TickInput,
    TickRecord, TrajectorySummary, closest, event, human_event, no_refused_ticks,
};
use crate::carriages::{RailModel, RailModelKind};
use crate::distance::{PairDistance, all_cable_pairs};
use crate::human::{HumanConfig, HumanPair, Person, ScriptedOperator, cable_limb_pairs};
use crate::player::Player;
use crate::predictive::{Carriages, Lookahead};
use crate::reconfig::Decision;
use crate::simulate::CarriageTravel;
use crate::tension::{Method, Objective, TensionAllocator};
use crate::trajectory::Trajectory;
use crate::{CableGeometry, Pose, Robot};

/// How an offline run plays besides its rule: what the graph's nodes would be given.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// How the carriages follow their set-points (the plant's `rail_model`).
    pub rails: RailModelKind,
    /// How fast the trajectory slows to a stop and sets off again when the platform waits
    /// (1/s; the trajectory node's `max_speed_change_per_s`).
    pub max_speed_change_per_s: f64,
    /// Time between the poses the predictive rule checks ahead (s; `None`: the trajectory's
    /// sample spacing; the reconfiguration node's `lookahead_step_s`).
    pub lookahead_step_s: Option<f64>,
    /// The scripted operator beside the robot, if any (`cdpm_human_sim`).
    pub operator: Option<ScriptedOperator>,
    /// How close a cable may come to the operator's limbs, and the tracker's uncertainty (the
    /// collision monitor's `human_threshold_m` and `tracker_uncertainty_m`).
    pub human: HumanConfig,
}

impl Default for SimOptions {
    /// Ideal carriages and the trajectory node's defaults; no operator.
    fn default() -> Self {
        Self {
            rails: RailModelKind::Ideal,
            max_speed_change_per_s: 2.0,
            lookahead_step_s: None,
            operator: None,
            human: HumanConfig {
                threshold_m: 0.35,
                uncertainty_m: 0.05,
            },
        }
    }
}

/// The longest a run may wait for its carriages (s of ticks past the trajectory's length):
/// carriages that never arrive end the run there, rather than never.
const MAX_WAIT_S: f64 = 60.0;

/// Runs `trajectory` on `robot` from carriage heights `initial_heights` (checked by the caller
/// with [`Robot::check_heights`]) under `policy` (validated by the caller), ideal carriages.
pub fn simulate(
    robot: &Robot,
    trajectory: &Trajectory,
    policy: &Policy,
    initial_heights: &[f64],
) -> Run {
    simulate_with(
        robot,
        trajectory,
        policy,
        initial_heights,
        &SimOptions::default(),
    )
}

/// [`simulate`], played as `options` say.
pub fn simulate_with(
    robot: &Robot,
    trajectory: &Trajectory,
    policy: &Policy,
    initial_heights: &[f64],
    options: &SimOptions,
) -> Run {
    let mut simulation = Simulation::new(robot, trajectory, policy, initial_heights, options);
    while simulation.tick().is_some() {}
    simulation.finish()
}

/// The poses the predictive rule checks from `pose` on, where the player stands on its file:
/// `count` of them, `spacing_s` apart along the file (as the reconfiguration node looks along
/// it).
fn poses_ahead(player: &Player, pose: &Pose, count: usize, spacing_s: f64, out: &mut Vec<Pose>) {
    out.clear();
    out.push(*pose);
    let at_s = player.file_time_s();
    out.extend((1..count).map(|k| player.pose_at(crate::nanos(at_s + k as f64 * spacing_s))));
}

/// The tensions over a run.
#[derive(Debug)]
struct Tensions {
    summary: TensionSummary,
    previous: Option<Vec<f64>>,
}

/// An offline run under way, a tick at a time (what [`simulate_with`] runs to its end).
#[derive(Debug)]
pub struct Simulation<'a> {
    robot: &'a Robot,
    samples: &'a [crate::trajectory::Sample],
    policy: Policy,
    rule: Rule,
    rails: RailModel,
    /// The start pose and the player, for a trajectory with samples.
    player: Option<(Pose, Player)>,
    dt: f64,
    spacing_s: f64,
    poses_wanted: usize,
    max_ticks: usize,
    done: bool,
    /// The rule asked the platform to wait at the last tick.
    wait: bool,
    /// Ticks the rule asked the platform to wait or hold for.
    hold_ticks: usize,
    operator: Option<ScriptedOperator>,
    human: HumanConfig,
    people: Vec<Person>,
    human_pairs: Vec<HumanPair>,
    /// When the last tick was (s).
    last_t: Option<f64>,
    initial_heights: Vec<f64>,
    setpoints: Vec<f64>,
    heights: Vec<f64>,
    rates: Vec<f64>,
    ahead: Vec<Pose>,
    geometry: CableGeometry,
    pairs: Vec<PairDistance>,
    decision: Decision,
    offset: Vector3<f64>,
    allocator: TensionAllocator,
    travel: CarriageTravel,
    events: Vec<Event>,
    at_limit: Vec<Event>,
    records: Vec<TickRecord>,
    clearance: ClearanceTally,
    tensions: Tensions,
    max_deviation: f64,
}

impl<'a> Simulation<'a> {
    /// A run of `trajectory` as [`simulate_with`] makes it, before its first tick (the rule
    /// has chosen its targets for the start).
    pub fn new(
        robot: &'a Robot,
        trajectory: &'a Trajectory,
        policy: &Policy,
        initial_heights: &[f64],
        options: &SimOptions,
    ) -> Self {
        let samples = trajectory.samples.as_slice();
        let dt = trajectory.mean_dt();
        let spacing_s = options.lookahead_step_s.unwrap_or(dt);
        let rule = Rule::new(robot, policy, options.human.threshold_m, initial_heights);
        let poses_wanted = rule.poses_ahead(spacing_s);
        let max_ticks = if dt > 0.0 {
            samples.len() + (MAX_WAIT_S / dt).ceil() as usize
        } else {
            samples.len()
        };
        let mut simulation = Self {
            robot,
            samples,
            policy: *policy,
            rule,
            rails: RailModel::of(options.rails, robot),
            // A trajectory has samples (its loader makes sure); without, the run has no tick.
            player: samples.first().map(|first| {
                let player = Player::new(trajectory, options.max_speed_change_per_s);
                (first.pose, player)
            }),
            dt,
            spacing_s,
            poses_wanted,
            max_ticks,
            done: false,
            wait: false,
            hold_ticks: 0,
            operator: options.operator.clone(),
            human: options.human,
            people: Vec::new(),
            human_pairs: Vec::new(),
            last_t: None,
            initial_heights: initial_heights.to_vec(),
            setpoints: initial_heights.to_vec(),
            heights: initial_heights.to_vec(),
            rates: vec![0.0; initial_heights.len()],
            ahead: Vec::new(),
            geometry: CableGeometry::new(robot),
            pairs: Vec::new(),
            decision: Decision::default(),
            offset: Vector3::zeros(),
            allocator: TensionAllocator::new(robot, Objective::MinimumNorm),
            travel: CarriageTravel::new(robot.cable_count()),
            events: Vec::new(),
            at_limit: Vec::new(),
            records: Vec::with_capacity(samples.len()),
            clearance: ClearanceTally::new(policy.threshold_m(), options.human.threshold_m),
            tensions: Tensions {
                summary: TensionSummary::empty(),
                previous: None,
            },
            max_deviation: 0.0,
        };
        if let Some((start, player)) = &simulation.player {
            let (spacing, count) = (simulation.spacing_s, simulation.poses_wanted);
            poses_ahead(player, start, count, spacing, &mut simulation.ahead);
            let (robot, heights) = (simulation.robot, &simulation.heights);
            let decision = &mut simulation.decision;
            simulation
                .rule
                .start(robot, &simulation.ahead, heights, decision);
            simulation.record_decision(samples[0].t);
        }
        simulation
    }

    /// The events of this tick's decision for cable pairs, at `t`.
    fn record_decision(&mut self, t: f64) {
        for action in &self.decision.actions {
            if action.moved {
                self.events.push(event(t, action));
            } else {
                self.at_limit.push(event(t, action));
            }
        }
    }

    /// The events of this tick's moves for people, at `t`.
    fn record_human_actions(&mut self, t: f64) {
        for action in &self.decision.human_actions {
            let person = &self.people[action.person];
            let event = human_event(t, action, &person.id, &person.limbs[action.limb].name);
            if action.moved {
                self.events.push(event);
            } else {
                self.at_limit.push(event);
            }
        }
    }

    /// Sample k's time while the run is no longer than the file, then on at the mean spacing.
    fn tick_t(&self, k: usize) -> f64 {
        match self.samples.get(k) {
            Some(sample) => sample.t,
            None => {
                self.samples[self.samples.len() - 1].t
                    + (k + 1 - self.samples.len()) as f64 * self.dt
            }
        }
    }

    /// Runs the next tick; its record, or `None` once the trajectory is played to its end.
    pub fn tick(&mut self) -> Option<&TickRecord> {
        self.tick_late(0.0)
    }

    /// Runs the next tick started `late_s` after its schedule (at most a period), as a
    /// realtime plant's late tick: the carriages followed the last set-points that much longer,
    /// the trajectory is that much further on, and the tick after comes on schedule.
    pub fn tick_late(&mut self, late_s: f64) -> Option<&TickRecord> {
        let k = self.records.len();
        if self.done || k >= self.max_ticks {
            return None;
        }
        let late_s = late_s.clamp(0.0, self.dt);
        let (t, to_next_s) = (self.tick_t(k) + late_s, self.dt - late_s);
        // The rule steps the set-points over the time since the last tick, as the node does
        // (it cannot know when the next one comes): after a late tick they catch up.
        let since_last_s = self
            .last_t
            .map(|last| t - last)
            .filter(|dt| *dt > 0.0)
            .unwrap_or(self.dt);
        self.last_t = Some(t);
        let robot = self.robot;
        if late_s > 0.0 {
            let (heights, rates) = (&mut self.heights, &mut self.rates);
            self.rails
                .advance(robot, heights, rates, &self.setpoints, late_s);
        }
        let (start, player) = self.player.as_mut()?;
        let pose = player.tick(crate::nanos(t), self.wait);
        self.geometry.update(robot, &pose, &self.heights);
        all_cable_pairs(&self.geometry, &mut self.pairs);
        self.people.clear();
        if let Some(operator) = &self.operator {
            self.people.push(Person {
                id: operator.id.clone(),
                limbs: operator.skeleton_at(t).limbs(self.human.uncertainty_m),
            });
        }
        cable_limb_pairs(&self.geometry, &self.people, &mut self.human_pairs);
        let closest_pair = closest(&self.pairs);
        let stamp_ns = crate::nanos(t);
        self.clearance.commanded(stamp_ns, pose == *start);
        self.clearance.measured(stamp_ns, closest_pair.1);
        let closest_limb =
            crate::human::closest(&self.human_pairs).map(|p| (p.cable + 1, p.closest.distance));
        self.clearance
            .measured_human(closest_limb.map(|(_, distance)| distance));
        let before = self.setpoints.clone();
        poses_ahead(
            player,
            &pose,
            self.poses_wanted,
            self.spacing_s,
            &mut self.ahead,
        );
        self.done = player.finished();
        let input = TickInput {
            t,
            dt: since_last_s,
            pairs: &self.pairs,
            ahead: Lookahead {
                poses: &self.ahead,
                spacing_s: self.spacing_s,
            },
            carriages: Some(Carriages {
                heights: &self.heights,
                rates: &self.rates,
            }),
            humans: Some(&self.human_pairs),
        };
        let decided = self
            .rule
            .tick(robot, &input, &mut self.setpoints, &mut self.decision);
        if decided {
            self.offset = self.decision.platform_offset;
            self.record_decision(t);
        }
        self.record_human_actions(t);
        // The cable rule's wait stands until its next decision; the hold for a person is this
        // tick's.
        self.wait = self.decision.wait.is_some() || self.decision.human_hold.is_some();
        self.hold_ticks += usize::from(self.wait);
        // Travel and reversals are the set-points' (the drives' own overshoot left out), as
        // the graph's summary counts them from `rail_cmd`.
        self.travel.step(&before, &self.setpoints);
        self.rails.advance(
            robot,
            &mut self.heights,
            &mut self.rates,
            &self.setpoints,
            to_next_s,
        );
        let actual = Pose {
            position: pose.position + self.offset,
            orientation: pose.orientation,
        };
        self.geometry.update(robot, &actual, &self.heights);
        let allocation = self.allocator.solve(&self.geometry.structure, Method::Fast);
        let tension = &mut self.tensions;
        tension.summary.feasible_ticks += usize::from(allocation.feasible);
        tension.summary.min_margin_n = tension.summary.min_margin_n.min(allocation.margin);
        if allocation.solved {
            for (i, &t) in allocation.tensions.iter().enumerate() {
                tension.summary.min_n = tension.summary.min_n.min(t);
                tension.summary.max_n = tension.summary.max_n.max(t);
                if let Some(previous) = &tension.previous {
                    let step = (t - previous[i]).abs();
                    tension.summary.max_step_n = tension.summary.max_step_n.max(step);
                }
            }
            tension.previous = Some(allocation.tensions.clone());
        } else {
            // No tensions this tick: the next step is not measured across the gap.
            tension.previous = None;
        }
        // The rule keeps offsets finite; `max` would silently skip a NaN.
        debug_assert!(self.offset.norm().is_finite());
        self.max_deviation = self.max_deviation.max(self.offset.norm());
        self.records.push(TickRecord {
            t,
            heights: self.heights.clone(),
            lengths: self.geometry.lengths.clone(),
            closest_pair,
            closest_limb,
            pose: actual,
            tensions: allocation.tensions.clone(),
            margin_n: allocation.margin,
            feasible: allocation.feasible,
            deviation_m: self.offset.norm(),
        });
        self.records.last()
    }

    /// The run so far, summarised.
    pub fn finish(self) -> Run {
        let ticks = self.records.len();
        let mut tension = self.tensions.summary;
        tension.infeasible_ticks = ticks - tension.feasible_ticks;
        Run {
            summary: Summary {
                ticks,
                dt: self.dt,
                policy: self.policy.name(),
                threshold_m: self.policy.threshold_m(),
                rails: RailsSummary {
                    initial_z: self.initial_heights,
                    final_z: self.setpoints,
                    travel_m: self.travel.rounded_travel_m(),
                },
                events: self.events,
                at_limit: self.at_limit,
                hold_s: crate::round_to_nano(self.hold_ticks as f64 * self.dt),
                clearance: self.clearance.summary(self.travel.reversals),
                tension,
                trajectory: TrajectorySummary {
                    max_deviation_m: self.max_deviation,
                },
                refused_ticks: no_refused_ticks(),
                workspace: None,
            },
            ticks: self.records,
        }
    }
}
