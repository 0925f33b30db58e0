//! Where the commanded motion ahead comes from, for the predictive rule: the trajectory file
//! being played, looked along from where it passes through the commanded pose, or the commanded
//! velocity.

use cdpm_core::Pose;
use cdpm_core::player::{HISTORY_NS, Player};

/// Where the commanded motion ahead comes from.
#[derive(Debug, Clone)]
pub enum MotionAhead {
    /// The trajectory file being played, and where along it (file time) and when (tick time)
    /// the last commanded pose was, ns.
    File(Player, Option<(i64, i64)>),
    /// The commanded velocity: the last tick's time and pose.
    Velocity(Option<(f64, Pose)>),
}

impl MotionAhead {
    /// Looking along `player`'s file.
    pub fn file(player: Player) -> Self {
        Self::File(player, None)
    }

    /// The poses from `pose`, commanded at `t` (s), on: `count` of them, `spacing_s` apart.
    pub(crate) fn fill(
        &mut self,
        t: f64,
        pose: &Pose,
        count: usize,
        spacing_s: f64,
        out: &mut Vec<Pose>,
    ) {
        out.clear();
        out.push(*pose);
        match self {
            Self::File(player, last) => {
                // Where the file passes through this pose: unhindered, the tick time; after a
                // pause or a plant's rewind, behind it. Searched from where the last pose was,
                // back as far as the trajectory rewinds; first, over the whole file.
                let now = cdpm_core::nanos(t);
                let (expected, from, to) = match *last {
                    Some((at, when)) => {
                        let expected = at + (now - when).max(0);
                        (expected, at - HISTORY_NS, expected)
                    }
                    None => (now, i64::MIN, i64::MAX),
                };
                // Not near the last place (a clock that jumped): anywhere on the file.
                let at = player
                    .locate(pose, expected, from, to)
                    .or_else(|| player.locate(pose, expected, i64::MIN, i64::MAX))
                    .unwrap_or(expected);
                *last = Some((at, now));
                // In seconds and back, as the offline run reads the file: the same poses.
                let at_s = at as f64 / 1e9;
                out.extend(
                    (1..count)
                        .map(|k| player.pose_at(cdpm_core::nanos(at_s + k as f64 * spacing_s))),
                );
            }
            Self::Velocity(last) => {
                let velocity = match last {
                    Some((t0, p0)) if t > *t0 => (pose.position - p0.position) / (t - *t0),
                    _ => nalgebra::Vector3::zeros(),
                };
                out.extend((1..count).map(|k| Pose {
                    position: pose.position + velocity * (k as f64 * spacing_s),
                    orientation: pose.orientation,
                }));
                *last = Some((t, *pose));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_files::repo;
    use cdpm_core::trajectory::Trajectory;

    #[test]
    fn after_pauses_and_a_rewind_the_file_lookahead_starts_where_the_platform_is() {
        let trajectory = Trajectory::load(repo("params/trajectories/circular.csv")).unwrap();
        let file = Player::new(&trajectory, 1.0);
        let mut played = Player::new(&trajectory, 2.0);
        let mut motion = MotionAhead::file(file.clone());
        let mut ahead = Vec::new();
        let look = |at_s: f64| file.pose_at(cdpm_core::nanos(at_s));
        for k in 0..80_i64 {
            if k == 50 {
                // A plant held: the trajectory went back 1.5 s.
                assert!(played.rewind_to((k - 15) * 100_000_000));
            }
            let pose = played.tick(k * 100_000_000, (5..25).contains(&k));
            motion.fill(k as f64 * 0.1, &pose, 3, 0.5, &mut ahead);
            assert_eq!(ahead[0], pose);
            for (n, later) in ahead.iter().enumerate().skip(1) {
                let expected = look(played.file_time_s() + n as f64 * 0.5);
                assert!(
                    (later.position - expected.position).norm() < 1e-6,
                    "tick {k}, pose {n} ahead: {:?} instead of {:?}",
                    later.position,
                    expected.position
                );
            }
        }
        // The held ticks put the platform seconds behind the clock.
        assert!(played.file_time_s() < 7.9 - 2.0);
    }

    #[test]
    fn without_a_file_the_predictive_rule_looks_along_the_commanded_velocity() {
        let start = Pose::from_xyz_rpy([3.0, 3.5, 4.0], [0.0; 3]);
        let next = Pose::from_xyz_rpy([3.01, 3.5, 4.0], [0.0; 3]);
        let mut motion = MotionAhead::Velocity(None);
        let mut ahead = Vec::new();
        motion.fill(0.0, &start, 3, 0.5, &mut ahead);
        assert_eq!(ahead, vec![start; 3], "no velocity known yet");
        motion.fill(0.1, &next, 3, 0.5, &mut ahead);
        // 0.1 m/s along x, 0.5 s apart.
        assert!((ahead[2].position.x - 3.11).abs() < 1e-12);
        assert_eq!(ahead[2].position.y, 3.5);
    }
}
