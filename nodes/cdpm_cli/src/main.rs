//! `cdpm`: offline tools over the core library — simulate a trajectory under a reconfiguration
//! rule, inverse and forward kinematics. Every command prints a human summary, or JSON on
//! stdout with `--json`; errors go to stderr with a non-zero exit code.

use std::ffi::OsStr;
use std::io::Write;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use cdpm_core::choice::Choice;
use cdpm_core::predictive::PredictiveConfig;
use cdpm_core::reconfig::{OnLimit, OnLimitKind, ThesisRuleConfig};
use cdpm_core::robot::MAX_MAGNITUDE;
use cdpm_core::simulate::{Policy, PolicyKind, Run, simulate};
use cdpm_core::tension::{Binding, Method, Objective, TensionAllocator};
use cdpm_core::trajectory::Trajectory;
use cdpm_core::workspace::{Grid, map_workspace};
use cdpm_core::{Aabb, CableGeometry, FkOptions, ForwardKinematics, Pose, Robot};
use clap::builder::{PossibleValue, TypedValueParser};
use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Parser, Subcommand};
use serde_json::json;

/// `println!` that returns an error instead of panicking when stdout is closed or full.
macro_rules! say {
    ($($arg:tt)*) => {
        writeln!(std::io::stdout().lock(), $($arg)*)?
    };
}

/// A rule or grid parameter's name as the command-line flag that sets it.
fn flag(field: &str) -> String {
    format!("--{}", field.replace('_', "-"))
}

/// Reads a [`Choice`] by its name, or by the same name in kebab case as flags are spelled
/// (`min-norm` for `min_norm`). Help and errors list the names only.
#[derive(Clone)]
struct ChoiceParser<T>(PhantomData<T>);

impl<T> ChoiceParser<T> {
    /// A parser for `T`.
    fn new() -> Self {
        Self(PhantomData)
    }
}

impl<T: Choice + Send + Sync> TypedValueParser for ChoiceParser<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &OsStr,
    ) -> Result<T, clap::Error> {
        let text = value.to_string_lossy();
        T::from_name(&text.replace('-', "_")).map_err(|unknown| {
            let mut error = clap::Error::new(ErrorKind::InvalidValue).with_cmd(cmd);
            let arg = arg.map_or_else(|| "...".to_owned(), ToString::to_string);
            error.insert(ContextKind::InvalidArg, ContextValue::String(arg));
            // As typed, not as looked up.
            let typed = text.into_owned();
            error.insert(ContextKind::InvalidValue, ContextValue::String(typed));
            let choices = unknown.choices.into_iter().map(String::from).collect();
            error.insert(ContextKind::ValidValue, ContextValue::Strings(choices));
            error
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(
            T::ALL.iter().map(|c| PossibleValue::new(c.name())),
        ))
    }
}

#[derive(Parser)]
#[command(
    name = "cdpm",
    version,
    about = "Reconfigurable cable-driven parallel mechanism: offline tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a commanded trajectory under a reconfiguration rule and summarise it.
    Simulate(SimulateArgs),
    /// Inverse kinematics: cable lengths, unit vectors and structure matrix at a pose.
    Ik(IkArgs),
    /// Forward kinematics: the pose from cable lengths and carriage heights.
    Fk(FkArgs),
    /// Tension allocation at a pose: tensions, feasibility, margin, binding limits.
    Tension(TensionArgs),
    /// Constant-orientation wrench-feasible workspace on a grid.
    Workspace(WorkspaceArgs),
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct TensionArgs {
    #[command(flatten)]
    at: RobotAtPose,
    /// Allocation method: fast (exact null-space polygon for 8 cables, else clarabel QP), qp
    /// (clarabel QP) or lp (clarabel LP: the thesis' feasibility LP, as the margin LP).
    #[arg(
        long,
        value_parser = ChoiceParser::<Method>::new(),
        default_value = Method::Fast.name()
    )]
    method: Method,
    /// What to minimise among feasible tensions: min_norm (the smallest 2-norm of the
    /// tensions) or centered (closest to the middle of each cable's limits).
    #[arg(
        long,
        value_parser = ChoiceParser::<Objective>::new(),
        default_value = Objective::MinimumNorm.name()
    )]
    objective: Objective,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct WorkspaceArgs {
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

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct SimulateArgs {
    /// Robot description (YAML).
    #[arg(long)]
    robot: PathBuf,
    /// Trajectory CSV with header t,x,y,z,roll,pitch,yaw (s, m, rad).
    #[arg(long)]
    trajectory: PathBuf,
    /// Reconfiguration policy: thesis (Fig. 15: raise the higher carriage of each close pair by
    /// --dq) or predictive (look --horizon ahead and move either carriage of a pair that would
    /// come close, just enough plus --margin, within speed, acceleration, limits and wrench
    /// feasibility).
    #[arg(
        long,
        value_parser = ChoiceParser::<PolicyKind>::new(),
        default_value = PolicyKind::Thesis.name()
    )]
    policy: PolicyKind,
    /// Cable pairs closer than this trigger a move (m).
    #[arg(long)]
    threshold: f64,
    /// Carriage step per move (m).
    #[arg(long, default_value_t = 0.1)]
    dq: f64,
    /// Time between decisions (s).
    #[arg(long, default_value_t = 0.1)]
    decision_period: f64,
    /// What to do when the carriage to move is at its limit: hold (keep it there and report it)
    /// or repulsive (also push the platform away along the distance gradient, leaving the
    /// trajectory).
    #[arg(
        long,
        value_parser = ChoiceParser::<OnLimitKind>::new(),
        default_value = OnLimitKind::Hold.name()
    )]
    on_limit: OnLimitKind,
    /// Clearance the predictive rule aims for above the threshold (m).
    #[arg(long, default_value_t = 1e-4)]
    margin: f64,
    /// How far ahead the predictive rule checks the trajectory (s).
    #[arg(long, default_value_t = 2.0)]
    horizon: f64,
    /// The predictive rule returns the carriages home once clear by two margins.
    #[arg(long)]
    return_home: bool,
    /// Repulsive offset per metre of missing clearance (with --on-limit repulsive).
    #[arg(long, default_value_t = 1.0)]
    repulsive_gain: f64,
    /// Longest repulsive offset of the platform (m).
    #[arg(long, default_value_t = 0.05)]
    repulsive_max_offset: f64,
    /// Initial carriage heights z1,..,zn (m); default: the robot's home heights.
    #[arg(long, allow_hyphen_values = true)]
    rails: Option<String>,
    /// Write the JSON summary to this file.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write one CSV row per tick (heights, lengths, closest pair, feasibility) to this file.
    #[arg(long)]
    ticks: Option<PathBuf>,
    /// Print the JSON summary on stdout instead of the human summary.
    #[arg(long)]
    json: bool,
}

/// A robot file, a platform pose and carriage heights: what `ik` and `tension` act on.
#[derive(clap::Args)]
struct RobotAtPose {
    /// Robot description (YAML).
    #[arg(long)]
    robot: PathBuf,
    /// Platform pose x,y,z[,roll,pitch,yaw] (m, rad; R = Rz(yaw)·Ry(pitch)·Rx(roll)).
    #[arg(long, allow_hyphen_values = true)]
    pose: String,
    /// Carriage heights z1,..,zn (m); default: the robot's home heights.
    #[arg(long, allow_hyphen_values = true)]
    rails: Option<String>,
}

impl RobotAtPose {
    /// Loads and checks everything, and computes the inverse kinematics.
    fn load(&self) -> Result<(Robot, Pose, Vec<f64>, CableGeometry)> {
        let robot = load_robot(&self.robot)?;
        let pose = parse_pose("--pose", &self.pose)?;
        let z = heights(&robot, self.rails.as_deref())?;
        let geometry = CableGeometry::compute(&robot, &pose, &z);
        Ok((robot, pose, z, geometry))
    }
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct IkArgs {
    #[command(flatten)]
    at: RobotAtPose,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
struct FkArgs {
    /// Robot description (YAML).
    #[arg(long)]
    robot: PathBuf,
    /// Cable lengths l1,..,ln (m).
    #[arg(long, allow_hyphen_values = true)]
    lengths: String,
    /// Carriage heights z1,..,zn (m).
    #[arg(long, allow_hyphen_values = true)]
    rails: String,
    /// Initial guess x,y,z[,roll,pitch,yaw]; default: centre of the workspace box, level.
    #[arg(long, allow_hyphen_values = true)]
    initial: Option<String>,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// Parses `a,b,c`, naming the option in errors.
fn parse_numbers(option: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .enumerate()
        .map(|(k, item)| {
            let item = item.trim();
            match item.parse::<f64>() {
                Ok(v) if v.is_finite() && v.abs() <= MAX_MAGNITUDE => Ok(v),
                Ok(v) if v.is_finite() => bail!(
                    "{option}: item {} is {v:e}, beyond the sanity bound of ±{MAX_MAGNITUDE:e}",
                    k + 1
                ),
                _ => bail!("{option}: item {} is not a finite number: {item:?}", k + 1),
            }
        })
        .collect()
}

fn parse_pose(option: &str, text: &str) -> Result<Pose> {
    let v = parse_numbers(option, text)?;
    match v.len() {
        3 => Ok(Pose::from_xyz_rpy([v[0], v[1], v[2]], [0.0; 3])),
        6 => Ok(Pose::from_xyz_rpy([v[0], v[1], v[2]], [v[3], v[4], v[5]])),
        n => bail!("{option}: expected x,y,z or x,y,z,roll,pitch,yaw, got {n} numbers"),
    }
}

/// One value per cable, named after `option`.
fn parse_per_cable(robot: &Robot, option: &str, text: &str) -> Result<Vec<f64>> {
    let v = parse_numbers(option, text)?;
    if v.len() != robot.cable_count() {
        bail!(
            "{option}: {} values given, robot {} has {} cables",
            v.len(),
            robot.name,
            robot.cable_count()
        );
    }
    Ok(v)
}

fn heights(robot: &Robot, rails: Option<&str>) -> Result<Vec<f64>> {
    let z = match rails {
        Some(text) => parse_per_cable(robot, "--rails", text)?,
        None => robot.home_heights(),
    };
    robot
        .check_heights(&z)
        .map_err(|e| anyhow::anyhow!("--{e}"))?;
    Ok(z)
}

fn load_robot(path: &Path) -> Result<Robot> {
    Robot::load(path).with_context(|| format!("robot file {}", path.display()))
}

fn pose_json(pose: &Pose) -> serde_json::Value {
    let q = pose.orientation.quaternion();
    json!({
        "position": [pose.position.x, pose.position.y, pose.position.z],
        "rpy": pose.rpy(),
        "quaternion_xyzw": [q.i, q.j, q.k, q.w],
    })
}

fn run_simulate(args: &SimulateArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let trajectory = Trajectory::load(&args.trajectory)?;
    let config = ThesisRuleConfig {
        threshold_m: args.threshold,
        step_m: args.dq,
        decision_period_s: args.decision_period,
        on_limit: match args.on_limit {
            OnLimitKind::Hold => OnLimit::Hold,
            OnLimitKind::Repulsive => OnLimit::Repulsive {
                gain: args.repulsive_gain,
                max_offset_m: args.repulsive_max_offset,
            },
        },
    };
    // The repulsive values are checked even when unused, so a typo never passes silently.
    let checked = ThesisRuleConfig {
        on_limit: OnLimit::Repulsive {
            gain: args.repulsive_gain,
            max_offset_m: args.repulsive_max_offset,
        },
        ..config
    };
    for candidate in [config, checked] {
        candidate
            .validate()
            .map_err(|e| anyhow::anyhow!("{}: {}", flag(e.field), e.reason))?;
    }
    let policy = match args.policy {
        PolicyKind::Thesis => Policy::Thesis(config),
        PolicyKind::Predictive => Policy::Predictive(PredictiveConfig {
            threshold_m: args.threshold,
            margin_m: args.margin,
            horizon_s: args.horizon,
            return_home: args.return_home,
        }),
    };
    policy
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: {}", flag(e.field), e.reason))?;
    let initial = heights(&robot, args.rails.as_deref())?;
    let run = simulate(&robot, &trajectory, &policy, &initial);
    let summary = serde_json::to_string_pretty(&run.summary)?;
    if let Some(path) = &args.summary {
        std::fs::write(path, format!("{summary}\n"))
            .with_context(|| format!("writing summary {}", path.display()))?;
    }
    if let Some(path) = &args.ticks {
        write_ticks(path, &run).with_context(|| format!("writing ticks {}", path.display()))?;
    }
    if args.json {
        say!("{summary}");
    } else {
        print_simulation(&robot, args, &run)?;
    }
    Ok(())
}

fn write_ticks(path: &Path, run: &Run) -> Result<()> {
    let mut out = csv::Writer::from_path(path)?;
    let n = run.summary.rails.initial_z.len();
    let mut header = vec!["t".to_owned()];
    header.extend((1..=n).map(|i| format!("z_{i}")));
    header.extend((1..=n).map(|i| format!("length_{i}")));
    header.extend(
        [
            "closest_i",
            "closest_j",
            "closest_distance",
            "feasible",
            "margin_n",
            "deviation_m",
        ]
        .map(String::from),
    );
    header.extend((1..=n).map(|i| format!("tension_{i}")));
    out.write_record(&header)?;
    for tick in &run.ticks {
        let mut row = vec![tick.t.to_string()];
        row.extend(tick.heights.iter().map(f64::to_string));
        row.extend(tick.lengths.iter().map(f64::to_string));
        row.push(tick.closest_pair.0[0].to_string());
        row.push(tick.closest_pair.0[1].to_string());
        row.push(tick.closest_pair.1.to_string());
        row.push(u8::from(tick.feasible).to_string());
        row.push(tick.margin_n.to_string());
        row.push(tick.deviation_m.to_string());
        row.extend(tick.tensions.iter().map(f64::to_string));
        out.write_record(&row)?;
    }
    out.flush()?;
    Ok(())
}

fn print_simulation(robot: &Robot, args: &SimulateArgs, run: &Run) -> Result<()> {
    let s = &run.summary;
    let list = |v: &[f64]| {
        v.iter()
            .map(|z| format!("{z:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    say!(
        "{} on {}: {} ticks, dt {} s, policy {}, threshold {} m",
        robot.name,
        args.trajectory.display(),
        s.ticks,
        s.dt,
        s.policy,
        s.threshold_m
    );
    say!(
        "carriage moves: {} (held at a limit: {})",
        s.events.len(),
        s.at_limit.len()
    );
    say!("initial heights (m): {}", list(&s.rails.initial_z));
    say!("final heights (m):   {}", list(&s.rails.final_z));
    say!("travel (m):          {}", list(&s.rails.travel_m));
    say!(
        "min cable-cable clearance: {:.4} m; ticks below threshold: {}",
        s.clearance.cable_cable_min_m,
        s.clearance.ticks_below_threshold
    );
    say!(
        "wrench-feasible ticks: {}/{}",
        s.tension.feasible_ticks,
        s.ticks
    );
    say!(
        "tensions {:.2}..{:.2} N, largest step {:.3} N, smallest margin {:.3} N",
        s.tension.min_n,
        s.tension.max_n,
        s.tension.max_step_n,
        s.tension.min_margin_n
    );
    say!(
        "max trajectory deviation: {} m",
        s.trajectory.max_deviation_m
    );
    if let Some(path) = &args.summary {
        say!("summary: {}", path.display());
    }
    Ok(())
}

fn run_ik(args: &IkArgs) -> Result<()> {
    let (robot, pose, z, g) = args.at.load()?;
    let feasible = TensionAllocator::new(&robot, Objective::MinimumNorm).is_feasible(&g.structure);
    if args.json {
        let out = json!({
            "robot": robot.name,
            "pose": pose_json(&pose),
            "rails": z,
            "lengths": g.lengths,
            "unit_vectors": g.directions.column_iter().map(|c| [c[0], c[1], c[2]]).collect::<Vec<_>>(),
            "structure_matrix": g.structure.row_iter().map(|r| r.iter().copied().collect::<Vec<_>>()).collect::<Vec<_>>(),
            "wrench_feasible": feasible,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        say!("{:<10} {:>10} {:>10}", "cable", "z (m)", "length (m)");
        for (i, cable) in robot.cables.iter().enumerate() {
            say!("{:<10} {:>10.4} {:>10.6}", cable.name, z[i], g.lengths[i]);
        }
        say!("wrench-feasible: {}", if feasible { "yes" } else { "no" });
    }
    Ok(())
}

fn run_fk(args: &FkArgs) -> Result<()> {
    let robot = load_robot(&args.robot)?;
    let lengths = parse_per_cable(&robot, "--lengths", &args.lengths)?;
    if let Some(k) = lengths.iter().position(|&l| l <= 0.0) {
        bail!("--lengths: item {} must be > 0, got {}", k + 1, lengths[k]);
    }
    let z = heights(&robot, Some(&args.rails))?;
    let initial = match &args.initial {
        Some(text) => parse_pose("--initial", text)?,
        None => Pose::from_position(robot.workspace_box.center()),
    };
    let sol = ForwardKinematics::new(&robot).solve(
        &robot,
        &lengths,
        &z,
        &initial,
        &FkOptions::new(&robot),
    );
    if args.json {
        let out = json!({
            "pose": pose_json(&sol.pose),
            "iterations": sol.iterations,
            "residual_norm": sol.residual_norm,
            "converged": sol.converged,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        let p = sol.pose.position;
        let [r, pi, y] = sol.pose.rpy();
        say!("position (m): {:.9} {:.9} {:.9}", p.x, p.y, p.z);
        say!("rpy (rad):    {r:.9} {pi:.9} {y:.9}");
        say!(
            "{} after {} iterations, residual {:.3e} m",
            if sol.converged {
                "converged"
            } else {
                "NOT converged"
            },
            sol.iterations,
            sol.residual_norm
        );
    }
    Ok(())
}

fn run_tension(args: &TensionArgs) -> Result<()> {
    let (robot, pose, z, g) = args.at.load()?;
    let mut allocator = TensionAllocator::new(&robot, args.objective);
    let a = allocator.solve(&g.structure, args.method);
    if !a.solved {
        bail!("tension: no solver found tensions at this pose (numerical failure); no verdict");
    }
    if args.json {
        let out = json!({
            "robot": robot.name,
            "pose": pose_json(&pose),
            "rails": z,
            "method": a.method.name(),
            "tensions": a.tensions,
            "feasible": a.feasible,
            "margin": a.margin.is_finite().then_some(a.margin),
            "binding": a.binding,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        say!("{:<10} {:>12} {:>8}", "cable", "tension (N)", "binds");
        for (i, cable) in robot.cables.iter().enumerate() {
            let binds = match a.binding[i] {
                Binding::Free => "",
                Binding::Lower => "min",
                Binding::Upper => "max",
            };
            say!("{:<10} {:>12.6} {:>8}", cable.name, a.tensions[i], binds);
        }
        say!(
            "{} (method {}), margin {:.6} N",
            if a.feasible { "feasible" } else { "INFEASIBLE" },
            a.method.name(),
            a.margin
        );
    }
    Ok(())
}

fn run_workspace(args: &WorkspaceArgs) -> Result<()> {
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Simulate(args) => run_simulate(args),
        Command::Ik(args) => run_ik(args),
        Command::Fk(args) => run_fk(args),
        Command::Tension(args) => run_tension(args),
        Command::Workspace(args) => run_workspace(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that went away (`cdpm … | head`) is not an error of ours.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
