//! The plant on DDS: `joint_states` each tick (and `/clock`, in lockstep), then the tick's
//! commands applied once they are in (lockstep) or when the next tick starts (realtime). It is
//! a managed node: `configure` puts it at rest at its initial pose, it ticks only while active,
//! and each activation waits for an e-stop reset, as after power-up.
//!
//! A lockstep run is on sim time: tick k is stamped k periods from zero and published on
//! `/clock`, which every node follows under `use_sim_time`. A realtime run is on the system
//! clock: each tick is stamped when it started, nobody publishes `/clock`, and a tick that
//! started late is integrated over the time that really passed.

use std::cell::Cell;
use std::pin::Pin;
use std::rc::Rc;
use std::time::{Duration, Instant};

use cdpm_msgs::cdpm::{MotionHold, RailCommand, WinchCommand};
use cdpm_msgs::geometry_msgs::PoseStamped;
use cdpm_msgs::rosgraph_msgs::Clock;
use cdpm_msgs::sensor_msgs::JointState;
use cdpm_msgs::std_msgs::Bool;
use cdpm_msgs::std_srvs::{TriggerRequest, TriggerResponse, trigger_type};
use cdpm_ros::clock::wall_time;
use cdpm_ros::lifecycle::{Lifecycle, Managed, Pending, Step};
use cdpm_ros::logging::NodeLog;
use cdpm_ros::{ExternalSubscription, Publisher, RosNode, names};
use futures::{Stream, StreamExt};
use ros2_client::dds::Server;
use ros2_client::{MessageInfo, ReadResult, RmwRequestId};

use super::pacer::Pacer;
use super::{PlantConfig, PlantMode, PlantTick, TickOutcome};
use cdpm_ros::throttle::Throttle;

/// How often a plant waiting for its first reset says so.
const RESET_REMINDER: Duration = Duration::from_secs(10);

/// What reaches the e-stop latch: an `estop` sample, a `~/reset_estop` request, or the end of
/// either (which ends the run: the plant cannot be stopped or reset any more).
pub(crate) enum Safety {
    Estop(bool),
    Reset(ReadResult<(RmwRequestId, TriggerRequest)>),
    Ended(&'static str),
}

/// What reaches the latch, `estop` samples and `~/reset_estop` requests, each stream's end
/// said; and whether the last `estop` said pressed, whatever state the node was in, so that a
/// configuration made after it starts pressed (a transient-local e-stop comes once, maybe
/// before).
pub(crate) fn safety_events<'a>(
    estop: &'a ExternalSubscription<Bool>,
    reset: &'a Server<TriggerRequest, TriggerResponse>,
    log: &NodeLog,
) -> (impl Stream<Item = Safety> + 'a, Rc<Cell<bool>>) {
    let ended = |what| futures::stream::once(async move { Safety::Ended(what) });
    let pressed = Rc::new(Cell::new(false));
    let estops = estop
        .decoded(log)
        .map({
            let pressed = pressed.clone();
            move |(message, _)| {
                pressed.set(message.data);
                Safety::Estop(message.data)
            }
        })
        .chain(ended("estop subscription"));
    let resets = reset
        .receive_request_stream()
        .map(Safety::Reset)
        .chain(ended("~/reset_estop"));
    (futures::stream::select(estops, resets), pressed)
}

/// Applies `event` to the latch (answering a reset request; what is said of bad or refused
/// requests, which anyone may send at any rate, goes through `warnings`).
pub(crate) async fn on_safety(
    event: Option<Safety>,
    server: &Server<TriggerRequest, TriggerResponse>,
    tick: &mut PlantTick,
    log: &NodeLog,
    warnings: &mut Throttle,
) -> Result<(), String> {
    match event {
        Some(Safety::Estop(stop)) => tick.estop(stop, Instant::now()),
        Some(Safety::Reset(request)) => answer_reset(server, request, tick, log, warnings).await,
        Some(Safety::Ended(what)) => return Err(format!("{what} ended")),
        None => return Err("estop and ~/reset_estop ended".into()),
    }
    Ok(())
}

/// Answers a `~/reset_estop` request, and logs what it did.
async fn answer_reset(
    server: &Server<TriggerRequest, TriggerResponse>,
    request: ReadResult<(RmwRequestId, TriggerRequest)>,
    tick: &mut PlantTick,
    log: &NodeLog,
    warnings: &mut Throttle,
) {
    let id = match request {
        Ok((id, _)) => id,
        Err(e) => return warnings.warn(log, format_args!("~/reset_estop: {e}")),
    };
    let response = match tick.reset_estop(Instant::now()) {
        Ok(message) => {
            log.info(format!("~/reset_estop: e-stop {message}"));
            TriggerResponse {
                success: true,
                message,
            }
        }
        Err(message) => {
            warnings.warn(log, format_args!("~/reset_estop refused: {message}"));
            TriggerResponse {
                success: false,
                message,
            }
        }
    };
    if let Err(e) = server.async_send_response(id, response).await {
        warnings.warn(
            log,
            format_args!("~/reset_estop: the answer was not sent: {e:?}"),
        );
    }
}

type Events<'a, T> = Pin<Box<dyn Stream<Item = T> + 'a>>;

/// What the plant talks to: its publishers, and what comes in.
struct Io<'a> {
    clock: Option<Publisher<Clock>>,
    joint_states: Publisher<JointState>,
    plant_hold: Publisher<MotionHold>,
    winch: Events<'a, (WinchCommand, MessageInfo)>,
    rail: Events<'a, (RailCommand, MessageInfo)>,
    /// Only for the command latency in the diagnostics.
    pose_cmd: Events<'a, (PoseStamped, MessageInfo)>,
    safety: Events<'a, Safety>,
    reset: &'a Server<TriggerRequest, TriggerResponse>,
    reset_warnings: Throttle,
}

/// Runs the plant, a managed node: it ticks only while active.
pub async fn serve(node: &mut RosNode<PlantConfig>) -> Result<(), String> {
    let config = node.config();
    let log = node.log().clone();
    // A realtime run's clock is the system's: a /clock here would clash with a simulator's.
    let clock = match config.mode {
        PlantMode::Lockstep => Some(node.publisher::<Clock>(&names::CLOCK)?),
        PlantMode::Realtime => None,
    };
    let joint_states = node.publisher::<JointState>(&names::JOINT_STATES)?;
    let plant_hold = node.publisher::<MotionHold>(&names::PLANT_HOLD)?;
    node.publishers_ready().await?;
    let winch = node.tick_subscription::<WinchCommand>(&names::WINCH_CMD)?;
    let rail = node.tick_subscription::<RailCommand>(&names::RAIL_CMD)?;
    // Any publisher's: reliable or best effort, and a latched e-stop published before this
    // plant started.
    let estop = node.external_subscription::<Bool>(&names::ESTOP)?;
    let reset = node.service::<TriggerRequest, TriggerResponse>("reset_estop", &trigger_type())?;
    let pose_cmd = node.subscription::<PoseStamped>(&names::POSE_CMD)?;
    let (safety, pressed) = safety_events(&estop, &reset, &log);
    let mut io = Io {
        clock,
        joint_states,
        plant_hold,
        winch: Box::pin(winch.decoded(&log)),
        rail: Box::pin(rail.decoded(&log)),
        pose_cmd: Box::pin(pose_cmd.decoded(&log)),
        safety: Box::pin(safety),
        reset: &reset,
        reset_warnings: Throttle::default(),
    };
    let mut lifecycle = node.lifecycle(config.autostart)?;
    let mut managed = Managed::<PlantTick>::default();
    loop {
        // Not active: no tick; resets are refused, e-stops still latch. Safety first: a reset
        // sent before an activation is refused, never taken by the activation that follows.
        let pending = tokio::select! {
            biased;
            event = io.safety.next() => {
                match (event, managed.configured()) {
                    (Some(Safety::Reset(request)), _) => {
                        refuse_reset(io.reset, request, NOT_ACTIVE, &log, &mut io.reset_warnings).await;
                    }
                    (event, Some(tick)) => on_safety(event, io.reset, tick, &log, &mut io.reset_warnings).await?,
                    (Some(Safety::Estop(_)), None) => {}
                    (Some(Safety::Ended(what)), None) => return Err(format!("{what} ended")),
                    (None, None) => return Err("estop and ~/reset_estop ended".into()),
                }
                continue;
            }
            pending = lifecycle.next() => pending.ok_or("the lifecycle services ended")?,
        };
        let step = pending.step();
        let outcome = managed.step(step, || configure(&node.config(), pressed.get()));
        let tick = match (step, outcome) {
            (Step::Activate, Ok(Some(tick))) => tick,
            (_, outcome) => {
                pending.finish(outcome.map(|_| ()))?;
                if step == Step::Shutdown {
                    return Ok(());
                }
                continue;
            }
        };
        pending.finish(Ok(()))?;
        let Some(leaving) = run_active(node, tick, &mut io, &mut lifecycle).await? else {
            return Ok(()); // the ticks asked for are run
        };
        // Deactivated or shut down: stopped where it stands, and latched.
        if let Some(was_active) = managed.leave_active() {
            was_active.deactivate();
        }
        let shutdown = leaving.step() == Step::Shutdown;
        leaving.finish(Ok(()))?;
        if shutdown {
            return Ok(());
        }
    }
}

/// `configure`: the plant at rest at its initial pose and heights, listening for a standing
/// e-stop before it accepts a reset, latched already if one was `pressed`.
fn configure(config: &PlantConfig, pressed: bool) -> Result<PlantTick, String> {
    let robot = crate::load_robot(&config.robot_file)?;
    let mut tick = PlantTick::new(
        robot,
        config,
        cdpm_msgs::builtin_interfaces::Time::default(),
    )?;
    let now = Instant::now();
    tick.listen_for_standing_estop(now + Duration::from_secs_f64(config.estop_listen_s));
    if pressed {
        tick.estop(true, now);
    }
    Ok(tick)
}

/// Why a reset is refused while the node is not active.
pub(crate) const NOT_ACTIVE: &str = "not active: activate it first (ros2 lifecycle set … activate)";

/// Answers a reset request with a refusal: `why` (said through `warnings`: anyone may ask at
/// any rate).
pub(crate) async fn refuse_reset(
    server: &Server<TriggerRequest, TriggerResponse>,
    request: ReadResult<(RmwRequestId, TriggerRequest)>,
    why: &str,
    log: &NodeLog,
    warnings: &mut Throttle,
) {
    let Ok((id, _)) = request else { return };
    warnings.warn(log, format_args!("~/reset_estop refused: {why}"));
    let response = TriggerResponse {
        success: false,
        message: why.to_owned(),
    };
    server.async_send_response(id, response).await.ok();
}

/// The plant while active: it waits for a reset, then ticks until the ticks asked for are
/// run (`None`) or a transition leaves the active state (returned, for the caller to finish;
/// a tick in progress ends as a stop first).
async fn run_active(
    node: &mut RosNode<PlantConfig>,
    tick: &mut PlantTick,
    io: &mut Io<'_>,
    lifecycle: &mut Lifecycle,
) -> Result<Option<Pending>, String> {
    let config = node.config();
    let log = node.log().clone();
    let lockstep = config.mode == PlantMode::Lockstep;
    if !lockstep && config.wait_for_readers > 0 && tick.ticks_run() == 0 {
        let wanted = usize::try_from(config.wait_for_readers).unwrap_or(usize::MAX);
        let waited = Instant::now();
        loop {
            let matched = node.discovered_readers(&names::JOINT_STATES)?;
            if matched >= wanted {
                break;
            }
            if waited.elapsed() >= super::READERS_WAIT {
                log.warn(format!(
                    "starting with {matched} of the {wanted} readers of joint_states awaited"
                ));
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }
    // Stopped after power-up (and after a deactivation): the first tick waits for a reset.
    let waiting = format!(
        "stopped until reset: call ~/reset_estop (ros2 service call {}/reset_estop std_srvs/srv/Trigger)",
        node.fully_qualified_name()
    );
    log.info(&waiting);
    let mut reminder =
        tokio::time::interval_at(tokio::time::Instant::now() + RESET_REMINDER, RESET_REMINDER);
    while tick.estop_latched(Instant::now()).is_some() {
        tokio::select! {
            _ = reminder.tick() => log.warn(&waiting),
            event = io.safety.next() => on_safety(event, io.reset, tick, &log, &mut io.reset_warnings).await?,
            pending = lifecycle.next() => return Ok(Some(pending.ok_or("the lifecycle services ended")?)),
        }
    }
    let period = Duration::from_nanos(crate::stamp::tick_nanos(config.rate_hz).unsigned_abs());
    let (mut pacer, start) = Pacer::start(period, !lockstep);
    // Sim time goes on from where it stood; a realtime tick is stamped when it starts.
    if !lockstep || tick.ticks_run() == 0 {
        tick.restart_at(start);
    }
    let mut updates = node.config_updates();
    // Anyone can send bad commands at any rate: what is said of them is throttled.
    let (mut winch_warnings, mut rail_warnings) = (Throttle::default(), Throttle::default());
    loop {
        let (clock_now, state) = tick.outputs();
        if let Some(clock) = &io.clock {
            crate::publish(clock, "/clock", clock_now, &log);
        }
        crate::publish(&io.joint_states, "joint_states", state, &log);
        let mut next = tick.next_on_schedule();

        // Wait for this tick's commands (lockstep) or for the next tick (realtime), or for a
        // transition out of active.
        let mut leaving = None;
        let deadline = tokio::time::sleep(Duration::from_secs_f64(config.lockstep_timeout_s));
        let mut deadline = std::pin::pin!(deadline);
        while !(lockstep && tick.ready()) {
            tokio::select! {
                received = io.winch.next() => match received {
                    Some((command, _)) => if let Err(e) = tick.winch(command, Instant::now(), wall_time().to_nanos()) {
                        winch_warnings.warn(&log, format_args!("winch_cmd refused: {e}"));
                    },
                    None => return Err("winch_cmd subscription ended".into()),
                },
                received = io.rail.next() => match received {
                    Some((command, _)) => if let Err(e) = tick.rail(command) {
                        rail_warnings.warn(&log, format_args!("rail_cmd refused: {e}"));
                    },
                    None => return Err("rail_cmd subscription ended".into()),
                },
                received = io.pose_cmd.next() => match received {
                    Some((pose, info)) => if let Some(published) = info.source_timestamp() {
                        tick.pose_published(pose.header.stamp, published.to_nanos());
                    },
                    None => return Err("pose_cmd subscription ended".into()),
                },
                event = io.safety.next() => on_safety(event, io.reset, tick, &log, &mut io.reset_warnings).await?,
                pending = lifecycle.next() => {
                    // The tick whose state is out ends as a stop, latched, where the platform
                    // stands: every published state is a tick run.
                    leaving = Some(pending.ok_or("the lifecycle services ended")?);
                    tick.deactivate();
                    break;
                }
                started = pacer.next_start() => {
                    next = started;
                    break;
                }
                _ = &mut deadline, if lockstep => {
                    return Err(format!(
                        "lockstep: no {} for tick {} (t = {} s) within {} s; aborting the run",
                        tick.missing().join(" or "),
                        tick.ticks_run(),
                        crate::stamp::seconds(tick.stamp()),
                        config.lockstep_timeout_s
                    ));
                }
            }
        }

        crate::apply_updates(&mut updates, tick);
        let step = tick.step(Instant::now(), next);
        if let Some(notice) = step.notice {
            crate::publish(&io.plant_hold, "plant_hold", notice, &log);
        }
        if !matches!(step.outcome, TickOutcome::Moved | TickOutcome::NoCommand) {
            log.warn(format!("tick {}: {}", step.tick, step.outcome));
        }
        node.diagnostics().update(step.status);
        if leaving.is_some() {
            return Ok(leaving);
        }
        if config.ticks > 0 && tick.ticks_run() >= config.ticks {
            log.info(tick.summary());
            return Ok(None);
        }
    }
}
