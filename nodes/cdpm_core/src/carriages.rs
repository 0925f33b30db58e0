//! How carriages follow their set-points: ideally (at the set-point by the next tick, within
//! their speed and acceleration: one farther away is approached) or as
//! second-order drives with the robot's speed, acceleration and z limits, kept in order with the
//! minimum gap on a shared rail (thesis 4.3). The plant moves its carriages with this model; the
//! controllers use the same model to predict where the carriages will be at the next tick, so
//! that the winch lengths fit the carriages the plant will actually have.

use crate::Robot;
use crate::choice::Choice;

/// Integration step of the carriage dynamics (s).
const CARRIAGE_SUBSTEP_S: f64 = 1e-3;

/// Which model the carriages follow, as a config names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RailModelKind {
    /// [`RailModel::Ideal`].
    Ideal,
    /// [`RailModel::SecondOrder`], with the robot file's dynamics.
    SecondOrder,
}

impl Choice for RailModelKind {
    const ALL: &'static [Self] = &[Self::Ideal, Self::SecondOrder];

    fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::SecondOrder => "second_order",
        }
    }
}

/// How carriages follow their set-points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RailModel {
    /// At the set-point at the next tick.
    Ideal,
    /// `z'' = ωn²(u − z) − 2ζωn z'`, with the robot's speed and acceleration limits.
    SecondOrder {
        /// Damping ratio ζ.
        damping: f64,
        /// Natural frequency ωn (rad/s).
        natural_frequency: f64,
    },
}

impl RailModel {
    /// The model of `kind`; second-order drives have the robot file's damping and natural
    /// frequency (`actuators.carriage_damping`, `carriage_natural_frequency_hz`).
    pub fn of(kind: RailModelKind, robot: &Robot) -> Self {
        match kind {
            RailModelKind::Ideal => Self::Ideal,
            RailModelKind::SecondOrder => Self::SecondOrder {
                damping: robot.actuators.carriage_damping,
                natural_frequency: 2.0
                    * std::f64::consts::PI
                    * robot.actuators.carriage_natural_frequency_hz,
            },
        }
    }

    /// How long the carriages trail a set-point that moves at a steady speed (s): `2ζ/ωn` for
    /// second-order drives, none for ideal ones.
    pub fn lag_s(&self) -> f64 {
        match *self {
            Self::Ideal => 0.0,
            Self::SecondOrder {
                damping,
                natural_frequency,
            } => 2.0 * damping / natural_frequency,
        }
    }

    /// Carriages at `heights` moving at `rates`, after `dt` s following `setpoints`: both are
    /// updated in place (m, m/s).
    pub fn advance(
        &self,
        robot: &Robot,
        heights: &mut [f64],
        rates: &mut [f64],
        setpoints: &[f64],
        dt: f64,
    ) {
        match *self {
            Self::Ideal => ideal_approach(robot, heights, rates, setpoints, dt),
            Self::SecondOrder {
                damping,
                natural_frequency,
            } => carriage_dynamics(
                robot,
                heights,
                rates,
                setpoints,
                dt,
                damping,
                natural_frequency,
            ),
        }
    }
}

/// Where a controller expects the carriages one tick after a measured state: the plant's own
/// model of the drives, over the plant's tick. Its buffers are made in [`CarriagePrediction::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct CarriagePrediction {
    model: RailModel,
    dt: f64,
    heights: Vec<f64>,
    rates: Vec<f64>,
}

impl CarriagePrediction {
    /// For `robot`'s carriages following `model`, ticking every `dt` s.
    pub fn new(robot: &Robot, model: RailModel, dt: f64) -> Self {
        let n = robot.cable_count();
        Self {
            model,
            dt,
            heights: vec![0.0; n],
            rates: vec![0.0; n],
        }
    }

    /// The carriage heights one tick after carriages at `heights` moving at `rates`, following
    /// `setpoints` (m).
    pub fn after(
        &mut self,
        robot: &Robot,
        heights: &[f64],
        rates: &[f64],
        setpoints: &[f64],
    ) -> &[f64] {
        self.heights.copy_from_slice(heights);
        self.rates.copy_from_slice(rates);
        self.model.advance(
            robot,
            &mut self.heights,
            &mut self.rates,
            setpoints,
            self.dt,
        );
        &self.heights
    }
}

/// Ideal carriages after `dt` s: at their set-points, unless getting there takes more than
/// their speed or acceleration allows; a set-point farther away is approached as fast as they
/// do (whoever commanded it), with order and gap kept on each shared rail.
fn ideal_approach(robot: &Robot, z: &mut [f64], v: &mut [f64], setpoints: &[f64], dt: f64) {
    // Relative slack for rates that differ from a limit in the last bits (0.1 m in 0.1 s).
    let slack = 1.0 + 1e-9;
    let v_max = robot.actuators.carriage_max_speed * slack;
    let dv_max = robot.actuators.carriage_max_accel * dt * slack;
    let a_max = robot.actuators.carriage_max_accel * slack;
    let mut approached = false;
    for (i, ((height, rate), setpoint)) in z.iter_mut().zip(v.iter_mut()).zip(setpoints).enumerate()
    {
        let remaining = setpoint - *height;
        let wanted = remaining / dt;
        let reachable = wanted
            .clamp(*rate - dv_max, *rate + dv_max)
            .clamp(-v_max, v_max);
        if reachable == wanted {
            *height = *setpoint;
            *rate = wanted;
            continue;
        }
        // Approaching: no faster than it can still brake from before the set-point, within
        // the acceleration limit, and never past the rail's ends.
        let braking = (2.0 * a_max * remaining.abs()).sqrt().min(v_max);
        let approach = reachable
            .clamp(-braking, braking)
            .clamp(*rate - dv_max, *rate + dv_max);
        let limits = robot.cables[i].z_limits;
        *height = (*height + approach * dt).clamp(limits.min, limits.max);
        *rate = approach;
        approached = true;
    }
    if approached {
        keep_gaps(robot, z, v);
    }
}

/// Carriages after `dt` s of following `setpoints` as second-order systems
/// (`z'' = ωn²(u − z) − 2ζωn z'`), integrated in 1 ms steps (semi-implicit Euler) within the
/// robot's speed, acceleration and z limits, with order and gap kept on each shared rail.
/// Heights `z` and rates `v` are updated in place.
pub fn carriage_dynamics(
    robot: &Robot,
    z: &mut [f64],
    v: &mut [f64],
    setpoints: &[f64],
    dt: f64,
    damping: f64,
    omega: f64,
) {
    let (v_max, a_max) = (
        robot.actuators.carriage_max_speed,
        robot.actuators.carriage_max_accel,
    );
    let substeps = (dt / CARRIAGE_SUBSTEP_S).ceil().max(1.0) as usize;
    let h = dt / substeps as f64;
    for _ in 0..substeps {
        for i in 0..z.len() {
            let limits = robot.cables[i].z_limits;
            let accel = (omega * omega * (setpoints[i] - z[i]) - 2.0 * damping * omega * v[i])
                .clamp(-a_max, a_max);
            v[i] = (v[i] + accel * h).clamp(-v_max, v_max);
            z[i] += v[i] * h;
            if z[i] <= limits.min || z[i] >= limits.max {
                z[i] = z[i].clamp(limits.min, limits.max);
                v[i] = 0.0;
            }
        }
        keep_gaps(robot, z, v);
    }
}

/// Carriages on a shared rail that came closer than the minimum gap stop against each other,
/// centred where they met (pushed back inside an end stop).
fn keep_gaps(robot: &Robot, z: &mut [f64], v: &mut [f64]) {
    for rail in &robot.rails {
        for pair in rail.cables.windows(2) {
            let (lower, upper) = (pair[0], pair[1]);
            let gap = robot.actuators.carriage_min_gap;
            if z[upper] - z[lower] < gap {
                let middle = 0.5 * (z[upper] + z[lower]);
                z[lower] = middle - 0.5 * gap;
                z[upper] = middle + 0.5 * gap;
                v[lower] = v[lower].min(0.0);
                v[upper] = v[upper].max(0.0);
                let below = robot.cables[lower].z_limits.min - z[lower];
                let above = z[upper] - robot.cables[upper].z_limits.max;
                let shift = below.max(0.0) - above.max(0.0);
                z[lower] += shift;
                z[upper] += shift;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_robots::thesis;

    #[test]
    fn second_order_carriages_settle_within_limits_and_keep_their_gap() {
        let robot = thesis();
        let omega = 2.0 * std::f64::consts::PI * 2.0;
        let (mut z, mut v) = (robot.home_heights(), vec![0.0; 8]);
        let mut setpoints = robot.home_heights();
        setpoints[0] = 8.0; // cable_1 up 0.5 m
        let mut peak_speed: f64 = 0.0;
        let mut overshoot: f64 = 0.0;
        for _ in 0..40 {
            carriage_dynamics(&robot, &mut z, &mut v, &setpoints, 0.1, 0.7, omega);
            peak_speed = peak_speed.max(v[0].abs());
            overshoot = overshoot.max(z[0] - 8.0);
            robot.check_heights(&z).unwrap();
        }
        assert!((z[0] - 8.0).abs() < 1e-3, "settled: {}", z[0]);
        assert!(peak_speed <= robot.actuators.carriage_max_speed + 1e-12);
        // ζ = 0.7 overshoots by about 4.6 % of the step.
        assert!(
            overshoot > 0.0 && overshoot < 0.06 * 0.5,
            "overshoot {overshoot}"
        );
        // Drive cable_2's carriage (below cable_1's on the same rail) into cable_1's.
        setpoints[1] = 9.5;
        for _ in 0..40 {
            carriage_dynamics(&robot, &mut z, &mut v, &setpoints, 0.1, 0.7, omega);
            assert!(
                z[0] - z[1] >= robot.actuators.carriage_min_gap - 1e-9,
                "gap kept: {z:?}"
            );
            robot.check_heights(&z).unwrap();
        }
    }

    #[test]
    fn the_models_carry_the_robot_files_dynamics() {
        let robot = thesis();
        assert_eq!(
            RailModel::of(RailModelKind::Ideal, &robot),
            RailModel::Ideal
        );
        let RailModel::SecondOrder {
            damping,
            natural_frequency,
        } = RailModel::of(RailModelKind::SecondOrder, &robot)
        else {
            panic!("not second order");
        };
        assert_eq!(damping, 0.7);
        assert!((natural_frequency - 4.0 * std::f64::consts::PI).abs() < 1e-12);
        // Ideal: at the set-point, at the rate that takes it there in one tick.
        let mut setpoints = robot.home_heights();
        setpoints[0] -= 0.1;
        let (mut z, mut v) = (robot.home_heights(), vec![0.0; 8]);
        RailModel::Ideal.advance(&robot, &mut z, &mut v, &setpoints, 0.1);
        assert_eq!(z, setpoints);
        assert!((v[0] + 1.0).abs() < 1e-9 && v[1..].iter().all(|r| *r == 0.0));
    }

    /// Ideal carriages jump to a set-point within one tick's speed and acceleration, and
    /// approach one farther away within both: 1 m up from rest takes ten ticks of 0.1 s at
    /// 1 m/s, and a carriage driven into its neighbour stops at the gap.
    #[test]
    fn ideal_carriages_approach_a_far_set_point_within_their_limits() {
        let robot = thesis();
        let (mut z, mut v) = (robot.home_heights(), vec![0.0; 8]);
        let mut setpoints = robot.home_heights();
        setpoints[1] += 1.0; // cable_2's carriage, below cable_1's on the same rail
        let start = z[1];
        for k in 1..=10 {
            let before = (z[1], v[1]);
            RailModel::Ideal.advance(&robot, &mut z, &mut v, &setpoints, 0.1);
            assert!(
                v[1] <= robot.actuators.carriage_max_speed * (1.0 + 1e-9),
                "tick {k}"
            );
            assert!(
                (v[1] - before.1).abs() <= 10.0 * 0.1 * (1.0 + 1e-9),
                "tick {k}"
            );
            assert!(
                ((z[1] - start) - 0.1 * f64::from(k)).abs() < 1e-9,
                "tick {k}: {}",
                z[1]
            );
        }
        assert_eq!(z[1], setpoints[1], "there at the tenth tick, exactly");
        // Into cable_1's carriage (7.5 m): stopped 0.1 m below it, however far the set-point.
        setpoints[1] = 9.9;
        for _ in 0..40 {
            RailModel::Ideal.advance(&robot, &mut z, &mut v, &setpoints, 0.1);
            assert!(
                z[0] - z[1] >= robot.actuators.carriage_min_gap - 1e-9,
                "{z:?}"
            );
        }
    }

    /// At 1 kHz a carriage sent far away arrives without passing its set-point, even one at
    /// the end of its rail.
    #[test]
    fn ideal_carriages_brake_to_arrive() {
        let robot = thesis();
        let (mut z, mut v) = (robot.home_heights(), vec![0.0; 8]);
        let mut setpoints = robot.home_heights();
        setpoints[0] = robot.cables[0].z_limits.max; // cable_1's carriage, from 7.5 m to the top
        let mut highest: f64 = 0.0;
        for _ in 0..10_000 {
            RailModel::Ideal.advance(&robot, &mut z, &mut v, &setpoints, 1e-3);
            highest = highest.max(z[0]);
            robot.check_heights(&z).unwrap();
        }
        assert!(highest <= setpoints[0], "{highest}");
        assert!((z[0] - setpoints[0]).abs() < 1e-9, "arrived: {}", z[0]);
    }

    #[test]
    fn the_prediction_is_the_model_from_the_measured_state() {
        let robot = thesis();
        let model = RailModel::of(RailModelKind::SecondOrder, &robot);
        let mut prediction = CarriagePrediction::new(&robot, model, 0.1);
        let (heights, rates) = (robot.home_heights(), vec![0.05; 8]);
        let mut setpoints = robot.home_heights();
        setpoints[2] += 0.3;
        let predicted = prediction
            .after(&robot, &heights, &rates, &setpoints)
            .to_vec();
        let (mut z, mut v) = (heights.clone(), rates.clone());
        model.advance(&robot, &mut z, &mut v, &setpoints, 0.1);
        assert_eq!(predicted, z);
        assert!(
            predicted[2] > heights[2] && predicted[2] < setpoints[2],
            "lags"
        );
    }
}
