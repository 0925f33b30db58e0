//! The simulated robot that stands in for the hardware: winches follow their length commands at
//! up to `winch_max_speed`; carriages follow their set-points as a [`RailModel`] says. The
//! platform pose is the forward kinematics of the actual lengths and carriages, and the tensions
//! reported are the minimum-norm allocation there.
//!
//! A step whose command cannot be carried out is *refused* ([`Refusal`]): nothing moves in that
//! tick. After the plant has been *stopped* ([`Plant::stop`]), a command from anywhere but where
//! the platform stands is refused too, for a while, so that a stale or replayed command cannot
//! move it in one stroke. Every buffer is made in [`Plant::new`]; a step allocates nothing.

use crate::carriages::RailModel;
use crate::fk::{FkOptions, ForwardKinematics};
use crate::tension::{Method, Objective, TensionAllocator};
use crate::{CableGeometry, Pose, Robot};

/// The default largest forward-kinematics residual of commanded lengths the plant carries
/// out, m: lengths that leave more fit no pose with the carriages it has. Measured, the thesis'
/// circular run needs 3.2e-15 m at most (ideal and second-order carriages, lockstep and on
/// time in realtime: the controllers predict the carriages the plant will have); a realtime
/// tick started late moves second-order carriages for longer than the lengths were computed
/// for, by up to millimetres, and is refused. (The bound was 5 cm before it was measured.)
pub const FK_RESIDUAL_TOLERANCE_M: f64 = 1e-6;

/// Relative slack on the winch speed limit, for steps that differ from it in the last bits.
const WINCH_SPEED_SLACK: f64 = 1e-9;

/// Shrinking steps when a move is faster than the winches allow; each lands within 0.1 % of
/// the limit, so two or three suffice.
const SPEED_LIMIT_ITERATIONS: usize = 8;

/// How near where the platform stands a command must be to end a stop, m (and rad): it is the
/// standing pose's own, to the forward kinematics' precision.
const RESUME_TOLERANCE: f64 = 1e-3;

/// Patience below this counts as spent (s): 0.5 s less five steps of 0.1 s leaves 3e-17 s.
const PATIENCE_SPENT_S: f64 = 0.5e-9;

/// The plant's state.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantState {
    /// Cable lengths, m.
    pub lengths: Vec<f64>,
    /// Their rates, m/s.
    pub length_rates: Vec<f64>,
    /// Carriage heights, m.
    pub heights: Vec<f64>,
    /// Their rates, m/s.
    pub height_rates: Vec<f64>,
    /// Platform pose (forward kinematics of the above).
    pub pose: Pose,
    /// Model tensions at that pose, N.
    pub tensions: Vec<f64>,
}

/// Why a step's command was refused: nothing moved in that tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refusal {
    /// The commanded state leaves the platform wrench-infeasible.
    Infeasible,
    /// Forward kinematics did not converge, or the commanded lengths fit no pose.
    Unfittable {
        /// Its residual, m.
        residual_m: f64,
    },
    /// While stopped, a command for somewhere other than where the platform stands.
    AwayFromStand {
        /// How far, m (position plus orientation in rad).
        away_m: f64,
    },
    /// The commanded lengths put the platform outside the workspace box.
    OutsideWorkspace {
        /// Where, m.
        position: [f64; 3],
    },
    /// The tick's carriage set-points are not finite, outside their z-limits or closer than
    /// the carriages' gap.
    RailSetpoints,
    /// Two different commands came for the tick on one topic: someone else writes it too, and
    /// neither is trusted.
    Contested {
        /// The topic.
        topic: &'static str,
    },
    /// The tick's winch command has lengths that are not finite and positive, or rates that are
    /// not finite or beyond `winch_max_speed`.
    WinchCommand,
}

impl Refusal {
    /// Every kind's name, as [`Refusal::kind`] gives it.
    pub const KINDS: [&'static str; 7] = [
        "infeasible",
        "unfittable",
        "away_from_stand",
        "outside_workspace",
        "rail_setpoints",
        "contested",
        "winch_command",
    ];

    /// The kind of refusal, for counts by reason: its place in [`Refusal::KINDS`].
    pub fn kind_index(&self) -> usize {
        match self {
            Self::Infeasible => 0,
            Self::Unfittable { .. } => 1,
            Self::AwayFromStand { .. } => 2,
            Self::OutsideWorkspace { .. } => 3,
            Self::RailSetpoints => 4,
            Self::Contested { .. } => 5,
            Self::WinchCommand => 6,
        }
    }

    /// The kind of refusal's name.
    pub fn kind(&self) -> &'static str {
        Self::KINDS[self.kind_index()]
    }
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Infeasible => write!(f, "refused: the commanded state is not wrench-feasible"),
            Self::Unfittable { residual_m } => write!(
                f,
                "refused: the commanded lengths fit no pose (forward kinematics residual {residual_m:.3e} m: not converged, or over fk_residual_tolerance_m)"
            ),
            Self::AwayFromStand { away_m } => write!(
                f,
                "refused: the command is {away_m:.3} m from where the platform stands, and after a stop only one from there moves it"
            ),
            Self::OutsideWorkspace {
                position: [x, y, z],
            } => write!(
                f,
                "refused: the commanded lengths put the platform at ({x:.3}, {y:.3}, {z:.3}), outside the workspace box"
            ),
            Self::RailSetpoints => write!(
                f,
                "refused: the rail_cmd set-points are not finite, outside the z-limits or closer than the gap"
            ),
            Self::Contested { topic } => write!(
                f,
                "refused: two different {topic} came for this tick, so another writer is on the topic"
            ),
            Self::WinchCommand => write!(
                f,
                "refused: the winch_cmd lengths are not finite and positive, or its rates not finite or beyond winch_max_speed"
            ),
        }
    }
}

/// What the carriages do during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CarriageMotion<'a> {
    /// Follow these set-points (m), as the rail model says.
    Follow(&'a [f64]),
    /// Stop where they are: the winch lengths applied were not computed for where the
    /// set-points would take them.
    Brake,
}

/// The simulated robot.
#[derive(Debug)]
pub struct Plant {
    robot: Robot,
    model: RailModel,
    state: PlantState,
    fk: ForwardKinematics,
    fk_options: FkOptions,
    allocator: TensionAllocator,
    geometry: CableGeometry,
    /// The carriages of the step being computed.
    next_heights: Vec<f64>,
    next_height_rates: Vec<f64>,
    /// Stopped ([`Plant::stop`]): for this much longer (s), only a command for where the
    /// platform stands moves it again.
    resume_patience_s: Option<f64>,
    /// Largest forward-kinematics residual of commanded lengths it carries out, m.
    fk_tolerance_m: f64,
    /// The largest residual of the lengths it carried out so far, m.
    largest_fk_residual_m: f64,
}

impl Plant {
    /// A plant at rest at `pose` with carriages at `heights` (checked by the caller).
    pub fn new(
        robot: &Robot,
        model: RailModel,
        pose: Pose,
        heights: &[f64],
    ) -> Result<Self, String> {
        let mut geometry = CableGeometry::new(robot);
        geometry.update(robot, &pose, heights);
        let mut allocator = TensionAllocator::new(robot, Objective::MinimumNorm);
        let allocation = allocator.solve(&geometry.structure, Method::Fast);
        if !allocation.feasible {
            return Err(format!(
                "the initial pose {:?} is not wrench-feasible",
                pose.position.as_slice()
            ));
        }
        let n = robot.cable_count();
        let state = PlantState {
            lengths: geometry.lengths.clone(),
            length_rates: vec![0.0; n],
            heights: heights.to_vec(),
            height_rates: vec![0.0; n],
            pose,
            tensions: allocation.tensions.clone(),
        };
        Ok(Self {
            robot: robot.clone(),
            model,
            state,
            fk: ForwardKinematics::new(robot),
            fk_options: FkOptions::new(robot),
            allocator,
            geometry,
            next_heights: vec![0.0; n],
            next_height_rates: vec![0.0; n],
            resume_patience_s: None,
            fk_tolerance_m: FK_RESIDUAL_TOLERANCE_M,
            largest_fk_residual_m: 0.0,
        })
    }

    /// Refuses commanded lengths whose forward kinematics leaves a residual over `tolerance_m`:
    /// lengths that fit no pose with the carriages the plant has (none by default).
    pub fn set_fk_tolerance(&mut self, tolerance_m: f64) {
        self.fk_tolerance_m = tolerance_m;
    }

    /// The largest forward-kinematics residual of the lengths carried out so far, m: what a
    /// run's commands need of the tolerance.
    pub fn largest_fk_residual_m(&self) -> f64 {
        self.largest_fk_residual_m
    }

    /// The current state.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// Whether the plant is stopped: until a step is carried out, only a command for where the
    /// platform stands moves it (while the patience lasts).
    pub fn is_stopped(&self) -> bool {
        self.resume_patience_s.is_some()
    }

    /// Brakes for one tick: nothing moves.
    pub fn brake(&mut self) {
        self.state.length_rates.fill(0.0);
        self.state.height_rates.fill(0.0);
    }

    /// Stops: nothing moves, and for `patience_s` of steps the next move must be commanded from
    /// where the platform stands. A command computed before the rest of the graph knew of the
    /// stop (for the pose the trajectory had reached meanwhile, or replayed by a restarted node)
    /// is refused instead of moving the platform there in one stroke; past the patience (a graph
    /// that cannot say where the platform stands), it moves there at the winches' speed, as
    /// without a stop. A new stop (`renew`: not a step refused under this one) starts the
    /// patience afresh.
    pub fn stop(&mut self, patience_s: f64, renew: bool) {
        self.brake();
        if renew || self.resume_patience_s.is_none() {
            self.resume_patience_s = Some(patience_s);
        }
    }

    /// Advances `dt` s towards winch `lengths` with the carriages doing `carriages`, or brakes
    /// and says why the command was refused.
    ///
    /// The commanded lengths must fit a pose (their forward kinematics). When reaching it would
    /// take a winch past `winch_max_speed`, the platform moves along the straight line towards
    /// it as far as the fastest winch allows, so the cables stay consistent with a pose.
    pub fn step(
        &mut self,
        dt: f64,
        lengths: &[f64],
        carriages: CarriageMotion<'_>,
    ) -> Result<(), Refusal> {
        let robot = &self.robot;
        self.next_heights.copy_from_slice(&self.state.heights);
        match carriages {
            CarriageMotion::Follow(setpoints) => {
                self.next_height_rates
                    .copy_from_slice(&self.state.height_rates);
                self.model.advance(
                    robot,
                    &mut self.next_heights,
                    &mut self.next_height_rates,
                    setpoints,
                    dt,
                );
            }
            CarriageMotion::Brake => self.next_height_rates.fill(0.0),
        }
        let target = self.fk.solve(
            robot,
            lengths,
            &self.next_heights,
            &self.state.pose,
            &self.fk_options,
        );
        let residual = target.residual_norm;
        if !target.converged || residual.is_nan() || residual > self.fk_tolerance_m {
            self.brake();
            return Err(Refusal::Unfittable {
                residual_m: target.residual_norm,
            });
        }
        let (p, workspace) = (target.pose.position, &robot.workspace_box);
        if (0..3).any(|i| !(workspace.min[i]..=workspace.max[i]).contains(&p[i])) {
            self.brake();
            return Err(Refusal::OutsideWorkspace {
                position: [p.x, p.y, p.z],
            });
        }
        if let Some(patience_s) = self.resume_patience_s.filter(|p| *p > PATIENCE_SPENT_S) {
            let away = target.pose.distance_to(&self.state.pose);
            if away > RESUME_TOLERANCE {
                self.brake();
                self.resume_patience_s = Some(patience_s - dt);
                return Err(Refusal::AwayFromStand { away_m: away });
            }
        }
        let max_step = robot.actuators.winch_max_speed * dt * (1.0 + WINCH_SPEED_SLACK);
        let previous = &self.state.lengths;
        let fastest = |new: &[f64]| {
            new.iter()
                .zip(previous)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        // The pose the step reaches: the target, or as far towards it as the winches allow.
        let within_speed = fastest(lengths) <= max_step;
        let pose = if within_speed {
            self.geometry
                .update(robot, &target.pose, &self.next_heights);
            target.pose
        } else {
            let mut fraction = 1.0;
            let mut pose = target.pose;
            for _ in 0..SPEED_LIMIT_ITERATIONS {
                pose = Pose {
                    position: self
                        .state
                        .pose
                        .position
                        .lerp(&target.pose.position, fraction),
                    orientation: self
                        .state
                        .pose
                        .orientation
                        .slerp(&target.pose.orientation, fraction),
                };
                self.geometry.update(robot, &pose, &self.next_heights);
                let step = fastest(&self.geometry.lengths);
                if step <= max_step {
                    break;
                }
                fraction *= max_step / step * 0.999;
            }
            pose
        };
        let allocation = self.allocator.solve(&self.geometry.structure, Method::Fast);
        if !allocation.feasible {
            self.brake();
            return Err(Refusal::Infeasible);
        }
        // Within the speed limit the commanded lengths themselves are applied, bit for bit.
        let applied: &[f64] = if within_speed {
            lengths
        } else {
            &self.geometry.lengths
        };
        let state = &mut self.state;
        for ((rate, now), before) in state
            .length_rates
            .iter_mut()
            .zip(applied)
            .zip(&mut state.lengths)
        {
            *rate = (now - *before) / dt;
            *before = *now;
        }
        state.heights.copy_from_slice(&self.next_heights);
        state.height_rates.copy_from_slice(&self.next_height_rates);
        state.tensions.copy_from_slice(&allocation.tensions);
        state.pose = pose;
        self.resume_patience_s = None;
        self.largest_fk_residual_m = self.largest_fk_residual_m.max(target.residual_norm);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::carriages::{CarriagePrediction, RailModelKind};
    use crate::test_robots::thesis;

    fn start() -> Pose {
        Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3])
    }

    #[test]
    fn after_a_stop_only_a_command_from_where_the_platform_stands_moves_it() {
        let robot = thesis();
        let heights = robot.home_heights();
        let mut plant = Plant::new(&robot, RailModel::Ideal, start(), &heights).unwrap();
        let lengths_at = |x: f64| {
            let pose = Pose::from_xyz_rpy([x, 3.5, 4.0], [0.0; 3]);
            CableGeometry::compute(&robot, &pose, &heights).lengths
        };
        plant
            .step(0.1, &lengths_at(3.52), CarriageMotion::Follow(&heights))
            .unwrap();
        plant.stop(0.15, true);
        // Commanded for where the trajectory got to meanwhile: still held, nothing moves.
        let before = plant.state().clone();
        let ahead = plant.step(0.1, &lengths_at(3.56), CarriageMotion::Follow(&heights));
        match ahead {
            Err(Refusal::AwayFromStand { away_m }) => assert!((away_m - 0.04).abs() < 1e-6),
            other => panic!("{other:?}"),
        }
        assert_eq!(plant.state().pose, before.pose);
        // From where it stands: it moves again, and then follows as before.
        plant
            .step(0.1, &lengths_at(3.52), CarriageMotion::Follow(&heights))
            .unwrap();
        plant
            .step(0.1, &lengths_at(3.56), CarriageMotion::Follow(&heights))
            .unwrap();
        assert!((plant.state().pose.position.x - 3.56).abs() < 1e-9);
        // Stopped again, and never commanded from where it stands: after 0.5 s of patience
        // (five refused steps of 0.1 s, however the subtraction rounds) it moves on.
        plant.stop(0.5, true);
        for _ in 0..5 {
            let refused = plant.step(0.1, &lengths_at(3.6), CarriageMotion::Follow(&heights));
            assert!(
                matches!(refused, Err(Refusal::AwayFromStand { .. })),
                "{refused:?}"
            );
        }
        plant
            .step(0.1, &lengths_at(3.6), CarriageMotion::Follow(&heights))
            .unwrap();
        assert!((plant.state().pose.position.x - 3.6).abs() < 1e-9);
    }

    #[test]
    fn lengths_that_put_the_platform_outside_the_workspace_box_are_refused() {
        let robot = thesis();
        let heights = robot.home_heights();
        let mut plant = Plant::new(&robot, RailModel::Ideal, start(), &heights).unwrap();
        let lengths_at = |z: f64| {
            let pose = Pose::from_xyz_rpy([3.5, 3.5, z], [0.0; 3]);
            CableGeometry::compute(&robot, &pose, &heights).lengths
        };
        // Up to 6 m (above, the platform is no longer wrench-feasible), then lengths that a
        // pose 0.1 m above the box (7.5 m) fits.
        for z in [5.0, 6.0] {
            plant
                .step(10.0, &lengths_at(z), CarriageMotion::Follow(&heights))
                .unwrap_or_else(|e| panic!("to z = {z}: {e}"));
        }
        let before = plant.state().clone();
        match plant.step(10.0, &lengths_at(7.6), CarriageMotion::Follow(&heights)) {
            Err(Refusal::OutsideWorkspace { position }) => {
                assert!((position[2] - 7.6).abs() < 1e-6, "{position:?}");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(plant.state().pose, before.pose, "nothing moved");
        assert_eq!(
            Refusal::OutsideWorkspace { position: [0.0; 3] }.kind(),
            "outside_workspace"
        );
    }

    /// Lengths computed for carriages 2 mm from where the plant's are fit no pose within the
    /// default tolerance (1 µm), and are refused; with the old 5 cm they were carried out.
    #[test]
    fn lengths_that_fit_the_carriages_only_roughly_are_refused() {
        let robot = thesis();
        let mut elsewhere = robot.home_heights();
        elsewhere[0] -= 0.002;
        let lengths = CableGeometry::compute(&robot, &start(), &elsewhere).lengths;
        let mut plant =
            Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
        match plant.step(0.1, &lengths, CarriageMotion::Brake) {
            Err(Refusal::Unfittable { residual_m }) => assert!(residual_m > 1e-4, "{residual_m}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(plant.largest_fk_residual_m(), 0.0, "nothing carried out");
        plant.set_fk_tolerance(0.05);
        plant.step(0.1, &lengths, CarriageMotion::Brake).unwrap();
        assert!(plant.largest_fk_residual_m() > 1e-4);
    }

    #[test]
    fn ideal_plant_follows_feasible_commands_exactly() {
        let robot = thesis();
        let mut plant =
            Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
        let target = Pose::from_xyz_rpy([3.6, 3.5, 4.0], [0.0; 3]);
        let mut heights = robot.home_heights();
        heights[0] = 7.6;
        let lengths = CableGeometry::compute(&robot, &target, &heights).lengths;
        plant
            .step(0.1, &lengths, CarriageMotion::Follow(&heights))
            .unwrap();
        assert_eq!(plant.state().lengths, lengths);
        assert_eq!(plant.state().heights, heights);
        assert!((plant.state().pose.position - target.position).norm() < 1e-9);
        assert!(
            plant
                .state()
                .tensions
                .iter()
                .all(|t| (20.0..=120.0).contains(t))
        );
    }

    #[test]
    fn winches_are_speed_limited() {
        let robot = thesis();
        let mut plant =
            Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
        let before = plant.state().lengths.clone();
        let far = Pose::from_xyz_rpy([4.5, 3.5, 4.0], [0.0; 3]);
        let lengths = CableGeometry::compute(&robot, &far, &robot.home_heights()).lengths;
        plant
            .step(0.1, &lengths, CarriageMotion::Follow(&robot.home_heights()))
            .unwrap();
        let fastest = plant
            .state()
            .lengths
            .iter()
            .zip(&before)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(fastest <= robot.actuators.winch_max_speed * 0.1 * (1.0 + 1e-9));
        assert!(
            fastest > 0.95 * robot.actuators.winch_max_speed * 0.1,
            "about as fast as allowed: {fastest}"
        );
        // Still a pose: the platform moved along the line towards the target.
        let moved = plant.state().pose.position - start().position;
        assert!(
            moved.x > 0.0 && moved.y.abs() < 1e-9 && moved.z.abs() < 1e-9,
            "{moved:?}"
        );
    }

    /// Second-order carriages lag their set-points; lengths computed for the carriages the
    /// controllers predict (the same model from the measured state) keep the platform on its
    /// path exactly, where lengths for the set-points would not.
    #[test]
    fn predicted_carriages_keep_the_platform_on_its_path_while_the_carriages_lag() {
        let robot = thesis();
        let model = RailModel::of(RailModelKind::SecondOrder, &robot);
        let mut prediction = CarriagePrediction::new(&robot, model, 0.1);
        let mut plant = Plant::new(&robot, model, start(), &robot.home_heights()).unwrap();
        let mut setpoints = robot.home_heights();
        setpoints[0] += 0.3; // cable_1's carriage up 0.3 m: it takes several ticks
        let mut largest_lag: f64 = 0.0;
        for k in 1..=20 {
            let pose = Pose::from_xyz_rpy([3.5 + 0.01 * f64::from(k), 3.5, 4.0], [0.0; 3]);
            let state = plant.state();
            let heights = prediction
                .after(&robot, &state.heights, &state.height_rates, &setpoints)
                .to_vec();
            let lengths = CableGeometry::compute(&robot, &pose, &heights).lengths;
            plant
                .step(0.1, &lengths, CarriageMotion::Follow(&setpoints))
                .unwrap();
            assert_eq!(
                plant.state().heights,
                heights,
                "tick {k}: the prediction is the plant's"
            );
            let deviation = (plant.state().pose.position - pose.position).norm();
            assert!(deviation < 1e-9, "tick {k}: {deviation} m off the path");
            largest_lag = largest_lag.max(setpoints[0] - heights[0]);
        }
        assert!(
            largest_lag > 0.05,
            "the carriage lagged by {largest_lag} m at most"
        );

        // The control: lengths for the set-points do not fit the lagging carriage.
        let mut plant = Plant::new(&robot, model, start(), &robot.home_heights()).unwrap();
        let pose = Pose::from_xyz_rpy([3.51, 3.5, 4.0], [0.0; 3]);
        let lengths = CableGeometry::compute(&robot, &pose, &setpoints).lengths;
        let outcome = plant.step(0.1, &lengths, CarriageMotion::Follow(&setpoints));
        let off = (plant.state().pose.position - pose.position).norm();
        assert!(outcome.is_err() || off > 1e-3, "{outcome:?}, {off} m");
    }

    /// A late tick in realtime: the carriages brake where they are.
    #[test]
    fn braked_carriages_stay_where_they_are() {
        let robot = thesis();
        let model = RailModel::of(RailModelKind::SecondOrder, &robot);
        let mut plant = Plant::new(&robot, model, start(), &robot.home_heights()).unwrap();
        let lengths = plant.state().lengths.clone();
        plant.step(0.1, &lengths, CarriageMotion::Brake).unwrap();
        assert_eq!(plant.state().heights, robot.home_heights());
        assert!(plant.state().height_rates.iter().all(|r| *r == 0.0));
        assert_eq!(plant.state().lengths, lengths);
    }

    #[test]
    fn an_infeasible_command_holds_and_says_why() {
        let robot = thesis();
        let mut plant =
            Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
        let before = plant.state().clone();
        // Turned 0.9 rad about z the platform cannot be balanced within 20–120 N.
        let turned = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0, 0.0, 0.9]);
        let lengths = CableGeometry::compute(&robot, &turned, &robot.home_heights()).lengths;
        let hold = plant
            .step(0.1, &lengths, CarriageMotion::Follow(&robot.home_heights()))
            .unwrap_err();
        assert!(
            matches!(hold, Refusal::Infeasible | Refusal::Unfittable { .. }),
            "{hold}"
        );
        assert_eq!(plant.state().lengths, before.lengths, "nothing moved");
    }
}
