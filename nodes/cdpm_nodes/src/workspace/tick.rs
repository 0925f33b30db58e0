//! One map of the workspace node: a job's carriages in, the `workspace` cloud and the status
//! out, no DDS and no threads (the caller chooses the pool the map runs on).

use cdpm_core::Robot;
use cdpm_core::workspace::{Grid, MarginMap, ShellPoint, map_margins_unless};
use cdpm_msgs::diagnostic_msgs::KeyValue;
use cdpm_msgs::sensor_msgs::{PointCloud2, PointField};
use cdpm_msgs::std_msgs::Header;
use cdpm_ros::diagnostics::{Level, Status};
use nalgebra::UnitQuaternion;

use super::{Job, Resolution, WorkspaceConfig};

/// Bytes per point of the cloud: x, y, z, margin, each a little-endian float32.
const POINT_STEP: u32 = 16;

/// The node's fixed state: the robot and both grids.
#[derive(Debug)]
pub struct WorkspaceTick {
    robot: Robot,
    orientation: UnitQuaternion<f64>,
    coarse: Grid,
    fine: Grid,
    max_message_bytes: usize,
}

/// What one map gives.
#[derive(Debug)]
pub struct Mapped {
    /// The cloud to publish; `None` when its shell is larger than `max_message_bytes`.
    pub cloud: Option<PointCloud2>,
    /// The node's status after it.
    pub status: Status,
    /// The map itself.
    pub map: MarginMap,
}

impl WorkspaceTick {
    /// For `robot` mapped over its workspace box as `config` says, or why not.
    pub fn new(robot: Robot, config: &WorkspaceConfig) -> Result<Self, String> {
        let grid = |field: &str, step: f64| {
            Grid::new(robot.workspace_box, step).map_err(|e| format!("{field}: {}", e.reason))
        };
        let [roll, pitch, yaw] = config.orientation_rpy;
        Ok(Self {
            coarse: grid("coarse_step_m", config.coarse_step_m)?,
            fine: grid("step_m", config.step_m)?,
            orientation: UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            max_message_bytes: usize::try_from(config.max_message_bytes).unwrap_or(usize::MAX),
            robot,
        })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Whether a coarse map differs from the fine one.
    pub fn coarse_first(&self) -> bool {
        self.coarse.step != self.fine.step
    }

    /// Maps `job`'s carriages; `coalesced` is the schedule's count, for the status. Given up
    /// (`None`) once `moot` says newer carriages have made the map moot.
    pub fn map(
        &self,
        job: &Job,
        coalesced: u64,
        moot: &(dyn Fn() -> bool + Sync),
    ) -> Option<Mapped> {
        let grid = match job.resolution {
            Resolution::Coarse => &self.coarse,
            Resolution::Fine => &self.fine,
        };
        let started = std::time::Instant::now();
        let map = map_margins_unless(&self.robot, &job.heights, self.orientation, grid, moot)?;
        let shell = map.shell();
        let bytes = shell.len() * POINT_STEP as usize;
        let header = Header::new(job.stamp, self.robot.frame_id.clone());
        let cloud = (bytes <= self.max_message_bytes).then(|| cloud(header, &shell));
        let volume = map.volume_m3();
        let mut values = vec![
            KeyValue::new("volume_m3", volume),
            KeyValue::new("mean_margin_n", map.mean_margin_n()),
            KeyValue::new("feasible_points", map.feasible_points()),
            KeyValue::new("shell_points", shell.len()),
            KeyValue::new("step_m", grid.step),
            KeyValue::new(
                "heights_stamp",
                format!("{}.{:09}", job.stamp.sec, job.stamp.nanosec),
            ),
            KeyValue::new("map_s", format!("{:.3}", started.elapsed().as_secs_f64())),
            KeyValue::new("coalesced", coalesced),
        ];
        values.extend(
            self.robot
                .cables
                .iter()
                .zip(&job.heights)
                .map(|(cable, z)| KeyValue::new(format!("z_{}", cable.name), z)),
        );
        let (level, message) = if cloud.is_none() {
            (
                Level::Warn,
                format!(
                    "shell of {} points ({bytes} bytes) over max_message_bytes: not sent",
                    shell.len()
                ),
            )
        } else if map.feasible_points() == 0 {
            (
                Level::Warn,
                format!(
                    "no wrench-feasible pose at these carriages (step {} m)",
                    grid.step
                ),
            )
        } else {
            (
                Level::Ok,
                format!("{volume:.3} m³ feasible at step {} m", grid.step),
            )
        };
        Some(Mapped {
            cloud,
            status: Status::new(level, message, values),
            map,
        })
    }
}

/// The shell as an unordered cloud of x, y, z and margin (N).
fn cloud(header: Header, shell: &[ShellPoint]) -> PointCloud2 {
    let field = |name: &str, offset: u32| PointField {
        name: name.to_owned(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    };
    let mut data = Vec::with_capacity(shell.len() * POINT_STEP as usize);
    for point in shell {
        let p = point.position;
        for value in [p.x, p.y, p.z, point.margin_n] {
            data.extend_from_slice(&(value as f32).to_le_bytes());
        }
    }
    let width = u32::try_from(shell.len()).unwrap_or(u32::MAX);
    PointCloud2 {
        header,
        height: 1,
        width,
        fields: vec![
            field("x", 0),
            field("y", 4),
            field("z", 8),
            field("margin", 12),
        ],
        is_bigendian: false,
        point_step: POINT_STEP,
        row_step: POINT_STEP * width,
        data,
        is_dense: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdpm_msgs::builtin_interfaces::Time;

    fn tick(config: &WorkspaceConfig) -> WorkspaceTick {
        WorkspaceTick::new(crate::test_files::thesis(), config).unwrap()
    }

    fn job(tick: &WorkspaceTick, resolution: Resolution) -> Job {
        Job {
            stamp: Time { sec: 3, nanosec: 5 },
            heights: tick.robot().home_heights(),
            resolution,
        }
    }

    #[test]
    fn the_cloud_holds_the_shell_as_float32_with_its_margins() {
        let config = WorkspaceConfig {
            coarse_step_m: 0.5,
            ..WorkspaceConfig::default()
        };
        let tick = tick(&config);
        let mapped = tick
            .map(&job(&tick, Resolution::Coarse), 4, &|| false)
            .unwrap();
        let cloud = mapped.cloud.unwrap();
        let shell = mapped.map.shell();
        assert!(!shell.is_empty());
        assert_eq!(cloud.header.frame_id, "world");
        assert_eq!(cloud.header.stamp, Time { sec: 3, nanosec: 5 });
        assert_eq!((cloud.height, cloud.width as usize), (1, shell.len()));
        assert_eq!(cloud.data.len(), 16 * shell.len());
        assert_eq!(cloud.row_step as usize, cloud.data.len());
        let names: Vec<_> = cloud
            .fields
            .iter()
            .map(|f| (f.name.as_str(), f.offset))
            .collect();
        assert_eq!(names, [("x", 0), ("y", 4), ("z", 8), ("margin", 12)]);
        for (point, bytes) in shell.iter().zip(cloud.data.chunks(16)) {
            let value = |k: usize| f32::from_le_bytes(bytes[4 * k..4 * k + 4].try_into().unwrap());
            assert_eq!(value(0), point.position.x as f32);
            assert_eq!(value(2), point.position.z as f32);
            assert_eq!(value(3), point.margin_n as f32);
            assert!(point.margin_n >= 0.0);
        }
        let status = mapped.status;
        assert_eq!(status.level, Level::Ok);
        let value = |key: &str| {
            status
                .values
                .iter()
                .find(|v| v.key == key)
                .map(|v| v.value.clone())
                .unwrap()
        };
        assert_eq!(value("step_m"), "0.5");
        assert_eq!(value("coalesced"), "4");
        assert_eq!(value("heights_stamp"), "3.000000005");
        assert_eq!(value("volume_m3"), mapped.map.volume_m3().to_string());
        assert_eq!(
            value("z_cable_1"),
            tick.robot().home_heights()[0].to_string()
        );
    }

    #[test]
    fn a_shell_over_the_size_limit_is_not_sent_and_says_so() {
        let config = WorkspaceConfig {
            coarse_step_m: 0.5,
            max_message_bytes: 1024,
            ..WorkspaceConfig::default()
        };
        let tick = tick(&config);
        let mapped = tick
            .map(&job(&tick, Resolution::Coarse), 0, &|| false)
            .unwrap();
        assert!(mapped.cloud.is_none());
        assert_eq!(mapped.status.level, Level::Warn);
        assert!(mapped.status.message.contains("over max_message_bytes"));
    }

    #[test]
    fn the_default_fine_shell_fits_one_message() {
        let tick = tick(&WorkspaceConfig::default());
        let mapped = tick
            .map(&job(&tick, Resolution::Fine), 0, &|| false)
            .unwrap();
        let cloud = mapped.cloud.expect("the 0.1 m shell fits 512 KB");
        assert!(cloud.data.len() < 512 * 1024, "{} bytes", cloud.data.len());
        assert!((mapped.map.volume_m3() - 91.158).abs() < 1e-9);
    }
}
