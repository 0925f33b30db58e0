//! Why the trajectory should pause at a tick, in the order that matters to the people beside
//! the robot: people unknown, then a person too close (or a carriage moving away from one),
//! then a lagging carriage, then carriages late for a pair ahead. No DDS.

use cdpm_core::Robot;
use cdpm_core::human::too_close;

use super::Outcome;
use super::tick::names;

/// The reason to pause, `None` to go on. `people` are the ids and limb names the clearance
/// reported, `threshold` the human one (m), `people_unknown` the clearance's.
pub(super) fn hold_reason(
    robot: &Robot,
    people: &[(String, Vec<String>)],
    threshold: f64,
    people_unknown: &str,
    outcome: &Outcome<'_>,
) -> Option<String> {
    if !people_unknown.is_empty() {
        return Some(format!("people unknown: {people_unknown}"));
    }
    if let Some(held) = outcome.human_hold {
        let pair = &held.pair;
        let (person, limb) = names(people, pair.person, pair.limb);
        let cable = &robot.cables[pair.cable].name;
        let distance = pair.closest.distance;
        return Some(if held.at_limit {
            format!(
                "{cable} is {distance:.3} m from {person}'s {limb} (below {threshold} m) and its \
                 carriage is at its limit: the operator must step back"
            )
        } else if too_close(distance, threshold) {
            format!(
                "{cable} is {distance:.3} m from {person}'s {limb} (below {threshold} m): moving \
                 its carriage away"
            )
        } else {
            format!(
                "{cable} is {distance:.3} m from {person}'s {limb} (nearing {threshold} m): \
                 moving its carriage away"
            )
        });
    }
    if let Some((cable, gap)) = outcome.lagging {
        return Some(format!(
            "carriage {} is {gap:.3} m from where its drive should have taken it",
            robot.cables[cable].name
        ));
    }
    outcome.wait.map(|wait| {
        format!(
            "waiting for the carriages: {}–{} would be {:.4} m apart {}",
            robot.cables[wait.pair.0].name,
            robot.cables[wait.pair.1].name,
            wait.distance,
            if wait.ahead_s > 0.0 {
                format!("in {:.1} s", wait.ahead_s)
            } else {
                "now".to_owned()
            }
        )
    })
}

#[cfg(test)]
mod tests {
    use cdpm_core::distance::ClosestPoints;
    use cdpm_core::human::{HumanHold, HumanPair};
    use nalgebra::Point3;

    use super::*;

    /// The reason given when cable 8 is `distance` from person 1's right hand.
    fn reason(distance: f64, at_limit: bool, people_unknown: &str) -> Option<String> {
        let robot = crate::test_files::thesis();
        let pair = HumanPair {
            cable: 7,
            person: 0,
            limb: 0,
            closest: ClosestPoints {
                distance,
                s: 0.3,
                t: 0.0,
                on_first: Point3::origin(),
                on_second: Point3::origin(),
            },
        };
        let outcome = Outcome {
            setpoints: &[],
            actions: &[],
            lagging: None,
            wait: None,
            human_actions: &[],
            human_hold: Some(HumanHold { pair, at_limit }),
        };
        let people = [("1".to_owned(), vec!["right_hand".to_owned()])];
        hold_reason(&robot, &people, 0.35, people_unknown, &outcome)
    }

    #[test]
    fn a_carriage_at_its_limit_tells_the_operator_to_step_back() {
        assert_eq!(
            reason(0.2, true, "").unwrap(),
            "cable_8 is 0.200 m from 1's right_hand (below 0.35 m) and its carriage is at its \
             limit: the operator must step back"
        );
        assert_eq!(
            reason(0.2, false, "").unwrap(),
            "cable_8 is 0.200 m from 1's right_hand (below 0.35 m): moving its carriage away"
        );
        // Unknown people come first: nothing is known of where anyone is.
        assert_eq!(
            reason(0.2, true, "no skeleton heard for 0.6 s").unwrap(),
            "people unknown: no skeleton heard for 0.6 s"
        );
    }
}
