//! Which DDS domain and how far discovery reaches, from the ROS 2 environment variables.
//!
//! `ROS_DOMAIN_ID` (0–232, default 0), `ROS_AUTOMATIC_DISCOVERY_RANGE` (`LOCALHOST`, `SUBNET`,
//! `OFF`; `SYSTEM_DEFAULT` means ours) and the older `ROS_LOCALHOST_ONLY=1`. Unlike ROS 2, our
//! default range is LOCALHOST: a robot's control graph stays off the LAN unless asked.

use std::net::{IpAddr, Ipv4Addr};

use ros2_client::dds::rustdds::{DomainParticipant, DomainParticipantBuilder};
use thiserror::Error;

/// How far a participant looks for peers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Only participants in this process (no discovery traffic leaves it).
    Off,
    /// Participants on this host, over 127.0.0.1 only (our default).
    Localhost,
    /// Every network interface, as plain DDS does.
    Subnet,
}

/// The DDS settings of the ROS 2 environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DdsEnvironment {
    /// `ROS_DOMAIN_ID`.
    pub domain_id: u16,
    /// Discovery range.
    pub range: DiscoveryRange,
}

/// A ROS 2 environment variable with a value we cannot use.
#[derive(Debug, Error, PartialEq)]
#[error("environment variable {variable}={value:?}: {reason}")]
pub struct EnvError {
    /// The variable.
    pub variable: &'static str,
    /// Its value.
    pub value: String,
    /// Why.
    pub reason: &'static str,
}

/// Largest domain id whose RTPS ports (7400 + 250·id + …) fit in 16 bits.
pub const MAX_DOMAIN_ID: u16 = 232;

impl DdsEnvironment {
    /// Reads the process environment.
    pub fn from_process() -> Result<Self, EnvError> {
        Self::from_lookup(|name| std::env::var(name).ok())
    }

    /// Reads the variables through `lookup` (for tests).
    pub fn from_lookup(lookup: impl Fn(&str) -> Option<String>) -> Result<Self, EnvError> {
        let set = |name| lookup(name).filter(|v| !v.trim().is_empty());
        let domain_id = match set("ROS_DOMAIN_ID") {
            None => 0,
            Some(value) => match value.trim().parse::<u16>() {
                Ok(id) if id <= MAX_DOMAIN_ID => id,
                _ => {
                    return Err(EnvError {
                        variable: "ROS_DOMAIN_ID",
                        value,
                        reason: "expected an integer from 0 to 232",
                    });
                }
            },
        };
        let localhost_only = match set("ROS_LOCALHOST_ONLY").as_deref().map(str::trim) {
            None | Some("0") => false,
            Some("1") => true,
            Some(other) => {
                return Err(EnvError {
                    variable: "ROS_LOCALHOST_ONLY",
                    value: other.to_owned(),
                    reason: "expected 0 or 1",
                });
            }
        };
        let range = match set("ROS_AUTOMATIC_DISCOVERY_RANGE") {
            // As in ROS 2 Jazzy, the older variable wins when it asks for localhost.
            _ if localhost_only => DiscoveryRange::Localhost,
            None => DiscoveryRange::Localhost,
            Some(value) => match value.trim().to_ascii_uppercase().as_str() {
                "LOCALHOST" | "SYSTEM_DEFAULT" => DiscoveryRange::Localhost,
                "SUBNET" => DiscoveryRange::Subnet,
                "OFF" => DiscoveryRange::Off,
                _ => {
                    return Err(EnvError {
                        variable: "ROS_AUTOMATIC_DISCOVERY_RANGE",
                        value,
                        reason: "expected LOCALHOST, SUBNET, OFF or SYSTEM_DEFAULT",
                    });
                }
            },
        };
        Ok(Self { domain_id, range })
    }

    /// A RustDDS participant with this domain and range.
    pub fn participant(
        &self,
    ) -> Result<DomainParticipant, ros2_client::dds::rustdds::dds::CreateError> {
        let builder = DomainParticipantBuilder::new(self.domain_id);
        let loopback = [IpAddr::V4(Ipv4Addr::LOCALHOST)];
        let builder = match self.range {
            DiscoveryRange::Subnet => builder,
            DiscoveryRange::Localhost => builder.with_only_networks(loopback),
            // Loopback only and no announcements to the other local participant ports: nobody
            // outside the process hears of us.
            DiscoveryRange::Off => builder
                .with_only_networks(loopback)
                .same_host_loopback(false),
        };
        builder.build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(vars: &[(&str, &str)]) -> Result<DdsEnvironment, EnvError> {
        DdsEnvironment::from_lookup(|name| {
            vars.iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn defaults_to_domain_0_on_localhost() {
        let e = env(&[]).unwrap();
        assert_eq!(
            e,
            DdsEnvironment {
                domain_id: 0,
                range: DiscoveryRange::Localhost
            }
        );
        assert_eq!(env(&[("ROS_DOMAIN_ID", " ")]).unwrap().domain_id, 0);
    }

    #[test]
    fn reads_domain_and_range() {
        let e = env(&[
            ("ROS_DOMAIN_ID", "42"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "subnet"),
        ]);
        assert_eq!(
            e.unwrap(),
            DdsEnvironment {
                domain_id: 42,
                range: DiscoveryRange::Subnet
            }
        );
        let off = env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")]).unwrap();
        assert_eq!(off.range, DiscoveryRange::Off);
        let old = env(&[
            ("ROS_LOCALHOST_ONLY", "1"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET"),
        ]);
        assert_eq!(old.unwrap().range, DiscoveryRange::Localhost);
    }

    #[test]
    fn bad_values_name_the_variable() {
        assert_eq!(
            env(&[("ROS_DOMAIN_ID", "233")]).unwrap_err().to_string(),
            "environment variable ROS_DOMAIN_ID=\"233\": expected an integer from 0 to 232"
        );
        assert_eq!(
            env(&[("ROS_DOMAIN_ID", "x")]).unwrap_err().variable,
            "ROS_DOMAIN_ID"
        );
        assert_eq!(
            env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN")])
                .unwrap_err()
                .to_string(),
            "environment variable ROS_AUTOMATIC_DISCOVERY_RANGE=\"LAN\": \
             expected LOCALHOST, SUBNET, OFF or SYSTEM_DEFAULT"
        );
        assert_eq!(
            env(&[("ROS_LOCALHOST_ONLY", "yes")]).unwrap_err().variable,
            "ROS_LOCALHOST_ONLY"
        );
    }
}
