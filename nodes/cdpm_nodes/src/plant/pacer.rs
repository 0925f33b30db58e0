//! The plant's timing policy: when a realtime tick ends.

/// Realtime ticks from a thread of its own: tokio's timers round to whole milliseconds, too
/// coarse at 1 kHz, where `thread::sleep` keeps to tens of microseconds. The first tick comes
/// after one period, so tick 0 lasts as long as any other; a late tick delays the next ones.
/// In lockstep there is none and no tick ever ends.
pub(crate) struct Pacer {
    ticks: Option<tokio::sync::mpsc::Receiver<()>>,
}

/// When the period after the one that started at `start` begins, woken at `now`: one period
/// on, or, if that is already past (the thread woke late), a period from now, so that late
/// ticks are skipped rather than bunched.
pub fn next_period_start(
    start: std::time::Instant,
    period: std::time::Duration,
    now: std::time::Instant,
) -> std::time::Instant {
    if start + period < now {
        now + period
    } else {
        start + period
    }
}

impl Pacer {
    pub(crate) fn start(period: std::time::Duration, realtime: bool) -> Self {
        if !realtime {
            return Self { ticks: None };
        }
        let (sender, ticks) = tokio::sync::mpsc::channel(1);
        std::thread::spawn(move || {
            let mut next = std::time::Instant::now() + period;
            loop {
                std::thread::sleep(next.saturating_duration_since(std::time::Instant::now()));
                match sender.try_send(()) {
                    Err(tokio::sync::mpsc::error::TrySendError::Closed(())) => return,
                    // Full: the plant is still on the last tick; this one is merged into it.
                    Ok(()) | Err(tokio::sync::mpsc::error::TrySendError::Full(())) => {}
                }
                next = next_period_start(next, period, std::time::Instant::now());
            }
        });
        Self { ticks: Some(ticks) }
    }

    /// The end of the current tick.
    pub(crate) async fn tick(&mut self) {
        match &mut self.ticks {
            // The sender lives as long as this receiver.
            Some(ticks) => drop(ticks.recv().await),
            None => futures::future::pending().await,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    #[test]
    fn a_late_wake_up_skips_to_a_period_from_now_instead_of_bunching_ticks() {
        let start = Instant::now();
        let period = Duration::from_millis(10);
        assert_eq!(
            next_period_start(start, period, start + Duration::from_millis(3)),
            start + period
        );
        let late = start + Duration::from_millis(25);
        assert_eq!(next_period_start(start, period, late), late + period);
    }
}
