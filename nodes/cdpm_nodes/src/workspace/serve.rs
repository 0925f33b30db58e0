//! The workspace node on DDS: the newest `joint_states` in, `workspace` out after each map
//! and the map's status on `/diagnostics`. The maps are made on a thread of their own, at the
//! lowest priority, in a one-thread pool.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use cdpm_msgs::sensor_msgs::{JointState, PointCloud2};
use cdpm_ros::{RosNode, names};
use futures::StreamExt;

use super::{Job, Mapped, Schedule, WorkspaceConfig, WorkspaceTick};

/// The map maker's thread, as `top -H` and `/proc/<pid>/task/*/comm` show it.
pub const MAP_THREAD: &str = "workspace_map";
/// Its nice value: the lowest priority, so that the realtime graph beside it keeps its ticks.
pub const MAP_NICE: i32 = 19;

/// Runs the node.
pub async fn serve(node: &mut RosNode<WorkspaceConfig>) -> Result<(), String> {
    let config = node.config();
    let robot = crate::load_robot(&config.robot_file)?;
    let tick = Arc::new(WorkspaceTick::new(robot, &config)?);
    let log = node.log().clone();
    let clouds = node.publisher::<PointCloud2>(&names::WORKSPACE)?;
    node.publishers_ready().await?;
    let states = node.tick_subscription::<JointState>(&names::JOINT_STATES)?;
    let mut states = std::pin::pin!(states.decoded(&log).fuse());
    // Set when the running map is moot; the map maker gives it up at its next column.
    let moot = Arc::new(AtomicBool::new(false));
    let (jobs, mut maps) = map_maker(tick.clone(), moot.clone())?;
    let mut schedule = Schedule::new(config.move_threshold_m, tick.coarse_first());
    // Anyone may publish bad joint_states at any rate: said at most once a second.
    let mut bad_states = cdpm_ros::throttle::Throttle::default();
    let start = |job: Option<Job>, coalesced: u64| {
        job.map(|job| {
            moot.store(false, Ordering::Relaxed);
            // The maker ends only with this node: a job it can no longer take is moot.
            jobs.send((job, coalesced))
        })
    };
    loop {
        tokio::select! {
            next = states.next() => {
                let Some((message, _)) = next else { return Ok(()) };
                match crate::joints::measured(tick.robot(), &message) {
                    Ok(measured) => {
                        match schedule.carriages(message.header.stamp, measured.heights) {
                            None if schedule.running_is_moot() => moot.store(true, Ordering::Relaxed),
                            job => {
                                let _ = start(job, schedule.coalesced());
                            }
                        }
                    }
                    Err(e) => bad_states.warn(&log, format!("workspace not mapped: {e}")),
                }
            }
            made = maps.recv() => {
                let Some(made) = made else {
                    return Err("the workspace map maker stopped".into());
                };
                let next = match made {
                    Ok(Some(Mapped { cloud, status, .. })) => {
                        if let Some(cloud) = cloud {
                            crate::publish(&clouds, "workspace", cloud, &log);
                        } else {
                            log.warn(&status.message);
                        }
                        node.diagnostics().update(status);
                        schedule.finished()
                    }
                    Ok(None) => schedule.given_up(),
                    Err(e) => {
                        log.warn(e);
                        schedule.finished()
                    }
                };
                let _ = start(next, schedule.coalesced());
            }
        }
    }
}

type Jobs = std::sync::mpsc::Sender<(Job, u64)>;
/// A map made, or `None` if it was given up as moot.
type Maps = tokio::sync::mpsc::UnboundedReceiver<Result<Option<Mapped>, String>>;

/// Starts the map maker: jobs in, maps out (and, first, a word if its priority could not be
/// lowered); a job is given up once `moot` is set.
fn map_maker(tick: Arc<WorkspaceTick>, moot: Arc<AtomicBool>) -> Result<(Jobs, Maps), String> {
    let (jobs, job_queue) = std::sync::mpsc::channel::<(Job, u64)>();
    let (made, maps) = tokio::sync::mpsc::unbounded_channel();
    std::thread::Builder::new()
        .name(MAP_THREAD.into())
        .spawn(move || {
            let lowered =
                rustix::process::setpriority_process(Some(rustix::thread::gettid()), MAP_NICE);
            if let Err(e) = lowered {
                let _ = made.send(Err(format!(
                    "{MAP_THREAD}: nice {MAP_NICE} refused ({e}): maps run at normal priority"
                )));
            }
            // This thread is the pool's one worker: the map's rayon calls stay on it.
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .use_current_thread()
                .build();
            let pool = match pool {
                Ok(pool) => pool,
                Err(e) => {
                    let _ = made.send(Err(format!("{MAP_THREAD}: no thread pool: {e}")));
                    return;
                }
            };
            for (job, coalesced) in job_queue {
                let is_moot = || moot.load(Ordering::Relaxed);
                let mapped = pool.install(|| tick.map(&job, coalesced, &is_moot));
                if made.send(Ok(mapped)).is_err() {
                    return;
                }
            }
        })
        .map_err(|e| format!("{MAP_THREAD}: cannot start: {e}"))?;
    Ok((jobs, maps))
}
