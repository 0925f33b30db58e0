//! QoS by purpose. Every publisher is reliable, so reliable and best-effort subscribers both
//! match; what a subscription asks for depends on what the data is.

pub mod overrides;

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};

/// What a topic carries, which fixes its QoS.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Purpose {
    /// Messages of a run that must not be lost, between our own nodes (per-tick commands and
    /// states, reconfiguration events): reliable, keep-last [`LOCKSTEP_DEPTH`], transient-local
    /// so that a node that matches late still gets what it missed (a volatile subscriber
    /// elsewhere, such as `ros2 topic echo`, matches too).
    Lockstep,
    /// Commands from outside the graph (the e-stop): reliable, volatile, keep-last 10, so any
    /// reliable publisher matches.
    Command,
    /// A stream where the newest sample counts (trackers, an operator's target pose):
    /// subscriptions best effort, keep-last 5, so best-effort publishers match too.
    Sensor,
    /// State that late joiners need (`/tf_static`, the robot description): reliable,
    /// transient-local; publishers keep their last sample, subscriptions the last 100.
    Latched,
    /// Sim time: published reliable; subscribed best effort keep-last 1, as rclcpp's
    /// `ClockQoS`, so a best-effort publisher elsewhere matches too.
    Clock,
    /// Status and events (diagnostics, tf, reconfiguration events): reliable, keep-last 100.
    Status,
    /// Log lines on `/rosout`: reliable, transient-local, keep-last 1000, rcl's rosout QoS, so
    /// a console or recorder that joins late still gets the last lines.
    Log,
}

/// Depth of lockstep queues, transient-local: a node or recorder that matches late (discovery
/// on a loaded machine can take seconds, longer than a lockstep run) still gets the ticks it
/// missed, up to 100 s at 10 Hz.
pub const LOCKSTEP_DEPTH: usize = 1000;

/// Depth of `/rosout` history, as rcl's.
pub const LOG_DEPTH: usize = 1000;

/// Depth of command queues (the e-stop).
pub const COMMAND_DEPTH: usize = 10;

fn profile(reliable: bool, durability: Durability, depth: usize) -> QosProfile {
    let reliability = if reliable {
        Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        }
    } else {
        Reliability::BestEffort
    };
    QosProfile::subscription_default()
        .reliability(reliability)
        .durability(durability)
        .history(History::KeepLast { depth })
}

impl Purpose {
    /// QoS of our publishers on such a topic.
    pub fn publisher(self) -> QosProfile {
        match self {
            Self::Lockstep => profile(true, Durability::TransientLocal, LOCKSTEP_DEPTH),
            Self::Command => profile(true, Durability::Volatile, COMMAND_DEPTH),
            Self::Sensor | Self::Clock => profile(true, Durability::Volatile, 5),
            Self::Latched => profile(true, Durability::TransientLocal, 1),
            Self::Status => profile(true, Durability::Volatile, 100),
            Self::Log => profile(true, Durability::TransientLocal, LOG_DEPTH),
        }
    }

    /// How many of each publisher's samples a subscription that joins late still gets: the
    /// publisher's history on a transient-local topic, none on a volatile one.
    pub fn kept_for_late_joiners(self) -> usize {
        match self {
            Self::Lockstep => LOCKSTEP_DEPTH,
            Self::Log => LOG_DEPTH,
            Self::Latched => 1,
            Self::Command | Self::Sensor | Self::Clock | Self::Status => 0,
        }
    }

    /// QoS of our subscriptions to such a topic.
    pub fn subscription(self) -> QosProfile {
        match self {
            Self::Lockstep => profile(true, Durability::TransientLocal, LOCKSTEP_DEPTH),
            Self::Command => profile(true, Durability::Volatile, COMMAND_DEPTH),
            Self::Sensor => profile(false, Durability::Volatile, 5),
            Self::Clock => profile(false, Durability::Volatile, 1),
            // Deep enough for every publisher of a latched topic (tf2's static listener: 100).
            Self::Latched => profile(true, Durability::TransientLocal, 100),
            Self::Status => profile(true, Durability::Volatile, 100),
            Self::Log => profile(true, Durability::TransientLocal, LOG_DEPTH),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Purpose; 7] = [
        Purpose::Lockstep,
        Purpose::Command,
        Purpose::Sensor,
        Purpose::Latched,
        Purpose::Clock,
        Purpose::Status,
        Purpose::Log,
    ];

    #[test]
    fn every_publisher_is_reliable() {
        for purpose in ALL {
            assert!(matches!(
                purpose.publisher().reliability,
                Reliability::Reliable { .. }
            ));
        }
    }

    #[test]
    fn lockstep_is_reliable_and_deep_sensors_best_effort_latched_transient_local() {
        let lockstep = Purpose::Lockstep.subscription();
        assert!(matches!(lockstep.reliability, Reliability::Reliable { .. }));
        assert!(matches!(lockstep.history, History::KeepLast { depth } if depth >= 10));
        assert_eq!(
            Purpose::Sensor.subscription().reliability,
            Reliability::BestEffort
        );
        assert_eq!(
            Purpose::Clock.subscription().reliability,
            Reliability::BestEffort
        );
        for qos in [
            Purpose::Latched.publisher(),
            Purpose::Latched.subscription(),
        ] {
            assert_eq!(qos.durability, Durability::TransientLocal);
        }
    }
}
