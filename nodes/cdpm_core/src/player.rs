//! Plays a trajectory on trajectory time, which runs behind the clock while the motion pauses.
//!
//! A pause time-scales the motion (thesis 5.3): trajectory time advances at a speed factor
//! s ∈ [0, 1] that falls to 0 while paused and returns to 1 after, changing by at most
//! `max_speed_change` per second, so the path is always the file's and only the timing changes.
//! The player keeps where it was for the ticks of the last [`HISTORY_NS`], so it can go back to
//! where a stopped plant stands and resume along the path from there.

use std::collections::VecDeque;

use crate::Pose;
use crate::trajectory::Trajectory;

/// Plays a trajectory on trajectory time, which runs behind the clock while paused.
#[derive(Debug, Clone)]
pub struct Player {
    /// Sample times, ns, and poses.
    samples: Vec<(i64, Pose)>,
    /// Trajectory time, ns since the first sample.
    progress_ns: i64,
    /// Speed factor s.
    speed: f64,
    /// Largest change of s per second (1/s).
    max_speed_change: f64,
    /// Clock of the previous tick, ns.
    last_tick_ns: Option<i64>,
    /// Trajectory time (progress, ns) of the ticks of the last [`HISTORY_NS`].
    history: TickHistory<i64>,
}

/// Something per tick, for the ticks of the last [`HISTORY_NS`] (clock, ns).
#[derive(Debug, Clone)]
pub struct TickHistory<T>(VecDeque<(i64, T)>);

impl<T> Default for TickHistory<T> {
    fn default() -> Self {
        Self(VecDeque::new())
    }
}

impl<T> TickHistory<T> {
    /// Keeps `value` for tick `tick_ns`, forgetting ticks older than the history.
    pub fn push(&mut self, tick_ns: i64, value: T) {
        self.0.push_back((tick_ns, value));
        while self
            .0
            .front()
            .is_some_and(|(tick, _)| *tick < tick_ns - HISTORY_NS)
        {
            self.0.pop_front();
        }
    }

    /// The value of tick `tick_ns` (or of the last tick before it), forgetting later ticks.
    pub fn back_to(&mut self, tick_ns: i64) -> Option<&T> {
        let kept = self.0.partition_point(|(tick, _)| *tick <= tick_ns);
        if kept == 0 {
            return None;
        }
        self.0.truncate(kept);
        self.0.back().map(|(_, value)| value)
    }
}

/// How far back the player can rewind to where a stopped plant stands, ns of clock: well past
/// the plant's `command_timeout_s` (0.5 s) and the time a stop takes to be heard.
pub const HISTORY_NS: i64 = 10_000_000_000;

/// How near the file a pose must be to be located on it: a commanded pose is on it to rounding.
const LOCATE_TOLERANCE: f64 = 1e-6;

impl Player {
    /// A player for `trajectory`; `max_speed_change` (1/s, > 0) bounds the deceleration.
    pub fn new(trajectory: &Trajectory, max_speed_change: f64) -> Self {
        let samples = trajectory
            .samples
            .iter()
            .map(|s| (crate::nanos(s.t), s.pose))
            .collect();
        Self {
            samples,
            progress_ns: 0,
            speed: 1.0,
            max_speed_change,
            last_tick_ns: None,
            history: TickHistory::default(),
        }
    }

    /// Back to where the player was at clock `tick_ns` (the tick whose command a stopped plant
    /// stands at), stopped: trajectory time resumes from there, so the platform goes on along
    /// its path. `false` when that tick is older than the history kept: the player only stops.
    pub fn rewind_to(&mut self, tick_ns: i64) -> bool {
        self.speed = 0.0;
        let Some(&progress_ns) = self.history.back_to(tick_ns) else {
            return false;
        };
        self.progress_ns = progress_ns;
        true
    }

    /// The commanded pose at clock `tick_ns`, paused if `pause` (the latest `motion_hold` asks
    /// it, or the plant is stopped).
    pub fn tick(&mut self, tick_ns: i64, pause: bool) -> Pose {
        if let Some(last) = self.last_tick_ns {
            let dt_ns = (tick_ns - last).max(0);
            let dt = dt_ns as f64 / 1e9;
            let target = if pause { 0.0 } else { 1.0 };
            // A platform that has not set off needs no slowing down: it waits where it is.
            if pause && self.progress_ns == 0 {
                self.speed = 0.0;
            }
            let change = (self.max_speed_change * dt).min((target - self.speed).abs());
            // Trajectory time advances at the mean speed over the tick.
            let before = self.speed;
            self.speed += change.copysign(target - self.speed);
            let advance = if before == 1.0 && self.speed == 1.0 {
                dt_ns // exact while unhindered: trajectory time equals the clock
            } else {
                (0.5 * (before + self.speed) * dt_ns as f64).round() as i64
            };
            self.progress_ns += advance;
        }
        self.last_tick_ns = Some(tick_ns);
        self.history.push(tick_ns, self.progress_ns);
        self.pose_at(self.samples[0].0 + self.progress_ns)
    }

    /// Bounds the change of the speed factor anew (1/s, > 0): a live parameter.
    pub fn set_max_speed_change(&mut self, max_speed_change: f64) {
        self.max_speed_change = max_speed_change;
    }

    /// Whether trajectory time has passed the last sample.
    pub fn finished(&self) -> bool {
        self.samples[0].0 + self.progress_ns >= self.samples[self.samples.len() - 1].0
    }

    /// The current speed factor.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Where the player is along the file: the file time of its last pose, s.
    pub fn file_time_s(&self) -> f64 {
        (self.samples[0].0 + self.progress_ns) as f64 / 1e9
    }

    /// The file time (ns) at which the file passes through `pose`, between `from_ns` and
    /// `to_ns`: `expected_ns` itself when the file's pose there is `pose`, else the nearest
    /// point of the path (position, and orientation at 1 m per radian), the one closest to
    /// `expected_ns` among equals; `None` when the path passes no nearer than 1e-6.
    pub fn locate(&self, pose: &Pose, expected_ns: i64, from_ns: i64, to_ns: i64) -> Option<i64> {
        if self.pose_at(expected_ns) == *pose {
            return Some(expected_ns);
        }
        // Only the segments around the window.
        let first = self
            .samples
            .partition_point(|(t, _)| *t < from_ns)
            .saturating_sub(1);
        let last = (self.samples.partition_point(|(t, _)| *t <= to_ns) + 1).min(self.samples.len());
        let mut best: Option<(f64, i64)> = None;
        for pair in self.samples[first..last].windows(2) {
            let ((t0, p0), (t1, p1)) = (pair[0], pair[1]);
            if t1 < from_ns || t0 > to_ns {
                continue;
            }
            let along = p1.position - p0.position;
            let turn = p0.orientation.angle_to(&p1.orientation);
            let fraction = if along.norm_squared() > 0.0 {
                (pose.position - p0.position).dot(&along) / along.norm_squared()
            } else if turn > 0.0 {
                p0.orientation.angle_to(&pose.orientation) / turn
            } else {
                0.0
            };
            let t = (t0 + ((t1 - t0) as f64 * fraction.clamp(0.0, 1.0)).round() as i64)
                .clamp(from_ns, to_ns);
            let off = self.pose_at(t).distance_to(pose);
            let better = best.is_none_or(|(best_off, best_t)| {
                off < best_off - LOCATE_TOLERANCE
                    || (off <= best_off + LOCATE_TOLERANCE
                        && (t - expected_ns).abs() < (best_t - expected_ns).abs())
            });
            if better {
                best = Some((off, t));
            }
        }
        best.filter(|(off, _)| *off < LOCATE_TOLERANCE)
            .map(|(_, t)| t)
    }

    /// The pose at trajectory time `t_ns`: a sample exactly when on one, otherwise linear in
    /// position and spherical-linear in orientation between the two around it; held at the ends.
    pub fn pose_at(&self, t_ns: i64) -> Pose {
        let after = self.samples.partition_point(|(t, _)| *t <= t_ns);
        if after == 0 {
            return self.samples[0].1;
        }
        let (t0, p0) = self.samples[after - 1];
        if t0 == t_ns || after == self.samples.len() {
            return p0;
        }
        let (t1, p1) = self.samples[after];
        let fraction = (t_ns - t0) as f64 / (t1 - t0) as f64;
        Pose {
            position: p0.position.lerp(&p1.position, fraction),
            orientation: p0.orientation.slerp(&p1.orientation, fraction),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn circular() -> Trajectory {
        Trajectory::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../params/trajectories/circular.csv"
        ))
        .unwrap()
    }

    #[test]
    fn unhindered_the_player_gives_the_file_samples_bit_for_bit() {
        let trajectory = circular();
        let mut player = Player::new(&trajectory, 2.0);
        for (k, sample) in trajectory.samples.iter().enumerate() {
            let pose = player.tick(k as i64 * 100_000_000, false);
            assert_eq!(pose, sample.pose, "tick {k}");
        }
        assert!(player.finished());
    }

    fn csv(text: &str) -> Trajectory {
        Trajectory::from_csv(text.as_bytes(), "test").unwrap()
    }

    #[test]
    fn a_played_pose_is_located_on_the_file_where_the_player_was() {
        let trajectory = circular();
        let mut player = Player::new(&trajectory, 2.0);
        let file = Player::new(&trajectory, 2.0);
        for k in 0..60_i64 {
            let pose = player.tick(k * 100_000_000, (10..30).contains(&k));
            let found = file
                .locate(&pose, k * 100_000_000, 0, k * 100_000_000)
                .unwrap();
            if k < 10 {
                assert_eq!(
                    found,
                    k * 100_000_000,
                    "unhindered: the tick's time, exactly"
                );
            }
            assert!(
                (found - player.progress_ns).abs() <= 2,
                "tick {k}: located at {found} ns, played at {} ns",
                player.progress_ns
            );
        }
        let off = Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]);
        assert_eq!(
            file.locate(&off, 0, i64::MIN, i64::MAX),
            None,
            "the circle's centre"
        );
    }

    #[test]
    fn a_path_that_comes_back_is_located_nearest_the_expected_time_and_turns_count() {
        let file = Player::new(
            &csv(
                "t,x,y,z,roll,pitch,yaw\n0,0,0,4,0,0,0\n1,1,0,4,0,0,0\n2,0,0,4,0,0,0\n3,0,0,4,0,0,1\n",
            ),
            1.0,
        );
        let half = Pose::from_xyz_rpy([0.5, 0.0, 4.0], [0.0; 3]);
        let s = 1_000_000_000;
        assert_eq!(
            file.locate(&half, s * 6 / 10, i64::MIN, i64::MAX),
            Some(s / 2)
        );
        assert_eq!(
            file.locate(&half, s * 14 / 10, i64::MIN, i64::MAX),
            Some(s * 3 / 2)
        );
        // Outside the window given, the nearer pass is not taken.
        assert_eq!(file.locate(&half, s * 6 / 10, s, 2 * s), Some(s * 3 / 2));
        // Turning on the spot: located by the angle.
        let turned = Pose::from_xyz_rpy([0.0, 0.0, 4.0], [0.0, 0.0, 0.25]);
        assert_eq!(file.locate(&turned, 2 * s, 2 * s, 3 * s), Some(s * 9 / 4));
    }

    #[test]
    fn rewound_to_where_a_stopped_plant_stands_the_player_resumes_from_there() {
        let trajectory = circular();
        let mut player = Player::new(&trajectory, 2.0);
        let tick = |k: i64| k * 100_000_000;
        for k in 0..30 {
            player.tick(tick(k), false);
        }
        // The plant stands where tick 20's command put it (the file's sample at 2 s).
        assert!(player.rewind_to(tick(20)));
        assert_eq!(player.speed(), 0.0);
        for k in 30..35 {
            assert_eq!(player.tick(tick(k), true), trajectory.samples[20].pose);
        }
        // It moves again: trajectory time goes on from 2 s, speeding up.
        let resumed = player.tick(tick(35), false);
        assert_ne!(resumed, trajectory.samples[20].pose);
        assert!(player.speed() > 0.0 && player.speed() < 1.0);
        let after = player.pose_at(crate::nanos(2.0) + 10_000_000);
        assert!(
            (resumed.position - after.position).norm() < 1e-9,
            "0.01 s of trajectory at mean speed 0.1"
        );
        // A tick older than the history kept: the player only stops.
        let mut long = Player::new(&trajectory, 2.0);
        for k in 0..150 {
            long.tick(tick(k), false);
        }
        let at = long.tick(tick(150), false);
        assert!(!long.rewind_to(tick(10)));
        assert_eq!(long.tick(tick(151), true), at);
    }

    /// Asked to wait before it has set off, the platform stays at the first sample (it is at
    /// rest: there is nothing to slow down), then sets off speeding up within the limit.
    #[test]
    fn a_wait_before_setting_off_keeps_the_platform_at_its_start() {
        let trajectory = circular();
        let mut player = Player::new(&trajectory, 2.0);
        let start = trajectory.samples[0].pose;
        assert_eq!(player.tick(0, false), start);
        for k in 1..5 {
            assert_eq!(player.tick(k * 100_000_000, true), start, "tick {k}");
            assert_eq!(player.speed(), 0.0);
        }
        player.tick(500_000_000, false);
        assert!((player.speed() - 0.2).abs() < 1e-12);
        assert!(
            (player.file_time_s() - 0.01).abs() < 1e-9,
            "half of 0.2 over 0.1 s"
        );
    }

    #[test]
    fn a_pause_slows_to_a_stop_on_the_same_path_and_resumes() {
        let trajectory = circular();
        let mut player = Player::new(&trajectory, 2.0);
        let mut previous_speed = 1.0;
        let mut poses = Vec::new();
        for k in 0..60_i64 {
            let pause = (10..30).contains(&k);
            poses.push(player.tick(k * 100_000_000, pause));
            // Deceleration bounded: at most 2/s × 0.1 s per tick.
            assert!((player.speed() - previous_speed).abs() <= 0.2 + 1e-12);
            previous_speed = player.speed();
        }
        assert_eq!(poses[28], poses[29], "stopped while paused");
        // Every pose lies on the circle of the file (radius and centre from its samples).
        let centre = trajectory
            .samples
            .iter()
            .map(|s| s.pose.position)
            .sum::<Vector3<f64>>()
            / trajectory.samples.len() as f64;
        let radius = (trajectory.samples[0].pose.position - centre).norm();
        for pose in &poses {
            let r = (pose.position - centre).norm();
            assert!(
                (r - radius).abs() < 2e-3 * radius,
                "off the path: r = {r}, R = {radius}"
            );
        }
        assert!(!player.finished());
    }
}
