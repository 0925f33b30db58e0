//! The plant's e-stop, no DDS: it latches. An `estop` true stops the plant until an explicit
//! reset (`~/reset_estop`); a `false` alone never releases it, it only says the button is out
//! again (and, with a dead-man heartbeat, that the e-stop is still there). The plant starts
//! latched, as a machine does after power-up.

use std::time::{Duration, Instant};

/// Why the e-stop is latched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Latched {
    /// Not reset since the plant started.
    NotReset,
    /// Not reset since the node was deactivated (a managed node's `deactivate`).
    Deactivated,
    /// An `estop` true came.
    Pressed,
    /// With `estop_heartbeat_s` set, no `estop` false came within it.
    HeartbeatLost {
        /// How long since the last one (or since the reset), s.
        silent_s: f64,
    },
}

impl std::fmt::Display for Latched {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotReset => write!(f, "estop: not reset since the plant started"),
            Self::Deactivated => write!(f, "estop: not reset since the plant was deactivated"),
            Self::Pressed => write!(f, "estop"),
            Self::HeartbeatLost { silent_s } => {
                write!(f, "estop: no heartbeat for {silent_s:.3} s")
            }
        }
    }
}

/// The e-stop's state.
#[derive(Debug, Clone)]
pub struct Estop {
    latched: Option<Latched>,
    /// Whether the last `estop` sample was true: the button is still pressed.
    pressed: bool,
    /// The dead-man period, if there is one.
    heartbeat: Option<Duration>,
    /// The last `estop` false, or the last reset: the dead-man counts from the later.
    alive_since: Option<Instant>,
    /// Until when a reset is refused: an e-stop published before the plant started reaches it
    /// once discovery has matched its publisher, which takes a moment.
    listening_until: Option<Instant>,
}

/// How a reset refused while the plant still listens for a standing e-stop begins: worth
/// asking again.
pub const STILL_LISTENING: &str = "listening for a standing e-stop";

impl Estop {
    /// Latched until reset; `heartbeat_s` > 0 needs an `estop` false at least that often.
    pub fn new(heartbeat_s: f64) -> Self {
        let mut estop = Self {
            latched: Some(Latched::NotReset),
            pressed: false,
            heartbeat: None,
            alive_since: None,
            listening_until: None,
        };
        estop.set_heartbeat(heartbeat_s);
        estop
    }

    /// Refuses resets until `until`, while the plant listens for a standing e-stop.
    pub fn listen_until(&mut self, until: Instant) {
        self.listening_until = Some(until);
    }

    /// The dead-man period from now on (0: none).
    pub fn set_heartbeat(&mut self, heartbeat_s: f64) {
        self.heartbeat = (heartbeat_s > 0.0).then(|| Duration::from_secs_f64(heartbeat_s));
    }

    /// An `estop` sample at `now`.
    pub fn sample(&mut self, stop: bool, now: Instant) {
        self.pressed = stop;
        if stop {
            self.latched = Some(Latched::Pressed);
        } else {
            self.alive_since = Some(now);
        }
    }

    /// Latches as after power-up: a deactivated node moves again only once reset after its
    /// next activation. A latch already there keeps its cause.
    pub fn deactivated(&mut self) {
        self.latched.get_or_insert(Latched::Deactivated);
    }

    /// The reset at `now`: refused, with the reason, while the plant still listens for a
    /// standing e-stop, while `estop` is still true, or while the dead-man has no recent
    /// heartbeat.
    pub fn reset(&mut self, now: Instant) -> Result<String, String> {
        if let Some(until) = self.listening_until.filter(|until| now < *until) {
            return Err(format!(
                "{STILL_LISTENING} for {:.3} s more: reset again then",
                (until - now).as_secs_f64()
            ));
        }
        if self.pressed {
            return Err("estop is still true: release it (publish false), then reset".into());
        }
        if self.heartbeat.is_some() {
            match (self.alive_since, self.silence(now)) {
                (None, _) => {
                    return Err(
                        "no estop heartbeat (false) has come, and estop_heartbeat_s asks for one"
                            .into(),
                    );
                }
                (_, Some(silent_s)) => {
                    return Err(format!(
                        "no estop heartbeat (false) for {silent_s:.3} s, more than estop_heartbeat_s"
                    ));
                }
                _ => {}
            }
        }
        self.alive_since = Some(now);
        Ok(match self.latched.take() {
            Some(cause) => format!("released (latched by {cause})"),
            None => "not latched: nothing to reset".into(),
        })
    }

    /// Why the plant must stay stopped at `now`, if it must: latching on a lost heartbeat.
    pub fn latched(&mut self, now: Instant) -> Option<Latched> {
        if self.latched.is_none()
            && let Some(silent_s) = self.silence(now)
        {
            self.latched = Some(Latched::HeartbeatLost { silent_s });
        }
        self.latched
    }

    /// How long the dead-man has gone without a heartbeat at `now`, when that is too long.
    fn silence(&self, now: Instant) -> Option<f64> {
        let period = self.heartbeat?;
        let silent = now.saturating_duration_since(self.alive_since?);
        (silent > period).then_some(silent.as_secs_f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(start: Instant, s: f64) -> Instant {
        start + Duration::from_secs_f64(s)
    }

    #[test]
    fn it_starts_latched_and_only_a_reset_releases_it() {
        let t0 = Instant::now();
        let mut estop = Estop::new(0.0);
        assert_eq!(estop.latched(t0), Some(Latched::NotReset));
        // A false alone releases nothing, before or after a press.
        estop.sample(false, at(t0, 0.1));
        assert_eq!(estop.latched(at(t0, 0.1)), Some(Latched::NotReset));
        assert_eq!(
            estop.reset(at(t0, 0.2)),
            Ok("released (latched by estop: not reset since the plant started)".into())
        );
        assert_eq!(estop.latched(at(t0, 0.2)), None);
        estop.sample(true, at(t0, 1.0));
        assert_eq!(estop.latched(at(t0, 1.0)), Some(Latched::Pressed));
        estop.sample(false, at(t0, 1.1));
        assert_eq!(estop.latched(at(t0, 5.0)), Some(Latched::Pressed));
        assert!(estop.reset(at(t0, 5.0)).is_ok());
        assert_eq!(estop.latched(at(t0, 5.0)), None);
        assert_eq!(
            estop.reset(at(t0, 6.0)),
            Ok("not latched: nothing to reset".into())
        );
    }

    #[test]
    fn a_reset_is_refused_while_the_plant_listens_for_a_standing_estop() {
        let t0 = Instant::now();
        let mut estop = Estop::new(0.0);
        estop.listen_until(at(t0, 1.0));
        assert_eq!(
            estop.reset(at(t0, 0.25)),
            Err(format!(
                "{STILL_LISTENING} for 0.750 s more: reset again then"
            ))
        );
        assert!(estop.reset(at(t0, 1.0)).is_ok());
    }

    #[test]
    fn a_reset_is_refused_while_the_estop_is_still_true() {
        let t0 = Instant::now();
        let mut estop = Estop::new(0.0);
        estop.sample(true, t0);
        assert_eq!(
            estop.reset(t0),
            Err("estop is still true: release it (publish false), then reset".into())
        );
        assert_eq!(estop.latched(t0), Some(Latched::Pressed));
    }

    #[test]
    fn the_dead_man_latches_when_the_heartbeat_stops() {
        let t0 = Instant::now();
        let mut estop = Estop::new(0.5);
        assert_eq!(
            estop.reset(t0),
            Err("no estop heartbeat (false) has come, and estop_heartbeat_s asks for one".into())
        );
        estop.sample(false, at(t0, 0.4));
        assert!(estop.reset(at(t0, 0.45)).is_ok());
        // Heartbeats every 0.4 s keep it released.
        for k in 2..6 {
            let t = at(t0, 0.4 * f64::from(k));
            estop.sample(false, t);
            assert_eq!(estop.latched(t), None, "heartbeat {k}");
        }
        // Silent for more than 0.5 s after the last one (at 2.0 s): latched, and a heartbeat
        // coming back does not release it.
        let latched = estop.latched(at(t0, 2.6));
        assert!(
            matches!(latched, Some(Latched::HeartbeatLost { silent_s }) if (silent_s - 0.6).abs() < 1e-9),
            "{latched:?}"
        );
        estop.sample(false, at(t0, 2.7));
        assert!(matches!(
            estop.latched(at(t0, 2.7)),
            Some(Latched::HeartbeatLost { .. })
        ));
        assert!(estop.reset(at(t0, 2.8)).is_ok());
        // A reset with the heartbeat silent is refused.
        let refused = estop.reset(at(t0, 4.0)).unwrap_err();
        assert!(
            refused.starts_with("no estop heartbeat (false) for 1.200 s"),
            "{refused}"
        );
    }
}
