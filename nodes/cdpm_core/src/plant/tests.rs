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
    let mut plant = Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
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
    let mut plant = Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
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
    let mut plant = Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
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
    let mut plant = Plant::new(&robot, RailModel::Ideal, start(), &robot.home_heights()).unwrap();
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

#[test]
fn a_tracked_state_is_the_measured_one_and_one_out_of_limits_is_refused_and_not_taken() {
    let robot = thesis();
    let heights = robot.home_heights();
    let mut plant = Plant::new(&robot, RailModel::Ideal, start(), &heights).unwrap();
    let moved = Pose::from_xyz_rpy([3.6, 3.4, 4.1], [0.02, 0.0, -0.01]);
    let raised: Vec<f64> = heights.iter().map(|h| h - 0.1).collect();
    let lengths = CableGeometry::compute(&robot, &moved, &raised).lengths;
    plant.track(&lengths, &raised, &[0.0; 8], 1e-6).unwrap();
    let state = plant.state().clone();
    assert_eq!(state.lengths, lengths);
    assert_eq!(state.heights, raised);
    assert!(state.pose.distance_to(&moved) < 1e-9, "{:?}", state.pose);
    // Lengths that fit no pose: 5 cm more on one cable.
    let mut slack = lengths.clone();
    slack[0] += 0.05;
    let refused = |plant: &mut Plant, lengths: &[f64], heights: &[f64]| {
        plant.track(lengths, heights, &[0.0; 8], 1e-6).unwrap_err()
    };
    assert!(
        refused(&mut plant, &slack, &raised).starts_with("the lengths fit no pose"),
        "{}",
        refused(&mut plant, &slack, &raised)
    );
    // A carriage below its rail's end.
    let mut low = raised.clone();
    low[3] = robot.cables[3].z_limits.min - 1.0;
    let below = refused(&mut plant, &lengths, &low);
    assert!(below.contains("outside z_limits"), "{below}");
    // Outside the workspace box.
    let outside = Pose::from_xyz_rpy([3.5, 3.5, robot.workspace_box.max.z + 0.2], [0.0; 3]);
    let far = CableGeometry::compute(&robot, &outside, &raised).lengths;
    let away = refused(&mut plant, &far, &raised);
    assert!(away.ends_with("outside the workspace box"), "{away}");
    let mut nan = lengths.clone();
    nan[2] = f64::NAN;
    assert_eq!(
        refused(&mut plant, &nan, &raised),
        format!("{} is NaN m long", robot.cables[2].name)
    );
    assert_eq!(plant.state(), &state, "nothing refused was taken");
}
