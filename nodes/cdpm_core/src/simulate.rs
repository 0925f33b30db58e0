//! Offline simulation: run a commanded trajectory under the thesis rule, tick by tick.
//!
//! Tick k uses trajectory sample k. In one tick: the platform arrives at the commanded pose with
//! the carriages where they are; every pair is measured (that is the clearance the robot has);
//! if a decision is due the rule moves carriages (ideal rails) and may offset the platform; the
//! resulting configuration gets its minimum-norm tensions (fast method) and margin.

use nalgebra::Vector3;
use serde::Serialize;

use crate::distance::{PairDistance, all_cable_pairs};
use crate::reconfig::{Decision, ThesisRule, ThesisRuleConfig};
use crate::tension::{Method, Objective, TensionAllocator};
use crate::trajectory::Trajectory;
use crate::{CableGeometry, Pose, Robot};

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
    /// One entry per pair whose chosen carriage could not rise.
    pub at_limit: Vec<Event>,
    /// Cable–cable clearance.
    pub clearance: ClearanceSummary,
    /// Wrench feasibility.
    pub tension: TensionSummary,
    /// Trajectory fidelity.
    pub trajectory: TrajectorySummary,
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
    /// What triggered it: `cable_cable`.
    pub kind: &'static str,
    /// The pair, 1-based.
    pub pair: [usize; 2],
    /// Measured distance that triggered it (m).
    pub distance: f64,
    /// The carriage chosen (1-based).
    pub moved: usize,
    /// Its height after the decision (m).
    pub z: f64,
}

/// Clearance statistics, measured each tick at the commanded pose before any move.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClearanceSummary {
    /// Smallest distance between any two cables over the run (m).
    pub cable_cable_min_m: f64,
    /// Ticks where some pair was below the threshold.
    pub ticks_below_threshold: usize,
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
        pair: [action.pair.0 + 1, action.pair.1 + 1],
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

/// Runs `trajectory` on `robot` from carriage heights `initial_heights` (checked by the caller
/// with [`Robot::check_heights`]) under the thesis rule with `config` (validated by the caller).
pub fn simulate(
    robot: &Robot,
    trajectory: &Trajectory,
    config: ThesisRuleConfig,
    initial_heights: &[f64],
) -> Run {
    let mut rule = ThesisRule::new(robot, config);
    let mut heights = initial_heights.to_vec();
    let mut travel = vec![0.0; robot.cable_count()];
    let mut geometry = CableGeometry::new(robot);
    let mut pairs = Vec::new();
    let mut decision = Decision::default();
    let mut offset = Vector3::zeros();
    let mut allocator = TensionAllocator::new(robot, Objective::MinimumNorm);
    let mut previous_tensions: Option<Vec<f64>> = None;
    let (mut min_n, mut max_n, mut max_step_n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64);
    let mut min_margin = f64::INFINITY;

    let mut events = Vec::new();
    let mut at_limit = Vec::new();
    let mut records = Vec::with_capacity(trajectory.samples.len());
    let mut clearance_min = f64::INFINITY;
    let mut ticks_below = 0;
    let mut feasible_ticks = 0;
    let mut max_deviation: f64 = 0.0;

    for sample in &trajectory.samples {
        geometry.update(robot, &sample.pose, &heights);
        all_cable_pairs(&geometry, &mut pairs);
        let closest_pair = closest(&pairs);
        clearance_min = clearance_min.min(closest_pair.1);
        if closest_pair.1 < config.threshold_m {
            ticks_below += 1;
        }
        if rule.is_due(sample.t) {
            let before = heights.clone();
            rule.decide(robot, sample.t, &pairs, &mut heights, &mut decision);
            offset = decision.platform_offset;
            for action in &decision.actions {
                if action.moved {
                    events.push(event(sample.t, action));
                } else {
                    at_limit.push(event(sample.t, action));
                }
            }
            for ((total, now), was) in travel.iter_mut().zip(&heights).zip(&before) {
                *total += (now - was).abs();
            }
        }
        let actual = Pose {
            position: sample.pose.position + offset,
            orientation: sample.pose.orientation,
        };
        geometry.update(robot, &actual, &heights);
        let allocation = allocator.solve(&geometry.structure, Method::Fast);
        let feasible = allocation.feasible;
        feasible_ticks += usize::from(feasible);
        min_margin = min_margin.min(allocation.margin);
        if allocation.solved {
            for (i, &t) in allocation.tensions.iter().enumerate() {
                min_n = min_n.min(t);
                max_n = max_n.max(t);
                if let Some(previous) = &previous_tensions {
                    max_step_n = max_step_n.max((t - previous[i]).abs());
                }
            }
            previous_tensions = Some(allocation.tensions.clone());
        } else {
            // No tensions this tick: the next step is not measured across the gap.
            previous_tensions = None;
        }
        // The rule keeps offsets finite; `max` would silently skip a NaN.
        debug_assert!(offset.norm().is_finite());
        max_deviation = max_deviation.max(offset.norm());
        records.push(TickRecord {
            t: sample.t,
            heights: heights.clone(),
            lengths: geometry.lengths.clone(),
            closest_pair,
            tensions: allocation.tensions.clone(),
            margin_n: allocation.margin,
            feasible,
            deviation_m: offset.norm(),
        });
    }

    let ticks = trajectory.samples.len();
    Run {
        summary: Summary {
            ticks,
            dt: trajectory.mean_dt(),
            policy: "thesis",
            threshold_m: config.threshold_m,
            rails: RailsSummary {
                initial_z: initial_heights.to_vec(),
                final_z: heights,
                travel_m: travel.into_iter().map(crate::round_to_nano).collect(),
            },
            events,
            at_limit,
            clearance: ClearanceSummary {
                cable_cable_min_m: clearance_min,
                ticks_below_threshold: ticks_below,
            },
            tension: TensionSummary {
                feasible_ticks,
                infeasible_ticks: ticks - feasible_ticks,
                min_n,
                max_n,
                max_step_n,
                min_margin_n: min_margin,
            },
            trajectory: TrajectorySummary {
                max_deviation_m: max_deviation,
            },
        },
        ticks: records,
    }
}
