//! `cdpm workspace`: the constant-orientation wrench-feasible workspace on a grid.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use cdpm_core::Aabb;
use cdpm_core::workspace::{Grid, map_workspace};
use serde_json::json;

use crate::args::{flag, heights, load_robot, parse_numbers};

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct WorkspaceArgs {
    /// Robot description (YAML).
    #[arg(long)]
    robot: PathBuf,
    /// Grid spacing (m).
    #[arg(long)]
    step: f64,
    /// Carriage heights z1,..,zn (m); default: the robot's home heights.
    #[arg(long, allow_hyphen_values = true)]
    rails: Option<String>,
    /// Region xmin,xmax,ymin,ymax,zmin,zmax (m); default: the robot's workspace_box.
    #[arg(long = "box", allow_hyphen_values = true)]
    region: Option<String>,
    /// Constant platform orientation roll,pitch,yaw (rad).
    #[arg(long, allow_hyphen_values = true, default_value = "0,0,0")]
    orientation: String,
    /// Write the feasible points (x,y,z) to this CSV file.
    #[arg(long)]
    points: Option<PathBuf>,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// `cdpm workspace`: maps the grid and counts its feasible points.
pub fn run(args: &WorkspaceArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let z = heights(&robot, args.rails.as_deref())?;
    let region = match &args.region {
        Some(text) => {
            let v = parse_numbers("--box", text)?;
            if v.len() != 6 {
                bail!(
                    "--box: expected xmin,xmax,ymin,ymax,zmin,zmax, got {} numbers",
                    v.len()
                );
            }
            Aabb {
                min: nalgebra::Vector3::new(v[0], v[2], v[4]),
                max: nalgebra::Vector3::new(v[1], v[3], v[5]),
            }
        }
        None => robot.workspace_box,
    };
    let rpy = parse_numbers("--orientation", &args.orientation)?;
    let [roll, pitch, yaw] = rpy[..] else {
        bail!(
            "--orientation: expected roll,pitch,yaw, got {} numbers",
            rpy.len()
        );
    };
    let grid = Grid::new(region, args.step)
        .map_err(|e| anyhow::anyhow!("{}: {}", flag(e.field), e.reason))?;
    let progress = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new(grid.total() as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let started = std::time::Instant::now();
    let map = map_workspace(
        &robot,
        &z,
        nalgebra::UnitQuaternion::from_euler_angles(roll, pitch, yaw),
        &grid,
        args.points.is_some(),
        &|n| progress.inc(n as u64),
    );
    let elapsed_s = started.elapsed().as_secs_f64();
    progress.finish_and_clear();
    if let Some(path) = &args.points {
        let mut out = csv::Writer::from_path(path)
            .with_context(|| format!("writing points {}", path.display()))?;
        out.write_record(["x", "y", "z"])?;
        for p in &map.points {
            out.write_record([p.x, p.y, p.z].map(|v| v.to_string()))?;
        }
        out.flush()?;
    }
    if args.json {
        let out = json!({
            "total_points": map.total_points,
            "feasible_points": map.feasible_points,
            "volume_m3": map.volume_m3,
            "elapsed_s": elapsed_s,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        say!(
            "{} of {} points feasible ({} × {} × {} grid, step {} m): {:.3} m³ in {:.2} s",
            map.feasible_points,
            map.total_points,
            grid.counts[0],
            grid.counts[1],
            grid.counts[2],
            grid.step,
            map.volume_m3,
            elapsed_s
        );
    }
    Ok(())
}
