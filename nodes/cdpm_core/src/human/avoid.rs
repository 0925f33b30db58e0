//! Cable–human avoidance (thesis 5.3, Fig. 23): when a cable comes closer to a limb than the
//! human threshold, the platform is held where it is and that cable's carriage moves away from
//! the limb; the platform goes on only when every cable is clear of every limb.
//!
//! The thesis moves the carriage up by Δq each sampling time. Here it moves away: the way that
//! opens the distance, which for a limb under the cable is up, as in all three of the thesis'
//! runs. A carriage that cannot move that way (its mechanical limit, or the gap to the next
//! carriage on its rail) is held and reported: the platform keeps holding, and only the operator
//! stepping back can end that hold. Both policies step by Δq (the predictive one makes the step
//! its carriage's target too); a predictive choice of direction and size is not made yet.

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
    /// The carriage's set-point after it (m).
    pub z: f64,
    /// False: it could not move away (at a limit), and the operator must step back.
    pub moved: bool,
}

/// Why the platform holds for a person: the closest cable–limb pair below the threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanHold {
    /// The pair.
    pub pair: HumanPair,
    /// Its carriage cannot move away: only the operator stepping back clears it.
    pub at_limit: bool,
}

/// The avoidance with its state.
#[derive(Debug)]
pub struct HumanAvoidance {
    threshold_m: f64,
    step_m: f64,
    moved: Vec<bool>,
}

impl HumanAvoidance {
    /// For `robot`, acting on cable–limb pairs closer than `threshold_m` by steps of
    /// `step_m` (Δq).
    pub fn new(robot: &Robot, threshold_m: f64, step_m: f64) -> Self {
        Self {
            threshold_m,
            step_m,
            moved: vec![false; robot.cable_count()],
        }
    }

    /// The threshold (m).
    pub fn threshold_m(&self) -> f64 {
        self.threshold_m
    }

    /// One tick with the cable–limb `pairs` measured: the carriage `setpoints` move away from the limbs below the threshold, at most one move
    /// per cable, closest pair first; `actions` gets each move or hold, and the result is the
    /// hold it asks for (`None`: every cable is clear of every limb).
    pub fn decide(
        &mut self,
        robot: &Robot,
        pairs: &[HumanPair],
        setpoints: &mut [f64],
        actions: &mut Vec<HumanAction>,
    ) -> Option<HumanHold> {
        actions.clear();
        self.moved.fill(false);
        let threshold = self.threshold_m;
        let mut below: Vec<&HumanPair> = pairs
            .iter()
            .filter(|p| too_close(p.closest.distance, threshold))
            .collect();
        below.sort_by(|a, b| a.closest.distance.total_cmp(&b.closest.distance));
        let mut hold: Option<HumanHold> = None;
        for pair in below {
            let cable = pair.cable;
            if self.moved[cable] {
                continue;
            }
            self.moved[cable] = true;
            let target = thesis_step(robot, self.step_m, pair, setpoints);
            let moved = target.is_some();
            if let Some(z) = target {
                setpoints[cable] = crate::round_to_nano(z);
            }
            actions.push(HumanAction {
                cable,
                person: pair.person,
                limb: pair.limb,
                distance: pair.closest.distance,
                z: setpoints[cable],
                moved,
            });
            let at_limit = !moved;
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
fn thesis_step(robot: &Robot, step_m: f64, pair: &HumanPair, setpoints: &[f64]) -> Option<f64> {
    let up = moving_up_opens(pair);
    let current = setpoints[pair.cable];
    let limit = robot.travel_limit(pair.cable, setpoints, up);
    let room = if up { limit - current } else { current - limit };
    (room > 1e-9).then(|| {
        let step = step_m.min(room);
        if up { current + step } else { current - step }
    })
}

/// Whether raising the carriage opens the distance: the closest point on the cable, at
/// parameter `s` from the carriage, rises by `(1 − s)` of the carriage's rise, so the distance
/// grows with height when the limb is below that point. Level (a limb beside the cable): up,
/// as the thesis does.
fn moving_up_opens(pair: &HumanPair) -> bool {
    let c = &pair.closest;
    (c.on_first - c.on_second).z >= 0.0
}
