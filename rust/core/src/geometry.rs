//! Poses in the plane of the map.

use serde::{Deserialize, Serialize};

/// A planar pose: position (m) and heading (rad, counter-clockwise from +x),
/// in the map's frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// Position, x (m).
    pub x: f64,
    /// Position, y (m).
    pub y: f64,
    /// Heading (rad, counter-clockwise from +x).
    pub yaw: f64,
}

impl Pose2 {
    /// A pose from its position and heading.
    pub const fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// True when every component is a finite number.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }

    /// Distance (m) from the pose's position to the point (x, y).
    pub fn distance_to(&self, x: f64, y: f64) -> f64 {
        // sqrt of squares: libm's hypot guards against overflow we cannot
        // meet with map coordinates and costs several times more.
        let (dx, dy) = (self.x - x, self.y - y);
        (dx * dx + dy * dy).sqrt()
    }

    /// Distance (m) between the two poses' positions.
    pub fn distance(&self, other: &Pose2) -> f64 {
        self.distance_to(other.x, other.y)
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r -= t;
    }
    r
}

/// Smallest absolute difference between two headings (rad).
pub fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_angle(a - b).abs()
}

/// Length of a polyline through the poses' positions (m).
pub fn path_length(poses: &[Pose2]) -> f64 {
    poses.windows(2).map(|w| w[0].distance(&w[1])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((angle_diff(0.1, -0.1) - 0.2).abs() < 1e-12);
        assert!((angle_diff(3.1, -3.1) - (std::f64::consts::TAU - 6.2)).abs() < 1e-12);
    }
}
