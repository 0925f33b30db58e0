//! One tick of the simulated operator: the tick's stamp in, the operator's skeleton out, no DDS.

use cdpm_core::human::ScriptedOperator;
use cdpm_msgs::builtin_interfaces::Time;
use cdpm_msgs::cdpm::HumanSkeletonArray;
use cdpm_msgs::hri_msgs::IdsList;
use cdpm_msgs::std_msgs::Header;
use cdpm_msgs::tf2_msgs::TFMessage;
use cdpm_msgs::visualization_msgs::MarkerArray;
use cdpm_msgs::zed_msgs::ObjectsStamped;

use super::{HumanSimConfig, TrackerFormat};
use crate::collision_monitor::{kinect, ros4hri, skeletons, zed};

/// A sample in the configured format.
#[derive(Debug, Clone, PartialEq)]
pub enum HumanSample {
    /// Native.
    Native(HumanSkeletonArray),
    /// Azure Kinect.
    AzureKinect(MarkerArray),
    /// ZED.
    Zed(ObjectsStamped),
    /// ROS4HRI: the body's frames, then the list naming it.
    Ros4Hri(TFMessage, IdsList),
}

/// The simulated operator's state: its script, and the run's clock.
#[derive(Debug)]
pub struct HumanSimTick {
    operator: ScriptedOperator,
    config: HumanSimConfig,
    clock: crate::stamp::RunClock,
}

impl HumanSimTick {
    /// The operator of `config`, loaded.
    pub fn new(config: &HumanSimConfig) -> Result<Self, String> {
        let operator = ScriptedOperator::load(&config.operator_file).map_err(|e| e.to_string())?;
        Ok(Self {
            operator,
            config: config.clone(),
            clock: crate::stamp::RunClock::default(),
        })
    }

    /// The sample of tick `stamp`: the operator where its script has it at the run's time.
    pub fn tick(&mut self, stamp: Time) -> HumanSample {
        let skeleton = self.operator.skeleton_at(self.clock.tick(stamp));
        let header = Header::new(stamp, self.config.frame_id.clone());
        match self.config.format {
            TrackerFormat::Native => HumanSample::Native(HumanSkeletonArray {
                header,
                people: vec![skeletons::native_person(&self.operator.id, &skeleton)],
            }),
            TrackerFormat::AzureKinect => {
                // body_id is declared within 0 … 1000: it fits either format.
                let body = i32::try_from(self.config.body_id).unwrap_or(1);
                HumanSample::AzureKinect(MarkerArray {
                    markers: kinect::azure_kinect_markers(&header, body, &skeleton),
                })
            }
            TrackerFormat::Zed => {
                let id = i16::try_from(self.config.body_id).unwrap_or(1);
                HumanSample::Zed(zed::zed_objects(&header, id, &skeleton))
            }
            TrackerFormat::Ros4Hri => {
                let id = self.config.body_id.to_string();
                let (frames, list) = ros4hri::ros4hri_sample(&header, &id, &skeleton);
                HumanSample::Ros4Hri(frames, list)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision_monitor::kinect::from_azure_kinect;
    use crate::collision_monitor::skeletons::checked_native;
    use crate::test_files::people;

    #[test]
    fn every_format_carries_the_scripted_operator_at_the_run_time() {
        let operator_file = crate::test_files::repo(crate::test_files::CIRCULAR_OPERATOR);
        let frames = crate::test_files::world_frames();
        let script = crate::test_files::circular_operator();
        let start = 1_766_000_000_000_000_000;
        let mut tf = crate::tf_buffer::TfBuffer::default();
        for format in [
            TrackerFormat::Native,
            TrackerFormat::AzureKinect,
            TrackerFormat::Zed,
            TrackerFormat::Ros4Hri,
        ] {
            let config = HumanSimConfig {
                operator_file: operator_file.clone(),
                format,
                ..HumanSimConfig::default()
            };
            let mut tick = HumanSimTick::new(&config).unwrap();
            tick.tick(Time::from_nanos(start));
            let message = match tick.tick(Time::from_nanos(start + 10_500_000_000)) {
                HumanSample::Native(message) => {
                    checked_native(&message).unwrap();
                    message
                }
                HumanSample::AzureKinect(markers) => from_azure_kinect(&markers).unwrap(),
                HumanSample::Zed(objects) => {
                    crate::collision_monitor::zed::from_zed(&objects).unwrap()
                }
                HumanSample::Ros4Hri(transforms, list) => {
                    tf.insert(&transforms, false).unwrap();
                    ros4hri::skeletons_at(&list, &tf, "world").unwrap()
                }
            };
            let seen = people(&message, &frames, &tf, 0.05).unwrap();
            let script = script.skeleton_at(10.5).limbs(0.05);
            assert_eq!(seen[0].limbs.len(), script.len(), "{format:?}");
            // The ZED's keypoints are float32; ROS4HRI's joints are composed of two frames.
            let tolerance = match format {
                TrackerFormat::Zed => 1e-6,
                TrackerFormat::Ros4Hri => 1e-12,
                _ => 0.0,
            };
            for (seen, scripted) in seen[0].limbs.iter().zip(&script) {
                assert_eq!(seen.name, scripted.name, "{format:?}");
                let (a, b) = (&seen.capsule, &scripted.capsule);
                let gap = (a.axis.start - b.axis.start)
                    .norm()
                    .max((a.axis.end - b.axis.end).norm());
                assert!(gap <= tolerance, "{format:?} {}: {gap} m", seen.name);
                assert_eq!(a.radius, b.radius, "{format:?}");
            }
        }
    }
}
