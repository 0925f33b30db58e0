//! Cable–human avoidance (thesis 5.3, Fig. 23): when a cable comes closer to a limb than the
//! human threshold, the platform is held where it is and that cable's carriage moves away from
//! the limb; the platform goes on only when every cable is clear of every limb.
//!
//! The thesis moves the carriage up by Δq each sampling time. Here it moves away: the way that
//! opens the distance, which for a limb under the cable is up, as in all three of the thesis'
//! runs. A carriage that cannot move that way (its mechanical limit, or the gap to the next
//! carriage on its rail) is held and reported: the platform keeps holding, and only the operator
//! stepping back can end that hold. The predictive policy moves earlier and by as much as it
//! takes: a limb within a band above the threshold sends the carriage to where the distance is
//! the threshold plus that band, so that an arm coming slowly closer is kept off the threshold
//! instead of touching it each tick. Either way the platform holds while a cable is below the
//! threshold and while a carriage is on its way for a person.

use super::HumanPair;
use crate::Robot;

/// What the monitor and the rule need to know of people.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanConfig {
    /// A cable closer than this to a limb's surface is too close (m).
    pub threshold_m: f64,
    /// Added to every limb's radius: how far the tracker may place a joint from where it is (m).
    pub uncertainty_m: f64,
}

/// A carriage moved (or held) for a limb.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanAction {
    /// The cable (0-based).
    pub cable: usize,
    /// The person and the limb, indices into the tick's people.
    pub person: usize,
    /// The limb of that person.
    pub limb: usize,
    /// The distance that triggered it (m).
    pub distance: f64,
    /// Where it sends the carriage (m): the thesis' set-point, or the predictive rule's target.
    pub z: f64,
    /// False: it could not move away (at a limit), and the operator must step back.
    pub moved: bool,
}

/// Why the platform holds for a person: the closest cable–limb pair below the threshold, or
/// one whose carriage is still on its way away from the limb.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanHold {
    /// The pair.
    pub pair: HumanPair,
    /// Its carriage cannot move away: only the operator stepping back clears it.
    pub at_limit: bool,
}

/// A carriage this close to where the avoidance sends it has arrived (m).
const ARRIVED_M: f64 = 0.01;

/// How a carriage moves away from a limb.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HumanStep {
    /// The thesis: by this much (Δq, m) each tick the cable is below the threshold.
    By(f64),
    /// The predictive policy: a limb within this band (m) above the threshold sends the
    /// carriage, from where it is, to where the distance is the threshold plus the band (a
    /// linear estimate, renewed each tick; the target only ever moves farther away meanwhile).
    Clearing(f64),
}

/// The avoidance with its state.
#[derive(Debug)]
pub struct HumanAvoidance {
    threshold_m: f64,
    step: HumanStep,
    moved: Vec<bool>,
}

impl HumanAvoidance {
    /// For `robot`, acting on cable–limb pairs closer than `threshold_m` by `step`.
    pub fn new(robot: &Robot, threshold_m: f64, step: HumanStep) -> Self {
        Self {
            threshold_m,
            step,
            moved: vec![false; robot.cable_count()],
        }
    }

    /// The threshold (m).
    pub fn threshold_m(&self) -> f64 {
        self.threshold_m
    }

    /// How far above the threshold a limb already moves its cable's carriage (m).
    pub fn band_m(&self) -> f64 {
        match self.step {
            HumanStep::By(_) => 0.0,
            HumanStep::Clearing(band_m) => band_m,
        }
    }

    /// One tick with the cable–limb `pairs` measured and the carriages at `now`: the carriage
    /// `targets` (for the thesis, the set-points: `now` again) move away from the limbs that
    /// are too close, at most one move per cable, closest pair first; `actions` gets each move
    /// or hold, and the result is the hold it asks for (`None`: every cable is clear of every
    /// limb by the threshold).
    pub fn decide(
        &mut self,
        robot: &Robot,
        pairs: &[HumanPair],
        now: &[f64],
        targets: &mut [f64],
        actions: &mut Vec<HumanAction>,
    ) -> Option<HumanHold> {
        actions.clear();
        self.moved.fill(false);
        let threshold = self.threshold_m;
        let acting = threshold + self.band_m();
        let mut below: Vec<&HumanPair> = pairs
            .iter()
            .filter(|p| too_close(p.closest.distance, acting))
            .collect();
        below.sort_by(|a, b| a.closest.distance.total_cmp(&b.closest.distance));
        let mut hold: Option<HumanHold> = None;
        for pair in below {
            let cable = pair.cable;
            if self.moved[cable] {
                continue;
            }
            self.moved[cable] = true;
            let target = match self.step {
                HumanStep::By(step_m) => thesis_step(robot, step_m, pair, now),
                HumanStep::Clearing(band_m) => {
                    clearing_move(robot, threshold + band_m, pair, now, targets[cable])
                }
            };
            let moved = target.is_some();
            if let Some(z) = target {
                targets[cable] = crate::round_to_nano(z);
            }
            actions.push(HumanAction {
                cable,
                person: pair.person,
                limb: pair.limb,
                distance: pair.closest.distance,
                z: targets[cable],
                moved,
            });
            // The platform pauses while a rail moves for a person (thesis 5.3), and while a
            // cable is too close.
            let below = too_close(pair.closest.distance, threshold);
            if !below && (targets[cable] - now[cable]).abs() <= ARRIVED_M {
                continue;
            }
            let at_limit = !moved && below;
            // The hold names the closest pair, unless a farther one is stuck at a limit: that
            // one needs the operator.
            if hold.is_none_or(|h| at_limit && !h.at_limit) {
                hold = Some(HumanHold {
                    pair: *pair,
                    at_limit,
                });
            }
        }
        hold
    }
}

/// Whether `distance` is below `threshold`; a distance that is not a number is (fail safe).
pub fn too_close(distance: f64, threshold: f64) -> bool {
    distance.is_nan() || distance < threshold
}

/// The thesis' move: `step_m` away from the limb, stopping at the limit; `None` at the limit.
fn thesis_step(robot: &Robot, step_m: f64, pair: &HumanPair, now: &[f64]) -> Option<f64> {
    let up = moving_up_opens(pair);
    let room = room_away(robot, pair, now, up);
    (room > 1e-9).then(|| away(now[pair.cable], step_m.min(room), up))
}

/// The predictive move: from where the carriage is, as far away as brings the distance to
/// `aim_m` by the linear estimate (the cable's point at `s` follows the carriage by `1 − s`,
/// along the normal's vertical share), stopping at the limit, and never short of `target`,
/// where it may already be going; `None` at the limit.
fn clearing_move(
    robot: &Robot,
    aim_m: f64,
    pair: &HumanPair,
    now: &[f64],
    target: f64,
) -> Option<f64> {
    let up = moving_up_opens(pair);
    let room = room_away(robot, pair, now, up);
    if room <= 1e-9 {
        return None;
    }
    let c = &pair.closest;
    let axis_gap = (c.on_first - c.on_second).norm();
    let rise_share = if axis_gap > 0.0 {
        (1.0 - c.s) * ((c.on_first - c.on_second).z / axis_gap).abs()
    } else {
        1.0 - c.s
    };
    // A cable level with the limb, or one barely moved by its carriage, goes all the way.
    let needed = if c.distance.is_nan() || rise_share < 1e-3 {
        room
    } else {
        ((aim_m - c.distance) / rise_share).clamp(0.0, room)
    };
    let z = away(now[pair.cable], needed, up);
    Some(if up { z.max(target) } else { z.min(target) })
}

/// How far carriage `pair.cable`, at `now`, can go up (or down) before its limit or gap.
fn room_away(robot: &Robot, pair: &HumanPair, now: &[f64], up: bool) -> f64 {
    let current = now[pair.cable];
    let limit = robot.travel_limit(pair.cable, now, up);
    if up { limit - current } else { current - limit }
}

fn away(z: f64, by: f64, up: bool) -> f64 {
    if up { z + by } else { z - by }
}

/// Whether raising the carriage opens the distance: the closest point on the cable, at
/// parameter `s` from the carriage, rises by `(1 − s)` of the carriage's rise, so the distance
/// grows with height when the limb is below that point. Level (a limb beside the cable): up,
/// as the thesis does.
fn moving_up_opens(pair: &HumanPair) -> bool {
    let c = &pair.closest;
    (c.on_first - c.on_second).z >= 0.0
}
