//! The graph in real time at a control rate: `default.yaml`'s graph (second-order carriages,
//! the predictive rule) on the circular trajectory three times over (60 s), every topic
//! recorded, as processes and composed. It
//! reports the plant's deadline misses (ticks whose winch command came after the next tick
//! started), the latency from a tick's `pose_cmd` publication to the plant's receipt of its
//! `winch_cmd` (p50, p99, max), and each process's CPU share (of one core) and peak RSS.
//! Beside each run, a bare thread that only sleeps from period to period shows what the
//! machine itself allows: how often it wakes more than a period late.
//! Each run is in a private network namespace (`unshare -rn`, loopback only).
//!
//! `cargo build --release --workspace && cargo bench -p cdpm_launch --bench graph_realtime` runs compose at 1 kHz and processes at
//! 500 Hz and 1 kHz, 60 s each; `CDPM_BENCH_SECONDS` shortens the runs, and
//! `CDPM_BENCH_RUNS=compose@1000,processes@500` picks them. The table goes to stdout and
//! `target/graph_realtime.json`.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The circular trajectory `laps` times, one lap after the other.
fn laps(dir: &Path, laps: usize) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("params/trajectories/circular.csv")).unwrap();
    let mut lines = text.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    let rows: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).collect();
    for lap in 0..laps {
        for (k, row) in rows.iter().enumerate() {
            let (_, rest) = row.split_once(',').unwrap();
            let t = (lap * rows.len() + k) as f64 * 0.1;
            out.push_str(&format!("{t:.1},{rest}\n"));
        }
    }
    let path = dir.join("circular_laps.csv");
    std::fs::write(&path, out).unwrap();
    path
}

fn launch_file(dir: &Path, rate_hz: f64, seconds: f64) -> PathBuf {
    let trajectory = laps(dir, (seconds / 20.0).ceil() as usize);
    let robot = repo().join("params/robots/thesis_8cable.yaml");
    let text = format!(
        "namespace: /cdpm
nodes:
  - executable: cdpm_plant
    params: {{robot_file: {robot}, mode: realtime, rate_hz: {rate_hz}, ticks: {ticks},
             rail_model: second_order, command_timeout_s: 0.5,
             initial_pose: [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]}}
  - executable: cdpm_trajectory
    params: {{trajectory_file: {trajectory}}}
  - executable: cdpm_collision_monitor
    params: {{robot_file: {robot}, threshold_m: 0.132}}
  - executable: cdpm_reconfiguration
    params: {{robot_file: {robot}, policy: predictive, threshold_m: 0.132,
             rail_model: second_order, trajectory_file: {trajectory}}}
  - executable: cdpm_kinematics
    params: {{robot_file: {robot}, rail_model: second_order, rate_hz: {rate_hz}}}
  - executable: cdpm_tension
    params: {{robot_file: {robot}, rail_model: second_order, rate_hz: {rate_hz}}}
scenario:
  ends_with: cdpm_plant
  timeout_s: {timeout}
",
        robot = robot.display(),
        trajectory = trajectory.display(),
        ticks = (rate_hz * seconds).round() as u64,
        timeout = seconds * 3.0 + 60.0,
    );
    let path = dir.join("realtime.yaml");
    std::fs::write(&path, text).unwrap();
    path
}

/// CPU time (s) and peak RSS (KiB) of a process, from /proc.
fn usage(pid: u32) -> Option<(f64, u64)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name in parentheses: utime and stime are the 12th and 13th.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let peak = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .trim_end_matches(" kB")
        .parse()
        .ok()?;
    // USER_HZ is 100 on Linux.
    Some((ticks / 100.0, peak))
}

/// The cdpm processes running now, by pid: their executable's name.
fn cdpm_processes() -> BTreeMap<u32, String> {
    let mut found = BTreeMap::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let argv0 = cmdline.split(|b| *b == 0).next().unwrap_or_default();
        let name = String::from_utf8_lossy(argv0)
            .rsplit('/')
            .next()
            .unwrap_or_default()
            .to_owned();
        if name.starts_with("cdpm_") {
            found.insert(pid, name);
        }
    }
    found
}

/// What this machine itself allows at a rate: a bare thread that only sleeps to each period's
/// start, as the plant's pacer does, run beside the graph so that both see the same host. A
/// wake-up more than a period late is a tick that would be missed with no work at all.
struct Floor {
    stop: Arc<AtomicBool>,
    sleeper: std::thread::JoinHandle<Vec<Duration>>,
}

impl Floor {
    fn start(rate_hz: f64) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        let running = stop.clone();
        let sleeper = std::thread::spawn(move || {
            let mut lateness = Vec::new();
            let mut start = Instant::now();
            while !running.load(Ordering::Relaxed) {
                let scheduled = start + period;
                std::thread::sleep(scheduled.saturating_duration_since(Instant::now()));
                let now = Instant::now();
                lateness.push(now - scheduled);
                start = cdpm_nodes::plant::tick_start(scheduled, period, now);
            }
            lateness
        });
        Self { stop, sleeper }
    }

    /// Periods, how many woke more than a period late, and the p99 lateness in ms.
    fn finish(self, rate_hz: f64) -> (u64, u64, f64) {
        self.stop.store(true, Ordering::Relaxed);
        let mut lateness = self.sleeper.join().unwrap();
        lateness.sort();
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        let late = lateness.iter().filter(|l| **l > period).count() as u64;
        let p99 = lateness
            .get(lateness.len() * 99 / 100)
            .map_or(0.0, |l| l.as_secs_f64() * 1e3);
        (lateness.len() as u64, late, p99)
    }
}

struct Outcome {
    /// The bare sleeper beside the run: periods, late wake-ups, p99 lateness (ms).
    floor: (u64, u64, f64),
    ticks: u64,
    missed: u64,
    held: u64,
    latency_ms: [f64; 3],
    /// Per executable: CPU share of one core over the run, peak RSS in MiB.
    processes: BTreeMap<String, (f64, f64)>,
}

/// `ran N ticks; done: H held, M missed; pose_cmd to winch_cmd latency p50 a ms, p99 b ms, max c ms`
fn parse_plant_line(line: &str) -> Option<(u64, u64, u64, [f64; 3])> {
    let rest = line.split("ran ").nth(1)?;
    let number = |s: &str| s.trim().split(' ').next()?.parse::<f64>().ok();
    let ticks = number(rest)? as u64;
    let held = number(rest.split("done: ").nth(1)?)? as u64;
    let missed = number(rest.split("held, ").nth(1)?)? as u64;
    let ms = |key: &str| number(rest.split(key).nth(1)?);
    Some((ticks, held, missed, [ms("p50 ")?, ms("p99 ")?, ms("max ")?]))
}

fn run(mode: &str, rate_hz: f64, seconds: f64) -> Outcome {
    let dir = tempfile::tempdir().unwrap();
    let file = launch_file(dir.path(), rate_hz, seconds);
    let launch = format!(
        "ip link set lo up; exec {} {} --runs {}{}",
        env!("CARGO_BIN_EXE_cdpm_launch"),
        file.display(),
        dir.path().display(),
        if mode == "compose" { " --compose" } else { "" }
    );
    let before: Vec<u32> = cdpm_processes().into_keys().collect();
    let floor = Floor::start(rate_hz);
    let mut child = Command::new("unshare")
        .args(["-rn", "sh", "-c", &launch])
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("unshare (util-linux)");
    let stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
            .find_map(|l| parse_plant_line(&l).filter(|_| l.contains("cdpm_plant")))
    });
    let started = Instant::now();
    let mut last: BTreeMap<u32, (String, f64, u64)> = BTreeMap::new();
    while child.try_wait().unwrap().is_none() {
        for (pid, name) in cdpm_processes() {
            if before.contains(&pid) {
                continue;
            }
            if let Some((cpu, peak)) = usage(pid) {
                last.insert(pid, (name, cpu, peak));
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let wall = started.elapsed().as_secs_f64();
    let floor = floor.finish(rate_hz);
    let status = child.wait().unwrap();
    let (ticks, held, missed, latency_ms) = reader.join().unwrap().unwrap_or_else(|| {
        panic!("{mode} at {rate_hz} Hz: no final line from the plant ({status})")
    });
    let processes = last
        .into_values()
        .map(|(name, cpu, peak)| (name, (cpu / wall, peak as f64 / 1024.0)))
        .collect();
    Outcome {
        floor,
        ticks,
        missed,
        held,
        latency_ms,
        processes,
    }
}

fn main() {
    cdpm_test_harness::binaries::assert_fresh_beside(
        env!("CARGO_BIN_EXE_cdpm_launch"),
        cdpm_launch::launch_file::EXECUTABLES,
        "cargo build --release --workspace",
    );
    // `cargo bench` passes `--bench`; filters are not supported.
    let seconds: f64 = std::env::var("CDPM_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let runs = std::env::var("CDPM_BENCH_RUNS")
        .unwrap_or_else(|_| "compose@1000,processes@500,processes@1000".to_owned());
    let mut report = Vec::new();
    println!(
        "| mode | rate | ticks | missed | held | latency p50 / p99 / max (ms) | CPU (of one core) and peak RSS per process | bare sleeper: late wake-ups, p99 lateness |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for spec in runs.split(',') {
        let (mode, rate) = spec.split_once('@').expect("mode@rate_hz");
        let rate_hz: f64 = rate.parse().expect("a rate in Hz");
        let outcome = run(mode, rate_hz, seconds);
        let processes: Vec<String> = outcome
            .processes
            .iter()
            .map(|(name, (cpu, rss))| format!("{name} {:.0} % {rss:.0} MiB", cpu * 100.0))
            .collect();
        let [p50, p99, max] = outcome.latency_ms;
        let (periods, late, late_p99) = outcome.floor;
        println!(
            "| {mode} | {rate_hz} Hz | {} | {} ({:.3} %) | {} | {p50:.3} / {p99:.3} / {max:.3} | {} | {late} of {periods} ({:.3} %), {late_p99:.3} ms |",
            outcome.ticks,
            outcome.missed,
            100.0 * outcome.missed as f64 / outcome.ticks as f64,
            outcome.held,
            processes.join(", "),
            100.0 * late as f64 / periods as f64,
        );
        report.push(serde_json::json!({
            "mode": mode, "rate_hz": rate_hz, "seconds": seconds, "ticks": outcome.ticks,
            "missed": outcome.missed, "held": outcome.held,
            "latency_ms": {"p50": p50, "p99": p99, "max": max},
            "bare_sleeper": {"periods": periods, "late": late, "p99_lateness_ms": late_p99},
            "processes": outcome.processes.iter().map(|(name, (cpu, rss))| {
                (name.clone(), serde_json::json!({"cpu_share": cpu, "peak_rss_mib": rss}))
            }).collect::<serde_json::Map<_, _>>(),
        }));
    }
    let out = repo().join("target/graph_realtime.json");
    std::fs::write(&out, serde_json::to_string_pretty(&report).unwrap()).unwrap();
}
