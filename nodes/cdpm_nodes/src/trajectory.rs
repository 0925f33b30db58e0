//! `cdpm_trajectory`: the commanded pose of each tick, from a trajectory file played on the
//! run's clock, or an operator's latest `target_pose`.
//!
//! `motion_hold` pauses the motion by time scaling (thesis 5.3): trajectory time advances at a
//! speed factor s ∈ [0, 1] that falls to 0 while held and returns to 1 after, changing by at most
//! `max_speed_change_per_s` per second, so the path is always the file's and only the timing
//! changes. When the plant holds (`plant_hold`: a stale command, an e-stop, an infeasible
//! state), the node commands the pose of the tick the platform stands at, the one command that
//! moves a held plant again, until the plant moves; a played file then goes on from that point
//! of it, so the platform resumes along its path.

use std::collections::{BTreeMap, VecDeque};

use cdpm_core::Pose;
use cdpm_core::trajectory::Trajectory;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::MotionHold;
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::RosNode;
use cdpm_ros::diagnostics::Level;
use cdpm_ros::logging::NodeLog;
use cdpm_ros::names;
use cdpm_ros::params::{NodeConfig, ParamError, ParamSpec, ParamValue, Parameters};
use futures::StreamExt;

use crate::stamp;

/// Plays a trajectory on trajectory time, which runs behind the clock while held.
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
pub(crate) struct TickHistory<T>(VecDeque<(i64, T)>);

impl<T> Default for TickHistory<T> {
    fn default() -> Self {
        Self(VecDeque::new())
    }
}

impl<T> TickHistory<T> {
    /// Keeps `value` for tick `tick_ns`, forgetting ticks older than the history.
    pub(crate) fn push(&mut self, tick_ns: i64, value: T) {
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
    pub(crate) fn back_to(&mut self, tick_ns: i64) -> Option<&T> {
        let kept = self.0.partition_point(|(tick, _)| *tick <= tick_ns);
        if kept == 0 {
            return None;
        }
        self.0.truncate(kept);
        self.0.back().map(|(_, value)| value)
    }
}

/// How far back the player can rewind to where a holding plant stands, ns of clock: well past
/// the plant's `command_timeout_s` (0.5 s) and the time a hold takes to be heard.
pub(crate) const HISTORY_NS: i64 = 10_000_000_000;

/// How near the file a pose must be to be located on it: a commanded pose is on it to rounding.
const LOCATE_TOLERANCE: f64 = 1e-6;

impl Player {
    /// A player for `trajectory`; `max_speed_change` (1/s, > 0) bounds the deceleration.
    pub fn new(trajectory: &Trajectory, max_speed_change: f64) -> Self {
        let samples = trajectory
            .samples
            .iter()
            .map(|s| (stamp::nanos(s.t), s.pose))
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

    /// Back to where the player was at clock `tick_ns` (the tick whose command a holding plant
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

    /// The commanded pose at clock `tick_ns`, with `hold` as the latest `motion_hold`.
    pub fn tick(&mut self, tick_ns: i64, hold: bool) -> Pose {
        if let Some(last) = self.last_tick_ns {
            let dt_ns = (tick_ns - last).max(0);
            let dt = dt_ns as f64 / 1e9;
            let target = if hold { 0.0 } else { 1.0 };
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
    pub(crate) fn locate(
        &self,
        pose: &Pose,
        expected_ns: i64,
        from_ns: i64,
        to_ns: i64,
    ) -> Option<i64> {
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
    pub(crate) fn pose_at(&self, t_ns: i64) -> Pose {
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

/// An operator's `target_pose` stream, filtered: a target is commanded only while fresh, and
/// never one older than a target already taken. Times are the graph's (tick stamps).
///
/// A stamped target is ordered and aged by its stamp, which must be on the graph's clock (a
/// publisher on `/clock` with `use_sim_time`); a duplicate or one that arrives after a newer
/// one (reordered, or replayed by a relay) is ignored. An unstamped target (stamp zero, as
/// `ros2 topic pub` sends) ages from its arrival, and so does one stamped ahead of the graph's
/// clock (another clock: its stamps still order it). Once the newest target is older than the
/// timeout, the last commanded pose stands until a fresh one comes.
#[derive(Debug, Clone)]
pub struct OperatorTarget {
    timeout_ns: i64,
    /// The newest target: pose and the graph time its age counts from.
    newest: Option<(Pose, i64)>,
    newest_stamp: Option<Time>,
    commanded: Pose,
    ignored: u64,
}

/// What a tick commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// The newest target, fresh.
    Target(Pose),
    /// No fresh target: the last commanded pose (or the initial one), with the newest target's
    /// age in s if there is one.
    Stand(Pose, Option<f64>),
}

impl Command {
    /// The pose commanded.
    pub fn pose(&self) -> Pose {
        match *self {
            Self::Target(pose) | Self::Stand(pose, _) => pose,
        }
    }
}

impl OperatorTarget {
    /// Commands `initial` until a target comes; targets older than `timeout_s` are stale.
    pub fn new(initial: Pose, timeout_s: f64) -> Self {
        Self {
            timeout_ns: stamp::nanos(timeout_s),
            newest: None,
            newest_stamp: None,
            commanded: initial,
            ignored: 0,
        }
    }

    /// Changes the timeout (a live parameter).
    pub fn set_timeout(&mut self, timeout_s: f64) {
        self.timeout_ns = stamp::nanos(timeout_s);
    }

    /// Takes a target stamped `stamp` that arrived when the graph's clock was at `now` (the
    /// newest tick seen); false if it is ignored as a duplicate or older than one taken.
    pub fn receive(&mut self, pose: Pose, stamp: Time, now: Time) -> bool {
        let since = if stamp == Time::default() {
            now.to_nanos()
        } else {
            if self.newest_stamp.is_some_and(|newest| stamp <= newest) {
                self.ignored += 1;
                return false;
            }
            self.newest_stamp = Some(stamp);
            // Ahead of the graph's clock: not on it, so its age counts from its arrival.
            stamp.to_nanos().min(now.to_nanos())
        };
        self.newest = Some((pose, since));
        true
    }

    /// The command of the tick stamped `tick`.
    pub fn tick(&mut self, tick: Time) -> Command {
        match self.newest {
            Some((pose, since)) if tick.to_nanos() - since <= self.timeout_ns => {
                self.commanded = pose;
                Command::Target(pose)
            }
            Some((_, since)) => {
                Command::Stand(self.commanded, Some((tick.to_nanos() - since) as f64 / 1e9))
            }
            None => Command::Stand(self.commanded, None),
        }
    }

    /// Targets ignored as duplicates or out of order.
    pub fn ignored(&self) -> u64 {
        self.ignored
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn at(x: f64) -> Pose {
        Pose::from_xyz_rpy([x, 3.5, 4.0], [0.0; 3])
    }

    fn ms(t: i64) -> Time {
        Time::from_nanos(t * 1_000_000)
    }

    #[test]
    fn a_stamped_target_is_commanded_while_fresh_then_the_pose_stands() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        assert_eq!(target.tick(ms(0)), Command::Stand(at(3.0), None));
        assert!(target.receive(at(3.1), ms(100), ms(100)));
        assert_eq!(target.tick(ms(100)), Command::Target(at(3.1)));
        assert_eq!(
            target.tick(ms(400)),
            Command::Target(at(3.1)),
            "0.3 s old: fresh"
        );
        assert_eq!(target.tick(ms(500)), Command::Stand(at(3.1), Some(0.4)));
    }

    #[test]
    fn a_target_delayed_past_the_timeout_is_never_commanded() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        // Stamped at 0.1 s, it arrives at 0.6 s: it goes straight to stale.
        assert!(target.receive(at(3.1), ms(100), ms(600)));
        assert_eq!(target.tick(ms(600)), Command::Stand(at(3.0), Some(0.5)));
    }

    #[test]
    fn duplicates_and_reordered_targets_are_ignored() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        assert!(target.receive(at(3.2), ms(200), ms(200)));
        assert!(!target.receive(at(3.2), ms(200), ms(200)), "duplicate");
        assert!(
            !target.receive(at(3.1), ms(100), ms(250)),
            "older than one taken"
        );
        assert_eq!(target.tick(ms(300)), Command::Target(at(3.2)));
        assert_eq!(target.ignored(), 2);
    }

    #[test]
    fn unstamped_and_foreign_clock_targets_age_from_their_arrival() {
        let mut target = OperatorTarget::new(at(3.0), 0.3);
        assert!(target.receive(at(3.1), Time::default(), ms(1000)));
        assert_eq!(target.tick(ms(1300)), Command::Target(at(3.1)));
        assert_eq!(target.tick(ms(1400)), Command::Stand(at(3.1), Some(0.4)));
        // A wall-clock stamp, far ahead of the graph's: fresh from its arrival, and ordered.
        let wall = Time::from_nanos(1_797_000_000_000_000_000);
        assert!(target.receive(at(3.2), wall, ms(1500)));
        assert_eq!(target.tick(ms(1700)), Command::Target(at(3.2)));
        assert!(!target.receive(at(3.3), Time::from_nanos(wall.to_nanos() - 1), ms(1700)));
        assert_eq!(target.tick(ms(1900)), Command::Stand(at(3.2), Some(0.4)));
    }

    fn wait(previous: Option<i64>, newest_ms: i64) -> HoldWait {
        HoldWait {
            previous: previous.map(ms),
            wait: true,
            newest_tick: ms(newest_ms),
            timeout_ns: 500_000_000,
            // As in a realtime run: the tick has waited as long as the later ones took.
            waited: std::time::Duration::from_millis(newest_ms.unsigned_abs()),
        }
    }

    #[test]
    fn a_tick_waits_for_the_previous_ticks_motion_hold_and_follows_it() {
        let mut seen = BTreeMap::new();
        assert_eq!(wait(None, 0).decide(ms(0), &seen), Some(Motion::Move));
        // Lockstep: the plant waits for this tick, no newer tick comes, the wait lasts.
        assert_eq!(wait(Some(0), 1).decide(ms(1), &seen), None);
        // At 1 Hz too: a period longer than the timeout is no reason to give up.
        assert_eq!(wait(Some(0), 1000).decide(ms(1000), &seen), None);
        seen.insert(ms(0), true);
        assert_eq!(wait(Some(0), 1).decide(ms(1), &seen), Some(Motion::Hold));
        seen.insert(ms(0), false);
        assert_eq!(wait(Some(0), 1).decide(ms(1), &seen), Some(Motion::Move));
    }

    #[test]
    fn a_lost_motion_hold_counts_as_a_hold_once_ticks_past_the_timeout_wait() {
        let seen = BTreeMap::new();
        // Realtime: ticks keep coming; 0.5 s of them is not yet past the timeout.
        assert_eq!(wait(Some(0), 501).decide(ms(1), &seen), None);
        assert_eq!(
            wait(Some(0), 502).decide(ms(1), &seen),
            Some(Motion::NeverCame(ms(0)))
        );
        let unawaited = HoldWait {
            wait: false,
            ..wait(Some(0), 1)
        };
        assert_eq!(unawaited.decide(ms(1), &seen), Some(Motion::Move));
        // A restarted node gets the history of ticks all at once: however far the newest is,
        // a tick that only just came waits for the history of motion_hold.
        let replayed = HoldWait {
            waited: std::time::Duration::from_millis(3),
            ..wait(Some(0), 20_000)
        };
        assert_eq!(replayed.decide(ms(1), &seen), None);
    }

    fn circular() -> Trajectory {
        Trajectory::load(crate::test_files::repo("params/trajectories/circular.csv")).unwrap()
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

    fn plant_hold(tick: i64, hold: bool) -> MotionHold {
        MotionHold {
            header: Header::new(Time::from_nanos(tick * 100_000_000), ""),
            hold,
            reason: if hold {
                "holding: estop".into()
            } else {
                String::new()
            },
        }
    }

    /// Ticks `ticks` of `player` through `holds`, as the node does: the poses commanded.
    fn play(holds: &mut PlantHolds, player: &mut Player, ticks: std::ops::Range<i64>) -> Vec<Pose> {
        let log = NodeLog::new(
            "test",
            cdpm_ros::args::LogLevel::Error,
            false,
            None,
            Default::default(),
        );
        ticks
            .map(|k| {
                let stamp = Time::from_nanos(k * 100_000_000);
                let held = holds.holds(stamp, Some(&mut *player), &log);
                holds.command(stamp, player.tick(stamp.to_nanos(), held))
            })
            .collect()
    }

    #[test]
    fn while_the_plant_holds_the_pose_it_stands_at_is_commanded_then_the_file_goes_on() {
        let trajectory = circular();
        let mut player = Player::new(&trajectory, 2.0);
        let mut holds = PlantHolds::default();
        let before = play(&mut holds, &mut player, 0..12);
        // The plant stands where tick 6 put it; the trajectory hears it at tick 12.
        holds.heard(&plant_hold(6, true));
        let held = play(&mut holds, &mut player, 12..16);
        assert!(held.iter().all(|pose| *pose == before[6]), "{held:?}");
        holds.heard(&plant_hold(16, false));
        let resumed = play(&mut holds, &mut player, 16..18);
        // From tick 6's point of the file, speeding up from a stop.
        assert!((player.file_time_s() - 0.6) > 0.0 && player.file_time_s() < 0.7);
        assert_ne!(resumed[1], before[6]);
    }

    #[test]
    fn a_node_started_while_the_plant_holds_replays_the_ticks_up_to_it_and_stands_there() {
        let trajectory = circular();
        let mut original = Player::new(&trajectory, 2.0);
        let commanded = play(&mut PlantHolds::default(), &mut original, 0..8);
        // Restarted: the latched plant_hold comes first, then joint_states' history.
        let mut player = Player::new(&trajectory, 2.0);
        let mut holds = PlantHolds::default();
        holds.heard(&plant_hold(6, true));
        let replayed = play(&mut holds, &mut player, 0..7);
        assert_eq!(
            replayed,
            commanded[..7],
            "the ticks up to the hold, as before"
        );
        let held = play(&mut holds, &mut player, 7..10);
        assert!(held.iter().all(|pose| *pose == commanded[6]));
    }

    #[test]
    fn rewound_to_where_a_holding_plant_stands_the_player_resumes_from_there() {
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
        let after = player.pose_at(stamp::nanos(2.0) + 10_000_000);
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

    #[test]
    fn a_hold_slows_to_a_stop_on_the_same_path_and_resumes() {
        let trajectory = circular();
        let mut player = Player::new(&trajectory, 2.0);
        let mut previous_speed = 1.0;
        let mut poses = Vec::new();
        for k in 0..60_i64 {
            let hold = (10..30).contains(&k);
            poses.push(player.tick(k * 100_000_000, hold));
            // Deceleration bounded: at most 2/s × 0.1 s per tick.
            assert!((player.speed() - previous_speed).abs() <= 0.2 + 1e-12);
            previous_speed = player.speed();
        }
        assert_eq!(poses[28], poses[29], "stopped while held");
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

/// Parameters of `cdpm_trajectory`.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryConfig {
    /// Trajectory CSV (`t,x,y,z,roll,pitch,yaw`); empty: forward `target_pose` instead.
    pub trajectory_file: String,
    /// Pose commanded before an operator's first `target_pose` (x, y, z m, roll, pitch, yaw rad).
    pub initial_pose: Pose,
    /// Largest change of the speed factor per second while holding or resuming (1/s).
    pub max_speed_change_per_s: f64,
    /// Wait for `motion_hold(k−1)` before commanding tick k (lockstep with a reconfiguration node).
    pub wait_for_motion_hold: bool,
    /// A `motion_hold(k−1)` still missing once ticks this much later wait (s; only a realtime
    /// plant ticks on without commands) counts as a hold, so a lost one cannot stall the run.
    pub motion_hold_timeout_s: f64,
    /// A `target_pose` older than this (s) is not commanded; the last pose stands.
    pub target_timeout_s: f64,
    /// World frame.
    pub frame_id: String,
}

impl Default for TrajectoryConfig {
    fn default() -> Self {
        Self {
            trajectory_file: String::new(),
            initial_pose: Pose::from_xyz_rpy([3.5, 3.5, 4.0], [0.0; 3]),
            max_speed_change_per_s: 2.0,
            wait_for_motion_hold: true,
            motion_hold_timeout_s: 0.5,
            target_timeout_s: 0.5,
            frame_id: "world".into(),
        }
    }
}

impl NodeConfig for TrajectoryConfig {
    fn declare(&self) -> Vec<ParamSpec> {
        vec![
            ParamSpec::new(
                "trajectory_file",
                ParamValue::String(self.trajectory_file.clone()),
                "trajectory CSV to play; empty: forward target_pose",
            ),
            ParamSpec::new(
                "initial_pose",
                ParamValue::DoubleArray(crate::pose_values(&self.initial_pose)),
                "pose before the first target_pose: x, y, z (m), roll, pitch, yaw (rad)",
            )
            .double_range(-1e7, 1e7),
            ParamSpec::new(
                "max_speed_change_per_s",
                ParamValue::Double(self.max_speed_change_per_s),
                "bound on the time-scaling deceleration, 1/s",
            )
            .double_range(0.01, 1000.0)
            .live(),
            ParamSpec::new(
                "wait_for_motion_hold",
                ParamValue::Bool(self.wait_for_motion_hold),
                "wait for motion_hold(k-1) before commanding tick k",
            ),
            ParamSpec::new(
                "motion_hold_timeout_s",
                ParamValue::Double(self.motion_hold_timeout_s),
                "a motion_hold(k-1) still missing when a tick this much later waits counts as a hold, s",
            )
            .double_range(0.001, 3600.0),
            ParamSpec::new(
                "target_timeout_s",
                ParamValue::Double(self.target_timeout_s),
                "a target_pose older than this (by its stamp on the graph's clock, else since it came) is not commanded, s",
            )
            .double_range(0.001, 3600.0)
            .live(),
            crate::frame_id_spec(&self.frame_id),
        ]
    }

    fn from_parameters(p: &Parameters) -> Result<Self, ParamError> {
        Ok(Self {
            trajectory_file: p.string("trajectory_file")?,
            initial_pose: crate::pose_param(p, "initial_pose")?,
            max_speed_change_per_s: p.double("max_speed_change_per_s")?,
            wait_for_motion_hold: p.bool("wait_for_motion_hold")?,
            motion_hold_timeout_s: p.double("motion_hold_timeout_s")?,
            target_timeout_s: p.double("target_timeout_s")?,
            frame_id: p.string("frame_id")?,
        })
    }
}

/// Where commanded poses come from.
enum Source {
    File(Player),
    Operator(OperatorTarget),
}

/// What the previous tick's `motion_hold` says for the next command.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    Move,
    Hold,
    /// The `motion_hold` of this tick never came: held, to be safe.
    NeverCame(Time),
}

/// How a tick waits for the previous tick's `motion_hold`.
struct HoldWait {
    /// The tick last commanded.
    previous: Option<Time>,
    /// Whether to wait for it at all (`wait_for_motion_hold`).
    wait: bool,
    /// The newest tick seen.
    newest_tick: Time,
    /// How much newer than the waiting tick the newest must be, and how long it must have
    /// waited, before the wait is given up.
    timeout_ns: i64,
    /// How long the waiting tick has waited since it arrived.
    waited: std::time::Duration,
}

impl HoldWait {
    /// The decision for tick `stamp`, or `None` while its `motion_hold` is still awaited. A
    /// lost sample cannot stall a realtime run: once ticks more than the timeout later have
    /// come and the tick has waited that long, the missing one counts as a hold. In lockstep
    /// the plant waits for this tick's command, no later tick comes, and so the wait never
    /// gives up; a restarted node, handed the history of ticks all at once, waits for the
    /// history of `motion_hold` too.
    fn decide(&self, stamp: Time, holds_seen: &BTreeMap<Time, bool>) -> Option<Motion> {
        let Some(previous) = self.previous else {
            return Some(Motion::Move);
        };
        let hold = match holds_seen.get(&previous) {
            Some(true) => Motion::Hold,
            Some(false) => Motion::Move,
            None if !self.wait => Motion::Move,
            None if self.newest_tick.to_nanos() - stamp.to_nanos() > self.timeout_ns
                && self.waited.as_nanos() > self.timeout_ns.unsigned_abs().into() =>
            {
                Motion::NeverCame(previous)
            }
            None => return None,
        };
        Some(hold)
    }
}

/// What the trajectory does about the plant's holds (`plant_hold`): from the tick after the one
/// the platform stands at, it commands that tick's pose, the one command that moves a held
/// plant again, and a played file goes back to there. A node started while the plant holds
/// (restarted) first replays the ticks up to it from the transient-local history, as its
/// predecessor commanded them, and so finds the same pose.
#[derive(Debug, Default)]
struct PlantHolds {
    /// The tick a holding plant stands at, and why it holds.
    holding_at: Option<(Time, String)>,
    /// The pose commanded at that tick, once the ticks up to it are commanded (`Some(None)`:
    /// older than the history kept).
    standing: Option<Option<Pose>>,
    /// The poses commanded.
    commanded: TickHistory<Pose>,
}

impl PlantHolds {
    /// A `plant_hold` message.
    fn heard(&mut self, message: &MotionHold) {
        self.holding_at = message
            .hold
            .then(|| (message.header.stamp, message.reason.clone()));
        self.standing = None;
    }

    /// Whether tick `stamp` is held by the plant; on the first such tick, `player` (a file
    /// being played) goes back to where the platform stands.
    fn holds(&mut self, stamp: Time, player: Option<&mut Player>, log: &NodeLog) -> bool {
        let Some((at, reason)) = &self.holding_at else {
            return false;
        };
        if stamp <= *at {
            return false; // a tick from before the hold, replayed
        }
        if self.standing.is_none() {
            let standing = self.commanded.back_to(at.to_nanos()).copied();
            if let Some(player) = player {
                player.rewind_to(at.to_nanos());
            }
            let tick_s = stamp::seconds(*at);
            log.warn(match standing {
                Some(_) => format!("plant {reason}: pausing at the pose of tick {tick_s} s, where the platform stands"),
                None => format!("plant {reason}: pausing; tick {tick_s} s, where the platform stands, is older than the poses kept"),
            });
            self.standing = Some(standing);
        }
        true
    }

    /// The pose to command at tick `stamp` for `pose` from the source: where the platform
    /// stands while the plant holds.
    fn command(&mut self, stamp: Time, pose: Pose) -> Pose {
        let pose = match (&self.holding_at, self.standing) {
            (Some((at, _)), Some(Some(standing))) if stamp > *at => standing,
            _ => pose,
        };
        self.commanded.push(stamp.to_nanos(), pose);
        pose
    }
}

/// Runs the node: one `pose_cmd` per `joint_states` tick.
pub async fn serve(node: &mut RosNode<TrajectoryConfig>) -> Result<(), String> {
    let config = node.config();
    let log = node.log().clone();
    let mut source = if config.trajectory_file.is_empty() {
        Source::Operator(OperatorTarget::new(
            config.initial_pose,
            config.target_timeout_s,
        ))
    } else {
        let trajectory = Trajectory::load(&config.trajectory_file).map_err(|e| e.to_string())?;
        Source::File(Player::new(&trajectory, config.max_speed_change_per_s))
    };
    let pose_cmd = node.publisher::<PoseStamped>(&names::POSE_CMD)?;
    node.publishers_ready().await?;
    let states = node.subscription::<JointState>(&names::JOINT_STATES)?;
    let holds = node.subscription::<MotionHold>(&names::MOTION_HOLD)?;
    let plant_holds = node.subscription::<MotionHold>(&names::PLANT_HOLD)?;
    let targets = node.subscription::<PoseStamped>(&names::TARGET_POSE)?;
    let mut ticks = std::pin::pin!(states.async_stream());
    let mut hold_stream = std::pin::pin!(holds.async_stream());
    let mut plant_hold_stream = std::pin::pin!(plant_holds.async_stream());
    let mut plant_holds = PlantHolds::default();
    let mut target_stream = std::pin::pin!(targets.async_stream());
    // Ticks to command, with when they came.
    let mut waiting: VecDeque<(Time, std::time::Instant)> = VecDeque::new();
    let mut holds_seen: BTreeMap<Time, bool> = BTreeMap::new();
    let mut last_tick: Option<Time> = None;
    let updates = node.config_updates();
    let hold_timeout_ns = stamp::nanos(config.motion_hold_timeout_s);
    // The newest tick seen: the graph's clock as this node knows it.
    let mut newest_tick = Time::default();
    let mut refused_targets = 0_u64;
    let mut stale_ticks = 0_u64;
    loop {
        futures::select! {
            state = ticks.next() => match state {
                Some(Ok((state, _))) => {
                    newest_tick = newest_tick.max(state.header.stamp);
                    waiting.push_back((state.header.stamp, std::time::Instant::now()));
                }
                Some(Err(e)) => log.warn(format!("joint_states: dropped a sample that does not decode: {e}")),
                None => return Ok(()),
            },
            hold = hold_stream.next() => match hold {
                Some(Ok((hold, _))) => {
                    holds_seen.insert(hold.header.stamp, hold.hold);
                }
                Some(Err(e)) => log.warn(format!("motion_hold: dropped a sample that does not decode: {e}")),
                None => return Ok(()),
            },
            hold = plant_hold_stream.next() => match hold {
                Some(Ok((hold, _))) => plant_holds.heard(&hold),
                Some(Err(e)) => log.warn(format!("plant_hold: dropped a sample that does not decode: {e}")),
                None => return Ok(()),
            },
            target = target_stream.next() => match target {
                Some(Ok((target, _))) => match (&mut source, crate::pose_from_msg(&target.pose)) {
                    (Source::Operator(operator), Ok(pose)) => {
                        operator.receive(pose, target.header.stamp, newest_tick);
                    }
                    (Source::Operator(_), Err(e)) => {
                        refused_targets += 1;
                        log.warn(format!("target_pose refused: {e}"));
                    }
                    (Source::File(_), _) => log.warn("target_pose ignored: playing a trajectory file"),
                },
                Some(Err(e)) => log.warn(format!("target_pose: dropped a sample that does not decode: {e}")),
                None => return Ok(()),
            },
        }
        // Command every tick whose previous tick's motion_hold is in (or not awaited).
        while let Some(&(stamp, came)) = waiting.front() {
            let awaited = HoldWait {
                previous: last_tick,
                wait: config.wait_for_motion_hold,
                newest_tick,
                timeout_ns: hold_timeout_ns,
                waited: came.elapsed(),
            };
            let asked = match awaited.decide(stamp, &holds_seen) {
                Some(Motion::Move) => false,
                Some(Motion::Hold) => true,
                Some(Motion::NeverCame(previous)) => {
                    log.warn(format!(
                        "motion_hold for {} s never came; holding",
                        stamp::seconds(previous)
                    ));
                    true
                }
                None => break,
            };
            waiting.pop_front();
            if last_tick.is_some_and(|previous| stamp <= previous) {
                continue; // a repeated or stale tick
            }
            let player = match &mut source {
                Source::File(player) => Some(player),
                Source::Operator(_) => None,
            };
            let plant_holding = plant_holds.holds(stamp, player, &log);
            let hold = asked || plant_holding;
            holds_seen = holds_seen.split_off(&stamp);
            let mut last_command = None;
            let pose = match &mut source {
                Source::File(player) => player.tick(stamp.to_nanos(), hold),
                Source::Operator(operator) => {
                    operator.set_timeout(updates.borrow().target_timeout_s);
                    let command = operator.tick(stamp);
                    if let Command::Stand(_, Some(_)) = command {
                        stale_ticks += 1;
                    }
                    last_command = Some(command);
                    command.pose()
                }
            };
            let pose = plant_holds.command(stamp, pose);
            last_tick = Some(stamp);
            let message = PoseStamped {
                header: Header::new(stamp, config.frame_id.clone()),
                pose: crate::pose_to_msg(&pose),
            };
            crate::publish(&pose_cmd, "pose_cmd", message, &log);
            let (message, values) = match &source {
                Source::File(player) => (
                    if player.finished() {
                        "trajectory finished".to_owned()
                    } else {
                        format!("playing at speed {:.2}", player.speed())
                    },
                    vec![
                        KeyValue::new("speed", player.speed()),
                        KeyValue::new("file_time_s", player.file_time_s()),
                        KeyValue::new("held", hold),
                        KeyValue::new("plant_holding", plant_holding),
                    ],
                ),
                Source::Operator(operator) => (
                    match last_command {
                        Some(Command::Stand(_, Some(age_s))) => {
                            format!("target_pose {age_s:.3} s old: standing")
                        }
                        Some(Command::Stand(_, None)) => "no target_pose yet".to_owned(),
                        _ => "forwarding target_pose".to_owned(),
                    },
                    vec![
                        KeyValue::new("refused_targets", refused_targets),
                        KeyValue::new("ignored_targets", operator.ignored()),
                        KeyValue::new("stale_ticks", stale_ticks),
                    ],
                ),
            };
            let level = match last_command {
                Some(Command::Stand(_, Some(_))) => Level::Warn,
                _ => Level::Ok,
            };
            node.diagnostics().update(level, message, values);
        }
    }
}
