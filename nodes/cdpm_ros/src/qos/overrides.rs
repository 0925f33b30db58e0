//! `qos_overrides` parameters, as rclcpp reads them:
//! `qos_overrides.<topic>.<publisher|subscription>.<policy>`, the topic fully qualified as the
//! node resolves it (`/cdpm/joint_states`). They are read once at start (read-only, as in rclcpp)
//! and change every publisher or subscription the node opens on that topic. An override for a
//! topic the node never opens changes nothing, as in rclcpp, where it is never declared.
//!
//! Policies and values are rclcpp's: `reliability` (`reliable`, `best_effort`,
//! `system_default`), `durability` (`volatile`, `transient_local`, `system_default`), `history`
//! (`keep_last`, `keep_all`, `system_default`), `depth`, `deadline`, `lifespan` (publishers),
//! `liveliness` (`automatic`, `manual_by_topic`, `system_default`), `liveliness_lease_duration`
//! (durations in integer nanoseconds, 0 for rmw's default, infinite) and
//! `avoid_ros_namespace_conventions` (only `false`: every topic here follows them).

use std::time::Duration;

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Liveliness, Reliability, WhenFull};

use crate::params::{ParamError, ParamValue};

/// Every override's parameter name starts so.
pub const PREFIX: &str = "qos_overrides.";

/// Which endpoints of a topic an override changes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Entity {
    /// The node's publishers.
    Publisher,
    /// The node's subscriptions.
    Subscription,
}

impl Entity {
    fn name(self) -> &'static str {
        match self {
            Self::Publisher => "publisher",
            Self::Subscription => "subscription",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum HistoryKind {
    KeepLast,
    KeepAll,
}

/// One policy's value. Durations are `None` for infinite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Policy {
    Reliability(Reliability),
    Durability(Durability),
    History(HistoryKind),
    Depth(usize),
    Deadline(Option<Duration>),
    Lifespan(Option<Duration>),
    Liveliness(Liveliness),
    LivelinessLeaseDuration(Option<Duration>),
    AvoidRosNamespaceConventions,
}

#[derive(Clone, Debug, PartialEq)]
struct Override {
    topic: String,
    entity: Entity,
    policy: Policy,
    /// The parameter, for the log line that says what changed.
    name: String,
    value: String,
}

/// An override a wildcard block gave for `topic` that does not parse.
#[derive(Clone, Debug, PartialEq)]
struct Refused {
    topic: String,
    origin: String,
    name: String,
    reason: String,
}

/// A node's `qos_overrides`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct QosOverrides {
    overrides: Vec<Override>,
    /// Bad ones from wildcard blocks: as in rclcpp, an error only for a node that opens their
    /// topic (any other node never declares them).
    refused: Vec<Refused>,
}

/// Whether `name` is a `qos_overrides` parameter.
pub fn is_override(name: &str) -> bool {
    name.starts_with(PREFIX)
}

/// The topic of the override parameter `name`, if it names one.
pub fn topic_of(name: &str) -> Option<&str> {
    let rest = name.strip_prefix(PREFIX)?;
    let mut parts = rest.rsplitn(3, '.');
    let (_, _, topic) = (parts.next()?, parts.next()?, parts.next()?);
    topic.starts_with('/').then_some(topic)
}

impl QosOverrides {
    /// Keeps `name`, from a wildcard block at `origin`, refused for `reason`: it stops a node
    /// only when the node opens `topic` ([`Self::check`]).
    pub fn refuse(&mut self, topic: &str, origin: &str, name: &str, reason: &str) {
        self.refused.push(Refused {
            topic: topic.to_owned(),
            origin: origin.to_owned(),
            name: name.to_owned(),
            reason: reason.to_owned(),
        });
    }

    /// Whether the node may open `topic`: no bad override from a wildcard block names it.
    pub fn check(&self, topic: &str) -> Result<(), ParamError> {
        match self.refused.iter().find(|r| r.topic == topic) {
            Some(refused) => Err(ParamError::Invalid {
                origin: refused.origin.clone(),
                name: refused.name.clone(),
                reason: refused.reason.clone(),
            }),
            None => Ok(()),
        }
    }

    /// Adds the override `name := value`; a later one of the same policy wins. The error says
    /// what is wrong with the name or the value.
    pub fn add(&mut self, name: &str, value: &ParamValue) -> Result<(), String> {
        let rest = name
            .strip_prefix(PREFIX)
            .ok_or_else(|| format!("a QoS override starts with {PREFIX}"))?;
        let shape = || {
            format!(
                "expected {PREFIX}<topic>.<publisher|subscription>.<policy>, the topic fully \
                 qualified (/cdpm/joint_states)"
            )
        };
        let mut parts = rest.rsplitn(3, '.');
        let (Some(policy), Some(entity), Some(topic)) = (parts.next(), parts.next(), parts.next())
        else {
            return Err(shape());
        };
        if !topic.starts_with('/') || topic.len() < 2 || topic.contains(['.', ' ']) {
            return Err(shape());
        }
        let entity = match entity {
            "publisher" => Entity::Publisher,
            "subscription" => Entity::Subscription,
            other => {
                return Err(format!(
                    "'{other}' is not publisher or subscription (an rclcpp id suffix, \
                     publisher_<id>, names one endpoint; here an override changes all of a topic's)"
                ));
            }
        };
        let policy = parse_policy(policy, entity, value)?;
        self.overrides.retain(|o| {
            !(o.topic == topic
                && o.entity == entity
                && std::mem::discriminant(&o.policy) == std::mem::discriminant(&policy))
        });
        self.overrides.push(Override {
            topic: topic.to_owned(),
            entity,
            policy,
            name: name.to_owned(),
            value: value.to_string(),
        });
        Ok(())
    }

    /// `qos` with the overrides for `entity` on `topic` applied (history before depth, whatever
    /// their order), and the `name := value` of each one applied.
    pub fn apply(&self, topic: &str, entity: Entity, qos: QosProfile) -> (QosProfile, Vec<String>) {
        let mut ours: Vec<&Override> = self
            .overrides
            .iter()
            .filter(|o| o.topic == topic && o.entity == entity)
            .collect();
        ours.sort_by_key(|o| !matches!(o.policy, Policy::History(_)));
        let mut qos = qos;
        for o in &ours {
            qos = with_policy(qos, o.policy);
        }
        let applied = ours
            .iter()
            .map(|o| format!("{} := {}", o.name, o.value))
            .collect();
        (qos, applied)
    }
}

fn with_policy(qos: QosProfile, policy: Policy) -> QosProfile {
    match policy {
        Policy::Reliability(r) => qos.reliability(r),
        Policy::Durability(d) => qos.durability(d),
        Policy::History(HistoryKind::KeepAll) => qos.history(History::KeepAll),
        Policy::History(HistoryKind::KeepLast) => match qos.history {
            History::KeepLast { .. } => qos,
            // rmw's default depth for keep_last.
            History::KeepAll => qos.history(History::KeepLast { depth: 10 }),
        },
        Policy::Depth(depth) => match qos.history {
            History::KeepLast { .. } => qos.history(History::KeepLast { depth }),
            // rmw ignores the depth of keep_all.
            History::KeepAll => qos,
        },
        Policy::Deadline(d) => qos.deadline(d),
        Policy::Lifespan(d) => qos.lifespan(d),
        Policy::Liveliness(l) => qos.liveliness(l),
        Policy::LivelinessLeaseDuration(d) => qos.liveliness_lease(d),
        Policy::AvoidRosNamespaceConventions => qos,
    }
}

fn parse_policy(policy: &str, entity: Entity, value: &ParamValue) -> Result<Policy, String> {
    let word = |choices: &[&str]| -> Result<String, String> {
        match value {
            ParamValue::String(s) if choices.contains(&s.as_str()) => Ok(s.clone()),
            other => Err(format!(
                "{policy}: expected one of {}, got {other}",
                choices.join(", ")
            )),
        }
    };
    let duration = || -> Result<Option<Duration>, String> {
        match value {
            // 0 is rmw's "unspecified", the default: infinite; so is the largest duration.
            ParamValue::Integer(0 | i64::MAX) => Ok(None),
            ParamValue::Integer(ns) if *ns > 0 => Ok(Some(Duration::from_nanos(ns.unsigned_abs()))),
            other => Err(format!(
                "{policy}: expected a duration in integer nanoseconds (0 for infinite), got {other}"
            )),
        }
    };
    let reliable = Reliability::Reliable {
        when_full: WhenFull::DEFAULT,
    };
    Ok(match policy {
        "reliability" => Policy::Reliability(
            match word(&["reliable", "best_effort", "system_default"])?.as_str() {
                "best_effort" => Reliability::BestEffort,
                _ => reliable,
            },
        ),
        "durability" => Policy::Durability(
            match word(&["volatile", "transient_local", "system_default"])?.as_str() {
                "transient_local" => Durability::TransientLocal,
                _ => Durability::Volatile,
            },
        ),
        "history" => Policy::History(
            match word(&["keep_last", "keep_all", "system_default"])?.as_str() {
                "keep_all" => HistoryKind::KeepAll,
                _ => HistoryKind::KeepLast,
            },
        ),
        "depth" => match value {
            ParamValue::Integer(d) if (1..=100_000).contains(d) => {
                Policy::Depth(usize::try_from(*d).unwrap_or(1))
            }
            other => {
                return Err(format!(
                    "depth: expected an integer from 1 to 100000, got {other}"
                ));
            }
        },
        "deadline" => Policy::Deadline(duration()?),
        "lifespan" if entity == Entity::Publisher => Policy::Lifespan(duration()?),
        "lifespan" => return Err("lifespan: a publisher's policy, not a subscription's".to_owned()),
        "liveliness" => Policy::Liveliness(
            match word(&["automatic", "manual_by_topic", "system_default"])?.as_str() {
                "manual_by_topic" => Liveliness::ManualByTopic,
                _ => Liveliness::Automatic,
            },
        ),
        "liveliness_lease_duration" => Policy::LivelinessLeaseDuration(duration()?),
        "avoid_ros_namespace_conventions" => match value {
            ParamValue::Bool(false) => Policy::AvoidRosNamespaceConventions,
            other => {
                return Err(format!(
                    "avoid_ros_namespace_conventions: only false (every cdpm topic follows \
                     them), got {other}"
                ));
            }
        },
        other => {
            return Err(format!(
                "'{other}' is not a QoS policy of a {} (reliability, durability, history, depth, \
                 deadline,{} liveliness, liveliness_lease_duration, \
                 avoid_ros_namespace_conventions)",
                entity.name(),
                if entity == Entity::Publisher {
                    " lifespan,"
                } else {
                    ""
                }
            ));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(s: &str) -> ParamValue {
        ParamValue::String(s.into())
    }

    fn base() -> QosProfile {
        QosProfile::subscription_default()
            .reliability(Reliability::Reliable {
                when_full: WhenFull::DEFAULT,
            })
            .durability(Durability::TransientLocal)
            .history(History::KeepLast { depth: 1000 })
    }

    #[test]
    fn overrides_change_only_their_topic_and_entity() {
        let mut o = QosOverrides::default();
        let topic = "qos_overrides./cdpm/joint_states";
        o.add(
            &format!("{topic}.subscription.reliability"),
            &text("best_effort"),
        )
        .unwrap();
        o.add(
            &format!("{topic}.subscription.durability"),
            &text("volatile"),
        )
        .unwrap();
        o.add(
            &format!("{topic}.subscription.depth"),
            &ParamValue::Integer(5),
        )
        .unwrap();
        o.add(
            &format!("{topic}.publisher.deadline"),
            &ParamValue::Integer(250_000_000),
        )
        .unwrap();
        let (qos, applied) = o.apply("/cdpm/joint_states", Entity::Subscription, base());
        assert_eq!(qos.reliability, Reliability::BestEffort);
        assert_eq!(qos.durability, Durability::Volatile);
        assert_eq!(qos.history, History::KeepLast { depth: 5 });
        assert_eq!(qos.deadline, None);
        assert_eq!(applied.len(), 3);
        assert_eq!(
            applied[0],
            "qos_overrides./cdpm/joint_states.subscription.reliability := \"best_effort\""
        );
        let (publisher, _) = o.apply("/cdpm/joint_states", Entity::Publisher, base());
        assert_eq!(publisher.deadline, Some(Duration::from_millis(250)));
        assert_eq!(publisher.durability, Durability::TransientLocal);
        assert_eq!(
            o.apply("/cdpm/pose_cmd", Entity::Subscription, base()).0,
            base()
        );
    }

    #[test]
    fn history_applies_before_depth_and_a_later_value_wins() {
        let mut o = QosOverrides::default();
        let name = |p: &str| format!("qos_overrides./estop.subscription.{p}");
        o.add(&name("depth"), &ParamValue::Integer(3)).unwrap();
        o.add(&name("history"), &text("keep_all")).unwrap();
        assert_eq!(
            o.apply("/estop", Entity::Subscription, base()).0.history,
            History::KeepAll
        );
        o.add(&name("history"), &text("keep_last")).unwrap();
        assert_eq!(
            o.apply("/estop", Entity::Subscription, base()).0.history,
            History::KeepLast { depth: 3 }
        );
    }

    #[test]
    fn bad_names_and_values_are_refused_saying_why() {
        let refused = |name: &str, value: ParamValue| {
            QosOverrides::default()
                .add(&format!("qos_overrides.{name}"), &value)
                .unwrap_err()
        };
        assert!(
            refused("joint_states.subscription.reliability", text("reliable"))
                .contains("the topic fully qualified")
        );
        assert!(
            refused("/a.reader.reliability", text("reliable"))
                .starts_with("'reader' is not publisher or subscription")
        );
        assert_eq!(
            refused("/a.subscription.reliability", text("sometimes")),
            "reliability: expected one of reliable, best_effort, system_default, got \"sometimes\""
        );
        assert!(
            refused("/a.subscription.lifespan", ParamValue::Integer(1))
                .starts_with("lifespan: a publisher's policy")
        );
        assert!(
            refused("/a.subscription.deadline", ParamValue::Integer(-1))
                .starts_with("deadline: expected a duration in integer nanoseconds")
        );
        assert!(
            refused("/a.subscription.depth", ParamValue::Integer(0))
                .starts_with("depth: expected an integer from 1")
        );
        assert!(
            refused("/a.subscription.durabilty", text("volatile"))
                .starts_with("'durabilty' is not a QoS policy of a subscription")
        );
        assert!(
            refused(
                "/a.publisher.avoid_ros_namespace_conventions",
                ParamValue::Bool(true)
            )
            .starts_with("avoid_ros_namespace_conventions: only false")
        );
    }

    #[test]
    fn zero_and_the_largest_duration_are_infinite() {
        let mut o = QosOverrides::default();
        for (value, expected) in [
            (0, None),
            (i64::MAX, None),
            (1, Some(Duration::from_nanos(1))),
        ] {
            o.add(
                "qos_overrides./a.publisher.liveliness_lease_duration",
                &ParamValue::Integer(value),
            )
            .unwrap();
            assert_eq!(
                o.apply("/a", Entity::Publisher, base()).0.liveliness_lease,
                expected
            );
        }
    }
}
