//! The robot model: rails, carriages, cables, platform anchors and limits, as validated.

use nalgebra::{Vector2, Vector3, Vector6};

/// A closed interval `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub min: f64,
    /// Upper end.
    pub max: f64,
}

impl Interval {
    /// The middle of the interval.
    pub fn mid(&self) -> f64 {
        0.5 * (self.min + self.max)
    }
}

/// Axis-aligned box in the world frame (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lowest corner.
    pub min: Vector3<f64>,
    /// Highest corner.
    pub max: Vector3<f64>,
}

impl Aabb {
    /// The point of the box nearest to `p`.
    pub fn clamp(&self, p: &Vector3<f64>) -> Vector3<f64> {
        p.zip_zip_map(&self.min, &self.max, |v, lo, hi| v.clamp(lo, hi))
    }

    /// Centre of the box.
    pub fn center(&self) -> Vector3<f64> {
        0.5 * (self.min + self.max)
    }
}

/// Speed and spacing limits of the winches and rail carriages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuators {
    /// Largest rate of change of a cable length (m/s).
    pub winch_max_speed: f64,
    /// Largest carriage speed along its rail (m/s).
    pub carriage_max_speed: f64,
    /// Largest carriage acceleration (m/s²).
    pub carriage_max_accel: f64,
    /// Smallest distance between two carriages on one rail (m).
    pub carriage_min_gap: f64,
    /// Damping ratio of a carriage drive following its set-point (second-order model).
    pub carriage_damping: f64,
    /// Natural frequency of a carriage drive (second-order model), Hz.
    pub carriage_natural_frequency_hz: f64,
}

impl Default for Actuators {
    fn default() -> Self {
        Self {
            winch_max_speed: 5.0,
            carriage_max_speed: 1.0,
            carriage_max_accel: 10.0,
            carriage_min_gap: 0.1,
            carriage_damping: 0.7,
            carriage_natural_frequency_hz: 2.0,
        }
    }
}

/// One cable: its carriage on a vertical rail and its anchor on the platform.
#[derive(Debug, Clone, PartialEq)]
pub struct Cable {
    /// Name from the file (unique).
    pub name: String,
    /// x, y of the vertical rail its carriage slides on (world frame, m).
    pub rail_xy: Vector2<f64>,
    /// Home height of the carriage (m).
    pub home_z: f64,
    /// Mechanical limits of the carriage height (m), the thesis' MC.
    pub z_limits: Interval,
    /// Anchor on the platform, in the platform frame (m).
    pub anchor: Vector3<f64>,
    /// Allowed cable tension (N).
    pub tension_limits: Interval,
    /// Index into [`Robot::rails`].
    pub rail: usize,
}

/// A vertical rail and the carriages on it, ordered from bottom to top.
#[derive(Debug, Clone, PartialEq)]
pub struct Rail {
    /// x, y of the rail (world frame, m).
    pub xy: Vector2<f64>,
    /// Cable indices whose carriages ride this rail, lowest home height first. Carriages never
    /// pass each other, so this order holds for every reachable configuration.
    pub cables: Vec<usize>,
}

/// A validated robot model.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Robot name.
    pub name: String,
    /// Fixed frame of every world quantity (Z up, REP-103).
    pub frame_id: String,
    /// Platform weight (N), acting at the platform origin along −Z.
    pub weight_n: f64,
    /// Extra wrench on the platform `[fx, fy, fz, mx, my, mz]`, world axes, about the platform
    /// origin (N, N·m).
    pub external_wrench: Vector6<f64>,
    /// Default region for workspace maps (world frame, m).
    pub workspace_box: Aabb,
    /// Actuator limits.
    pub actuators: Actuators,
    /// Cables in file order; outputs number them from 1.
    pub cables: Vec<Cable>,
    /// Distinct rails.
    pub rails: Vec<Rail>,
}

impl Robot {
    /// Number of cables.
    pub fn cable_count(&self) -> usize {
        self.cables.len()
    }

    /// Home heights of all carriages (m), in cable order.
    pub fn home_heights(&self) -> Vec<f64> {
        self.cables.iter().map(|c| c.home_z).collect()
    }

    /// The box the platform origin can physically be in: the rails' footprint in x and y, and
    /// the range of the carriages' mechanical limits in z (world frame, m).
    pub fn frame_box(&self) -> Aabb {
        let mut min = Vector3::repeat(f64::INFINITY);
        let mut max = Vector3::repeat(f64::NEG_INFINITY);
        for c in &self.cables {
            let low = Vector3::new(c.rail_xy.x, c.rail_xy.y, c.z_limits.min);
            let high = Vector3::new(c.rail_xy.x, c.rail_xy.y, c.z_limits.max);
            min = min.inf(&low);
            max = max.sup(&high);
        }
        Aabb { min, max }
    }

    /// The heights rail `rail` spans: from the lowest to the highest limit of its carriages, m.
    pub fn rail_span(&self, rail: usize) -> Interval {
        let limits = self.rails[rail]
            .cables
            .iter()
            .map(|&c| self.cables[c].z_limits);
        limits.fold(
            Interval {
                min: f64::INFINITY,
                max: f64::NEG_INFINITY,
            },
            |span, l| Interval {
                min: span.min.min(l.min),
                max: span.max.max(l.max),
            },
        )
    }

    /// The box the platform's anchors span, in the platform frame (m).
    pub fn platform_box(&self) -> Aabb {
        let start = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        let (min, max) = self
            .cables
            .iter()
            .fold(start, |(lo, hi), c| (lo.inf(&c.anchor), hi.sup(&c.anchor)));
        Aabb { min, max }
    }

    /// Total wrench on the platform other than the cables: weight along −Z plus the external
    /// wrench (world axes, about the platform origin).
    pub fn applied_wrench(&self) -> Vector6<f64> {
        let mut w = self.external_wrench;
        w[2] -= self.weight_n;
        w
    }
}
