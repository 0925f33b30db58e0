//! Where the carriages may go: travel limits on a rail, and the check of a set of heights.

use super::{GAP_TOLERANCE_M, Robot, RobotError, invalid};

impl Robot {
    /// Highest height carriage `cable` may be raised to with the others at `heights`: its
    /// mechanical limit, or the minimum gap below the next carriage up on the same rail.
    pub fn raise_limit(&self, cable: usize, heights: &[f64]) -> f64 {
        self.travel_limit(cable, heights, true)
    }

    /// Lowest height carriage `cable` may be lowered to with the others at `heights`.
    pub fn lower_limit(&self, cable: usize, heights: &[f64]) -> f64 {
        self.travel_limit(cable, heights, false)
    }

    /// [`Self::raise_limit`] if `up`, else [`Self::lower_limit`]. Rails list their carriages
    /// from the bottom up.
    pub fn travel_limit(&self, cable: usize, heights: &[f64], up: bool) -> f64 {
        let limits = &self.cables[cable].z_limits;
        let rail = &self.rails[self.cables[cable].rail].cables;
        let position = rail.iter().position(|&c| c == cable);
        let gap = self.actuators.carriage_min_gap;
        if up {
            match position.and_then(|k| rail.get(k + 1)) {
                Some(&upper) => limits.max.min(heights[upper] - gap),
                None => limits.max,
            }
        } else {
            match position.and_then(|k| k.checked_sub(1)).map(|k| rail[k]) {
                Some(lower) => limits.min.max(heights[lower] + gap),
                None => limits.min,
            }
        }
    }

    /// Checks that `heights` is a valid carriage configuration: one per cable, finite, inside
    /// the mechanical limits, and ordered with the minimum gap on shared rails.
    pub fn check_heights(&self, heights: &[f64]) -> Result<(), RobotError> {
        if heights.len() != self.cables.len() {
            return Err(invalid(
                "rails",
                format!(
                    "{} carriage heights given, the robot has {} cables",
                    heights.len(),
                    self.cables.len()
                ),
            ));
        }
        for (i, (z, c)) in heights.iter().zip(&self.cables).enumerate() {
            if !z.is_finite() || *z < c.z_limits.min || *z > c.z_limits.max {
                return Err(invalid(
                    "rails",
                    format!(
                        "cable {} ({}): height {z} is outside z_limits [{}, {}]",
                        i + 1,
                        c.name,
                        c.z_limits.min,
                        c.z_limits.max
                    ),
                ));
            }
        }
        for rail in &self.rails {
            for pair in rail.cables.windows(2) {
                let gap = heights[pair[1]] - heights[pair[0]];
                if gap < self.actuators.carriage_min_gap - GAP_TOLERANCE_M {
                    return Err(invalid(
                        "rails",
                        format!(
                            "cable {} ({}) must stay at least {} m above {} on their shared rail",
                            pair[1] + 1,
                            self.cables[pair[1]].name,
                            self.actuators.carriage_min_gap,
                            self.cables[pair[0]].name
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::Robot;
    use crate::robot::THESIS_YAML;

    #[test]
    fn raise_limit_respects_the_carriage_above() {
        let robot = Robot::from_yaml(THESIS_YAML).unwrap();
        let heights = robot.home_heights();
        // cable_2 (index 1) rides below cable_1 (index 0) on the same rail.
        assert!((robot.raise_limit(1, &heights) - 7.4).abs() < 1e-12);
        assert_eq!(robot.raise_limit(0, &heights), 10.0);
    }

    #[test]
    fn check_heights_names_the_bad_entry() {
        let robot = Robot::from_yaml(THESIS_YAML).unwrap();
        let mut heights = robot.home_heights();
        robot.check_heights(&heights).unwrap();
        heights[5] = 11.0;
        let message = robot.check_heights(&heights).unwrap_err().to_string();
        assert_eq!(
            message,
            "rails: cable 6 (cable_6): height 11 is outside z_limits [0, 10]"
        );
        // Exactly one gap apart, as the rule leaves them, is accepted despite rounding.
        heights[5] = 0.0;
        heights[4] = 0.1;
        robot.check_heights(&heights).unwrap();
        heights[0] = 10.0;
        heights[1] = 9.9;
        robot.check_heights(&heights).unwrap();
        heights[4] = 7.5;
        heights[5] = 7.45;
        let message = robot.check_heights(&heights).unwrap_err().to_string();
        assert_eq!(
            message,
            "rails: cable 5 (cable_5) must stay at least 0.1 m above cable_6 on their shared rail"
        );
        assert!(robot.check_heights(&heights[..7]).is_err());
    }
}
