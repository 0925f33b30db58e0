//! The launcher's live status line on a terminal: the tick, the run's time, how long the
//! platform held, the closest pair now and the worst tension margin so far. Quiet when stderr is
//! not a terminal (a log file, CI), where only the summary line at the end is printed.

use std::fmt;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How often the line is redrawn.
const REDRAW: Duration = Duration::from_millis(200);

/// What the line says.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveStatus {
    /// Ticks recorded.
    pub ticks: usize,
    /// The run's time at the newest tick, s.
    pub time_s: f64,
    /// Ticks the platform held for, and their length, s.
    pub held_s: f64,
    /// The closest pair at the newest clearance, and its distance (m).
    pub closest: Option<(String, f64)>,
    /// The smallest tension margin so far, N.
    pub worst_margin_n: Option<f64>,
}

impl fmt::Display for LiveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "tick {} · {:.1} s · held {:.1} s",
            self.ticks, self.time_s, self.held_s
        )?;
        if let Some((pair, distance)) = &self.closest {
            write!(f, " · closest {pair} {distance:.3} m")?;
        }
        if let Some(margin) = self.worst_margin_n {
            write!(f, " · worst margin {margin:.1} N")?;
        }
        Ok(())
    }
}

/// The line, drawn on stderr if it is a terminal.
pub struct StatusLine {
    bar: indicatif::ProgressBar,
    drawn: Instant,
}

impl StatusLine {
    /// A line for a run of `ticks` ticks (0: until stopped).
    pub fn new(ticks: u64) -> Self {
        let bar = if !std::io::stderr().is_terminal() {
            indicatif::ProgressBar::hidden()
        } else if ticks == 0 {
            indicatif::ProgressBar::new_spinner()
        } else {
            let bar = indicatif::ProgressBar::new(ticks);
            let style = indicatif::ProgressStyle::with_template("{bar:20} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            bar.set_style(style);
            bar
        };
        Self {
            bar,
            drawn: Instant::now() - REDRAW,
        }
    }

    /// Redraws the line with `status` (at most every [`REDRAW`]).
    pub fn show(&mut self, status: impl FnOnce() -> LiveStatus) {
        if self.bar.is_hidden() || self.drawn.elapsed() < REDRAW {
            return;
        }
        self.drawn = Instant::now();
        let status = status();
        self.bar.set_position(status.ticks as u64);
        self.bar.set_message(status.to_string());
    }

    /// Clears the line for what is printed after the run.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_says_the_tick_time_holds_closest_pair_and_worst_margin() {
        let status = LiveStatus {
            ticks: 123,
            time_s: 12.25,
            held_s: 0.6,
            closest: Some(("cable_1–cable_2".into(), 0.14049)),
            worst_margin_n: Some(37.66),
        };
        assert_eq!(
            status.to_string(),
            "tick 123 · 12.2 s · held 0.6 s · closest cable_1–cable_2 0.140 m · worst margin 37.7 N"
        );
        let bare = LiveStatus {
            closest: None,
            worst_margin_n: None,
            ..status
        };
        assert_eq!(bare.to_string(), "tick 123 · 12.2 s · held 0.6 s");
    }
}
