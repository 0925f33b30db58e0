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

    /// Takes a real robot's measured state for its own (a command guard's model of the
    /// hardware): the lengths and carriages measured, the pose their forward kinematics from the
    /// last one, the tensions allocated there. Refused, the state kept, when they are not finite
    /// and positive, fit no pose within `residual_tolerance_m`, put the platform outside the
    /// workspace box or leave it wrench-infeasible.
    pub fn track(
        &mut self,
        lengths: &[f64],
        heights: &[f64],
        height_rates: &[f64],
        residual_tolerance_m: f64,
    ) -> Result<(), String> {
        let robot = &self.robot;
        if let Some((cable, length)) =
            (robot.cables.iter().zip(lengths)).find(|(_, l)| !(l.is_finite() && **l > 0.0))
        {
            return Err(format!("{} is {length} m long", cable.name));
        }
        robot.check_heights(heights).map_err(|e| e.to_string())?;
        if let Some(rate) = height_rates.iter().find(|r| !r.is_finite()) {
            return Err(format!("a carriage moves at {rate} m/s"));
        }
        let fit = self
            .fk
            .solve(robot, lengths, heights, &self.state.pose, &self.fk_options);
        let residual_m = fit.residual_norm;
        if !fit.converged || residual_m.is_nan() || residual_m > residual_tolerance_m {
            return Err(format!(
                "the lengths fit no pose (forward kinematics residual {residual_m:.3e} m, more than {residual_tolerance_m} m)"
            ));
        }
        let (p, workspace) = (fit.pose.position, &robot.workspace_box);
        if (0..3).any(|i| !(workspace.min[i]..=workspace.max[i]).contains(&p[i])) {
            return Err(format!(
                "the platform is at ({:.3}, {:.3}, {:.3}), outside the workspace box",
                p.x, p.y, p.z
            ));
        }
        self.geometry.update(robot, &fit.pose, heights);
        let allocation = self.allocator.solve(&self.geometry.structure, Method::Fast);
        if !allocation.feasible {
            return Err("the platform is not wrench-feasible there".into());
        }
        let state = &mut self.state;
        state.lengths.copy_from_slice(lengths);
        state.length_rates.fill(0.0);
        state.heights.copy_from_slice(heights);
        state.height_rates.copy_from_slice(height_rates);
        state.tensions.copy_from_slice(&allocation.tensions);
        state.pose = fit.pose;
        Ok(())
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
mod tests;
