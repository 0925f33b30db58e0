//! The collision monitor on DDS: `pose_cmd(k)` and `joint_states(k)` in, with the skeletons of
//! the tracker `skeleton_input` names; `clearance(k)` and `skeletons` out.

use std::collections::VecDeque;
use std::time::Duration;

use cdpm_core::human::Person;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::{Clearance, HumanSkeletonArray};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_ros::logging::NodeLog;
use cdpm_ros::throttle::Throttle;
use cdpm_ros::{Publisher, RosNode, names};
use futures::{FutureExt, StreamExt};
use tokio::time::Instant;

use super::people::{PeopleAt, PeopleBuffer, stamped_ahead};
use super::ros4hri::{PendingBodies, Placement};
use super::skeletons::{self, SkeletonInput};
use super::trackers::{Sample, Tracker};
use super::{CollisionConfig, CollisionTick};
use crate::stamp_gate::StampGate;
use crate::tf_buffer::TfBuffer;

/// How long, of wall time, a lockstep tick waits for the tracker to pass it before its people
/// are taken as unknown. Sim time stands still meanwhile, so nothing moves: a long wait keeps a
/// loaded machine's run equal to its offline twin, where a wait of `skeleton_timeout_s` would
/// turn a late scripted operator into a hold.
const LOCKSTEP_TRACKER_WAIT: Duration = Duration::from_secs(10);

/// A tick waiting, in lockstep, for the tracker to pass it: its inputs and how long it waits.
struct Waiting {
    stamp: Time,
    pose: PoseStamped,
    state: JointState,
    until: Instant,
}

/// Runs the node: one `clearance` per tick.
pub async fn serve(node: &mut RosNode<CollisionConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let log = node.log().clone();
    let node_clock = node.clock().clone();
    let clearance = node.publisher::<Clearance>(&names::CLEARANCE)?;
    let watching = config.skeleton_input != SkeletonInput::None;
    let skeletons_out = if watching {
        Some(node.publisher::<HumanSkeletonArray>(&names::SKELETONS)?)
    } else {
        None
    };
    node.publishers_ready().await?;
    let poses = node.tick_subscription::<PoseStamped>(&names::POSE_CMD)?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let tracker = Tracker::open(node, config.skeleton_input)?;
    let mut samples = tracker.samples(&log).fuse();
    let mut transforms = tracker.transforms(&log).fuse();
    let mut tf = TfBuffer::default();
    let mut intake = Intake {
        gate: StampGate::new("skeletons", node_clock.clone(), log.clone()),
        out: skeletons_out,
        log: log.clone(),
    };
    let mut bodies = PendingBodies::default();
    let (mut refusals, mut tf_refusals) = (Throttle::default(), Throttle::default());
    let mut updates = node.config_updates();
    let mut tick = CollisionTick::new(robot, &config);
    let mut people = PeopleBuffer::new(config.skeleton_timeout_s);
    let (mut frames, mut uncertainty_m) = (config.frames(), config.tracker_uncertainty_m);
    let mut ticks =
        std::pin::pin!(crate::pairing::matched(&poses, &states, log.clone(), &node_clock).fuse());
    let mut waiting: VecDeque<Waiting> = VecDeque::new();
    let mut clock = crate::stamp::RunClock::default();
    // Skeleton samples read this turn of the loop, to be taken in.
    let mut heard: Vec<HumanSkeletonArray> = Vec::new();
    loop {
        let deadline = waiting.front().map(|w| w.until);
        let timer = async move {
            match deadline {
                Some(until) => tokio::time::sleep_until(until).await,
                None => futures::future::pending().await,
            }
        };
        futures::select! {
            next = ticks.next() => match next {
                Some((stamp, pose, state)) => waiting.push_back(Waiting {
                    stamp,
                    pose,
                    state,
                    until: Instant::now() + LOCKSTEP_TRACKER_WAIT,
                }),
                None => return Ok(()),
            },
            sample = samples.next() => match sample {
                Some(Sample::Skeletons(Ok(message))) => heard.push(message),
                Some(Sample::Skeletons(Err(why))) => {
                    refusals.warn(&log, format!("skeleton dropped: {why}"));
                }
                Some(Sample::Bodies(list)) => {
                    if intake.gate.admits(list.header.stamp)
                        && let Err(why) = bodies.offer(list)
                    {
                        refusals.warn(&log, format!("bodies dropped: {why}"));
                    }
                }
                None => {}
            },
            message = transforms.next() => if let Some((message, fixed)) = message
                && let Err(why) = tf.insert(&message, fixed)
            {
                tf_refusals.warn(&log, format!("transforms dropped: {why}"));
            },
            () = timer.fuse() => {}
        }
        // ROS4HRI bodies, once their frames have come.
        for placement in bodies.placed(&tf, &frames.world) {
            match placement {
                Placement::Placed(message) => heard.push(message),
                Placement::GivenUp { stamp, why } => {
                    people.push(stamp.to_nanos(), node_clock.now().to_nanos(), Err(why));
                }
            }
        }
        let realtime = !node_clock.uses_sim_time();
        for message in heard.drain(..) {
            let arrival = node_clock.now();
            intake.take(message, arrival, &mut people, |m| {
                let stamp = skeletons::stamp_or(m, arrival).to_nanos();
                match stamped_ahead(stamp, arrival.to_nanos()).filter(|_| realtime) {
                    Some(why) => Err(why),
                    None => skeletons::measure(m, &frames, &tf, uncertainty_m),
                }
            });
        }
        if crate::apply_updates(&mut updates, &mut tick) {
            let config = updates.borrow().clone();
            people.set_timeout(config.skeleton_timeout_s);
            (frames, uncertainty_m) = (config.frames(), config.tracker_uncertainty_m);
        }
        // Ticks in order, each once its people are known or known to be unknown.
        while let Some(next) = waiting.front() {
            let lockstep = node_clock.uses_sim_time();
            let at = if watching {
                people.at(next.stamp.to_nanos(), lockstep)
            } else {
                PeopleAt::Known(&[])
            };
            let resolved: Result<&[Person], String> = match at {
                PeopleAt::Known(known) => Ok(known),
                PeopleAt::Unknown(why) => Err(why),
                PeopleAt::NotYet if Instant::now() >= next.until => Err(format!(
                    "no skeleton stamped at or after the tick within {} s",
                    LOCKSTEP_TRACKER_WAIT.as_secs()
                )),
                PeopleAt::NotYet => break,
            };
            let t = clock.tick(next.stamp);
            match tick.tick(next.stamp, &next.pose, &next.state, resolved) {
                Ok((message, status)) => {
                    crate::publish(&clearance, "clearance", message, &log);
                    node.diagnostics().update(status);
                }
                Err(e) => log.warn(format!("tick at {t} s dropped: {e}")),
            }
            waiting.pop_front();
        }
    }
}

/// Where read skeleton samples go: checked by stamp, placed, kept for the ticks; the people
/// measured go out on `skeletons`, in the world frame.
struct Intake {
    gate: StampGate,
    out: Option<Publisher<HumanSkeletonArray>>,
    log: NodeLog,
}

impl Intake {
    /// Takes in `message`, heard at `arrival`: the people `measure` finds in it go to `people`
    /// (or why they are not known), and out on `skeletons` unless the sample was already in.
    fn take(
        &mut self,
        message: HumanSkeletonArray,
        arrival: Time,
        people: &mut PeopleBuffer,
        measure: impl FnOnce(&HumanSkeletonArray) -> Result<(Vec<Person>, HumanSkeletonArray), String>,
    ) {
        let stamp = skeletons::stamp_or(&message, arrival);
        if !self.gate.admits(stamp) {
            return;
        }
        let (known, placed) = match measure(&message) {
            Ok((known, placed)) => (Ok(known), Some(placed)),
            Err(why) => (Err(why), None),
        };
        if !people.push(stamp.to_nanos(), arrival.to_nanos(), known) {
            return;
        }
        if let (Some(out), Some(mut placed)) = (&self.out, placed) {
            placed.header.stamp = stamp;
            crate::publish(out, "skeletons", placed, &self.log);
        }
    }
}
