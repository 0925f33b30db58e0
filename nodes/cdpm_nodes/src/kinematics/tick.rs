//! One tick of the kinematics node, no DDS: the winch lengths of a commanded pose (IK) with the
//! carriages where they will be, refusing a pose that fails the command checks, and the pose the
//! measured lengths give (FK).

use cdpm_core::command_check::{self, Accepted};
use cdpm_core::fk::{FkOptions, ForwardKinematics};
use cdpm_core::tension::{Objective, TensionAllocator};
use cdpm_core::{CableGeometry, Pose, Robot};
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{CableTensions, Clearance, ClearancePair, RailCommand, WinchCommand};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_ros::diagnostics::{Level, Status};

use super::KinematicsConfig;

/// Winch commands from commanded poses.
#[derive(Debug)]
pub struct Winches {
    geometry: CableGeometry,
    allocator: TensionAllocator,
    last: Option<Accepted>,
    /// The last pose that passed the checks.
    last_pose: Option<Pose>,
    refused: u64,
}

/// Rates from `last` to `lengths` at `t_ns` (m/s).
fn rates_since(last: &Accepted, t_ns: i64, lengths: &[f64]) -> Vec<f64> {
    let dt = (t_ns - last.t_ns) as f64 / 1e9;
    lengths
        .iter()
        .zip(&last.lengths)
        .map(|(now, before)| (now - before) / dt)
        .collect()
}

/// One tick's winch lengths (m) and rates (m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct WinchLengths {
    /// Lengths, m.
    pub lengths: Vec<f64>,
    /// Rates, m/s.
    pub rates: Vec<f64>,
    /// Why the commanded pose was refused (the platform stays at the last good pose), if it was.
    pub refused: Option<String>,
}

impl Winches {
    /// For `robot`.
    pub fn new(robot: &Robot) -> Self {
        Self {
            geometry: CableGeometry::new(robot),
            allocator: TensionAllocator::new(robot, Objective::MinimumNorm),
            last: None,
            last_pose: None,
            refused: 0,
        }
    }

    /// The command at `t_ns` for `pose` with carriages `heights`; `None` when the very first
    /// pose is refused (there is no good command yet).
    pub fn tick(
        &mut self,
        robot: &Robot,
        t_ns: i64,
        pose: &Pose,
        heights: &[f64],
    ) -> Option<WinchLengths> {
        self.tick_unless(robot, t_ns, pose, heights, None)
    }

    /// The same, but a pose the checks accept is not moved to when `stopped` says why not
    /// (with the measured lengths): nothing moves from there. A pose they refuse stands at the
    /// last good one, as always.
    pub fn tick_unless(
        &mut self,
        robot: &Robot,
        t_ns: i64,
        pose: &Pose,
        heights: &[f64],
        stopped: Option<(String, &[f64])>,
    ) -> Option<WinchLengths> {
        let checked = command_check::check(
            robot,
            &mut self.geometry,
            &mut self.allocator,
            t_ns,
            pose,
            heights,
            self.last.as_ref(),
        );
        match checked {
            Ok(()) if stopped.is_some() => {
                let (reason, measured) = stopped?;
                self.hold(t_ns, measured, reason)
            }
            Ok(()) => {
                let lengths = self.geometry.lengths.clone();
                let rates = match &self.last {
                    Some(last) => rates_since(last, t_ns, &lengths),
                    None => vec![0.0; lengths.len()],
                };
                self.last_pose = Some(*pose);
                self.last = Some(Accepted {
                    t_ns,
                    lengths: lengths.clone(),
                    heights: heights.to_vec(),
                });
                Some(WinchLengths {
                    lengths,
                    rates,
                    refused: None,
                })
            }
            Err(reason) => {
                self.refused += 1;
                self.stand(robot, t_ns, heights, reason)
            }
        }
    }

    /// The command at `t_ns` that keeps the platform at the last good pose with carriages
    /// `heights`, `reason` being why it does not go on; `None` with no good command yet.
    fn stand(
        &mut self,
        robot: &Robot,
        t_ns: i64,
        heights: &[f64],
        reason: String,
    ) -> Option<WinchLengths> {
        let (last, last_pose) = (self.last.as_ref()?, self.last_pose?);
        if t_ns <= last.t_ns {
            // A repeated or earlier stamp: the last command stands as it is.
            return Some(WinchLengths {
                lengths: last.lengths.clone(),
                rates: vec![0.0; last.lengths.len()],
                refused: Some(reason),
            });
        }
        // The platform stays at the last good pose, with this tick's carriages (they may
        // move meanwhile): the lengths for that, if they pass the same checks.
        let stand = command_check::check(
            robot,
            &mut self.geometry,
            &mut self.allocator,
            t_ns,
            &last_pose,
            heights,
            Some(last),
        );
        let (lengths, stood_heights, refused) = match stand {
            Ok(()) => (self.geometry.lengths.clone(), heights.to_vec(), reason),
            Err(also) => (
                last.lengths.clone(),
                last.heights.clone(),
                format!(
                    "{reason}; the last good pose with these carriages fails too \
                     ({also}), so the last lengths stand"
                ),
            ),
        };
        let command = WinchLengths {
            rates: rates_since(last, t_ns, &lengths),
            lengths,
            refused: Some(refused),
        };
        // Commanded now: the next pose must be reachable from it within one tick.
        self.last = Some(Accepted {
            t_ns,
            lengths: command.lengths.clone(),
            heights: stood_heights,
        });
        Some(command)
    }

    /// The command at `t_ns` that moves no winch: the `measured` lengths, where the winches
    /// are (the plant, given lengths it has, keeps its carriages where they are too), which
    /// the next command is checked against. `None` with no command yet.
    fn hold(&mut self, t_ns: i64, measured: &[f64], reason: String) -> Option<WinchLengths> {
        let last = self.last.as_mut()?;
        last.t_ns = last.t_ns.max(t_ns);
        last.lengths.copy_from_slice(measured);
        Some(WinchLengths {
            lengths: measured.to_vec(),
            rates: vec![0.0; measured.len()],
            refused: Some(reason),
        })
    }

    /// Poses refused so far.
    pub fn refused(&self) -> u64 {
        self.refused
    }
}

/// A tick's winch command, and why its pose was refused if it was (the platform then stays at
/// the last good pose, and the command says so).
#[derive(Debug, Clone, PartialEq)]
pub struct WinchOutput {
    /// The command to publish.
    pub command: WinchCommand,
    /// Why the commanded pose was refused, if it was.
    pub refused: Option<String>,
}

/// The kinematics node's state.
#[derive(Debug)]
pub struct KinematicsTick {
    robot: Robot,
    frame_id: String,
    cable_names: Vec<String>,
    winches: Winches,
    carriages: crate::carriages::CarriagesAhead,
    fk: ForwardKinematics,
    fk_options: FkOptions,
    warm_start: Pose,
    /// The run's time, for what the node says.
    clock: crate::stamp::RunClock,
    /// The interlock's hard limit for people, m.
    human_hard_limit_m: f64,
    /// Whether the carriages' frames are published.
    carriage_tf: bool,
}

impl KinematicsTick {
    /// For `robot`, as `config` says.
    pub fn new(robot: Robot, config: &KinematicsConfig) -> Self {
        Self {
            frame_id: config.frame_id.clone(),
            cable_names: robot.cables.iter().map(|c| c.name.clone()).collect(),
            winches: Winches::new(&robot),
            carriages: config.carriages.prediction(&robot),
            fk: ForwardKinematics::new(&robot),
            fk_options: FkOptions::new(&robot),
            warm_start: Pose::from_position(robot.workspace_box.center()),
            clock: crate::stamp::RunClock::default(),
            human_hard_limit_m: config.human_hard_limit_m,
            carriage_tf: config.carriage_tf,
            robot,
        }
    }

    /// Why the interlock keeps tick k's commanded pose from being moved to, if it does: its
    /// tension allocation is not feasible (or cannot be read).
    fn infeasible(&self, tensions: &CableTensions) -> Option<String> {
        let cables = self.robot.cable_count();
        if tensions.tension.len() != cables {
            return Some(format!(
                "tensions has {} values for {cables} cables",
                tensions.tension.len()
            ));
        }
        (!tensions.feasible)
            .then(|| format!("tensions is not feasible (margin {:.3} N)", tensions.margin))
    }

    /// Why the interlock stops every winch for tick k, if it does: its clearance has a person
    /// inside the hard limit (or cannot be read).
    fn person_too_close(&self, clearance: &Clearance) -> Option<String> {
        for pair in &clearance.pairs {
            match pair.kind {
                ClearancePair::CABLE_CABLE => {}
                // Not `distance < limit`: a NaN distance stops the winches too.
                ClearancePair::CABLE_HUMAN if pair.distance >= self.human_hard_limit_m => {}
                ClearancePair::CABLE_HUMAN => {
                    return Some(format!(
                        "clearance has {} ({}) {:.3} m from {}, inside the hard limit of {} m",
                        pair.person,
                        pair.limb,
                        pair.distance,
                        pair.cable_a,
                        self.human_hard_limit_m
                    ));
                }
                kind => return Some(format!("clearance has a pair of unknown kind {kind}")),
            }
        }
        None
    }

    /// `winch_cmd(k)` from tick k's commanded pose, rail command and measured state (the
    /// carriages predicted from it), as the interlock's verdicts on it allow, or why the tick
    /// gives no command. A person inside the hard limit stops every winch; an infeasible
    /// allocation keeps the platform from the pose (a pose the checks refuse anyway stands at
    /// the last good one, which they found feasible).
    pub fn command(
        &mut self,
        stamp: Time,
        (pose, rail, state): (&PoseStamped, &RailCommand, &JointState),
        (clearance, tensions): (&Clearance, &CableTensions),
    ) -> Result<WinchOutput, String> {
        let t = self.clock.tick(stamp);
        let measured = crate::joints::measured(&self.robot, state)
            .map_err(|e| format!("tick at {t} s skipped: {e}"))?;
        if let Some(reason) = self.person_too_close(clearance) {
            let held = self
                .winches
                .hold(stamp.to_nanos(), &measured.lengths, reason.clone())
                .ok_or_else(|| format!("tick at {t} s: interlock: {reason}, and no command yet"))?;
            return Ok(WinchOutput {
                command: self.winch_command(stamp, held.lengths, held.rates),
                refused: Some(format!(
                    "tick at {t} s: interlock: {reason}; no winch moves"
                )),
            });
        }
        let infeasible = self
            .infeasible(tensions)
            .map(|reason| format!("interlock: {reason}"));
        let pose = crate::pose_from_msg(&pose.pose)
            .map_err(|e| format!("pose_cmd at {t} s refused: {e}"))?;
        let heights = self
            .carriages
            .after_tick(&self.robot, rail, state)
            .map_err(|e| format!("tick at {t} s skipped: {e}"))?;
        let lengths = self
            .winches
            .tick_unless(
                &self.robot,
                stamp.to_nanos(),
                &pose,
                heights,
                infeasible.map(|reason| (reason, &measured.lengths[..])),
            )
            .ok_or_else(|| format!("pose_cmd at {t} s refused and no earlier command stands"))?;
        let refused = lengths.refused.map(|reason| {
            format!("pose_cmd at {t} s refused: {reason}; the platform stays at the last good pose")
        });
        Ok(WinchOutput {
            command: self.winch_command(stamp, lengths.lengths, lengths.rates),
            refused,
        })
    }

    fn winch_command(&self, stamp: Time, length: Vec<f64>, velocity: Vec<f64>) -> WinchCommand {
        WinchCommand {
            header: Header::new(stamp, self.frame_id.clone()),
            name: self.cable_names.clone(),
            length,
            velocity,
        }
    }

    /// `pose` from a measured state: the forward kinematics of its lengths and carriages, warm
    /// started from the last converged pose, with its frames and the node's status.
    pub fn estimate(&mut self, state: &JointState) -> Result<Estimate, String> {
        let measured = crate::joints::measured(&self.robot, state)?;
        let solution = self.fk.solve(
            &self.robot,
            &measured.lengths,
            &measured.heights,
            &self.warm_start,
            &self.fk_options,
        );
        let status = Status::new(
            if solution.converged {
                Level::Ok
            } else {
                Level::Warn
            },
            if solution.converged {
                "forward kinematics converged"
            } else {
                "forward kinematics did not converge"
            },
            vec![
                KeyValue::new("fk_residual_m", solution.residual_norm),
                KeyValue::new("fk_iterations", solution.iterations),
                KeyValue::new("fk_converged", solution.converged),
                KeyValue::new("refused_poses", self.winches.refused()),
            ],
        );
        if solution.converged {
            self.warm_start = solution.pose;
        }
        let pose = PoseStamped {
            header: Header::new(state.header.stamp, self.frame_id.clone()),
            pose: crate::pose_to_msg(&solution.pose),
        };
        let heights = self.carriage_tf.then_some(&measured.heights[..]);
        let frames = super::frames::frames(&self.robot, &pose, heights);
        Ok(Estimate {
            pose,
            frames,
            status,
        })
    }
}

/// What one measured state gives: the platform's pose, the frames on `/tf`, and the node's
/// status.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// On `pose`.
    pub pose: PoseStamped,
    /// On `/tf`.
    pub frames: TFMessage,
    /// On `/diagnostics`.
    pub status: Status,
}

impl crate::Reconfigure<KinematicsConfig> for KinematicsTick {
    fn reconfigure(&mut self, config: &KinematicsConfig) {
        self.human_hard_limit_m = config.human_hard_limit_m;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::thesis;

    #[test]
    fn lengths_are_the_ik_and_a_refused_pose_leaves_the_last_good_lengths() {
        let robot = thesis();
        let heights = robot.home_heights();
        let mut winches = Winches::new(&robot);
        let first = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let command = winches.tick(&robot, 0, &first, &heights).unwrap();
        assert_eq!(
            command.lengths,
            CableGeometry::compute(&robot, &first, &heights).lengths
        );
        assert!(command.rates.iter().all(|r| *r == 0.0) && command.refused.is_none());

        let second = Pose::from_xyz_rpy([3.55, 3.5, 4.0], [0.0; 3]);
        let command = winches
            .tick(&robot, 100_000_000, &second, &heights)
            .unwrap();
        let expected = CableGeometry::compute(&robot, &second, &heights).lengths;
        assert_eq!(command.lengths, expected);
        let before = CableGeometry::compute(&robot, &first, &heights).lengths;
        for ((rate, now), was) in command.rates.iter().zip(&expected).zip(&before) {
            assert!((rate - (now - was) / 0.1).abs() < 1e-12);
        }

        let nan = Pose::from_xyz_rpy([f64::NAN, 3.5, 4.0], [0.0; 3]);
        let refused = winches.tick(&robot, 200_000_000, &nan, &heights).unwrap();
        assert_eq!(refused.lengths, expected, "the last good lengths stand");
        assert!(refused.rates.iter().all(|r| *r == 0.0));
        assert!(refused.refused.unwrap().starts_with("pose is not finite"));
        assert_eq!(winches.refused(), 1);
        // The robot keeps serving: the next good pose is accepted, checked against the last good one.
        assert!(
            winches
                .tick(&robot, 300_000_000, &second, &heights)
                .unwrap()
                .refused
                .is_none()
        );

        // A jump the winches make in two ticks but not in one (5 m/s, 0.1 s ticks) stays
        // refused after a refused tick: the stood lengths were commanded again at that tick.
        let far = Pose::from_xyz_rpy([3.55 + 1.0, 3.5, 4.0], [0.0; 3]);
        assert!(
            winches
                .tick(&robot, 400_000_000, &nan, &heights)
                .unwrap()
                .refused
                .is_some()
        );
        let jump = winches.tick(&robot, 500_000_000, &far, &heights).unwrap();
        assert!(
            jump.refused
                .as_deref()
                .is_some_and(|r| r.contains("faster than winch_max_speed")),
            "{jump:?}"
        );
    }

    #[test]
    fn a_repeated_stamp_is_refused_with_finite_rates_and_the_clock_kept() {
        let robot = thesis();
        let heights = robot.home_heights();
        let mut winches = Winches::new(&robot);
        let pose = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        let first = winches.tick(&robot, 100_000_000, &pose, &heights).unwrap();
        for t_ns in [100_000_000, 50_000_000] {
            let again = winches.tick(&robot, t_ns, &pose, &heights).unwrap();
            assert!(again.refused.is_some());
            assert_eq!(again.lengths, first.lengths);
            assert!(again.rates.iter().all(|r| *r == 0.0), "{:?}", again.rates);
        }
        // The next tick is checked against 0.1 s, not the earlier stamp.
        let next = winches.tick(&robot, 200_000_000, &pose, &heights).unwrap();
        assert!(next.refused.is_none() && next.rates.iter().all(|r| r.is_finite()));
    }

    #[test]
    fn a_first_pose_refused_gives_no_command() {
        let robot = thesis();
        let mut winches = Winches::new(&robot);
        let outside = Pose::from_xyz_rpy([3.5, 3.5, 7.9], [0.0; 3]);
        assert_eq!(
            winches.tick(&robot, 0, &outside, &robot.home_heights()),
            None
        );
    }
}

#[cfg(test)]
mod interlock_tests {
    use super::*;
    use crate::test_files::thesis;
    use cdpm_msgs::geometry_msgs::Point;

    fn inputs(robot: &Robot, k: i64, x: f64) -> (PoseStamped, RailCommand, JointState) {
        let start = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let commanded = Pose::from_xyz_rpy([x, 3.5, 4.0], [0.0; 3]);
        crate::joints::standing_tick(robot, Time::from_nanos(k * 100_000_000), &start, &commanded)
    }

    fn verdicts(feasible: bool, person_at: Option<f64>, kind: u8) -> (Clearance, CableTensions) {
        let pairs = person_at
            .map(|distance| ClearancePair {
                kind,
                cable_a: "cable_1".into(),
                person: "operator".into(),
                limb: "right_forearm".into(),
                distance,
                threshold: 0.132,
                point_a: Point::default(),
                ..ClearancePair::default()
            })
            .into_iter()
            .collect();
        let tensions = CableTensions {
            tension: vec![50.0; 8],
            feasible,
            margin: if feasible { 30.0 } else { -5.0 },
            ..CableTensions::default()
        };
        (
            Clearance {
                pairs,
                ..Clearance::default()
            },
            tensions,
        )
    }

    /// Each reason the interlock reads stops every winch for its tick (the last lengths,
    /// rates zero, and the reason said), and the next clear tick moves on.
    #[test]
    fn the_interlock_stops_the_winches_on_what_the_verdicts_say() {
        let robot = thesis();
        let mut tick = KinematicsTick::new(robot.clone(), &KinematicsConfig::default());
        let clear = verdicts(true, Some(0.5), ClearancePair::CABLE_HUMAN);
        let (p, r, s) = inputs(&robot, 0, 3.0);
        let first = tick
            .command(Time::default(), (&p, &r, &s), (&clear.0, &clear.1))
            .unwrap();
        assert!(first.refused.is_none());
        let cases = [
            (
                verdicts(false, None, 0),
                "tensions is not feasible (margin -5.000 N)",
            ),
            (
                verdicts(true, Some(0.03), ClearancePair::CABLE_HUMAN),
                "clearance has operator (right_forearm) 0.030 m from cable_1, inside the hard limit of 0.05 m",
            ),
            (
                verdicts(true, Some(f64::NAN), ClearancePair::CABLE_HUMAN),
                "clearance has operator (right_forearm) NaN m from cable_1",
            ),
            (
                verdicts(true, Some(1.0), 7),
                "clearance has a pair of unknown kind 7",
            ),
        ];
        for (k, ((clearance, tensions), reason)) in (1..).zip(cases) {
            let (p, r, s) = inputs(&robot, k, 3.0 + 0.01 * k as f64);
            let stamp = p.header.stamp;
            let held = tick
                .command(stamp, (&p, &r, &s), (&clearance, &tensions))
                .unwrap();
            assert_eq!(
                held.command.length, first.command.length,
                "{reason}: no winch moves"
            );
            assert!(held.command.velocity.iter().all(|v| *v == 0.0));
            let said = held.refused.unwrap();
            assert!(said.contains(reason), "{said}");
        }
        // A cable–cable pair closer than the hard limit is the rule's business, not a stop.
        let cables = verdicts(true, Some(0.01), ClearancePair::CABLE_CABLE);
        let (p, r, s) = inputs(&robot, 5, 3.02);
        let moved = tick
            .command(p.header.stamp, (&p, &r, &s), (&cables.0, &cables.1))
            .unwrap();
        assert!(moved.refused.is_none(), "{:?}", moved.refused);
        assert_ne!(moved.command.length, first.command.length);
    }
}
