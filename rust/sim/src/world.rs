//! Worlds: axis-aligned boxes standing on a flat ground at z = 0, with a
//! goal and start poses, read from TOML (`config/worlds/*.toml`).
//!
//! ```toml
//! name = "open"
//! bounds = [-8.0, -8.0, 8.0, 8.0]   # x_min, y_min, x_max, y_max (m)
//! goal = [1.0, 1.0]                  # goal centre (m)
//! goal_radius = 0.5                  # optional (m)
//! [[start]]
//! group = "right"                    # row of the results table
//! pose = [3.0, -6.0, 90.0]           # x, y (m), yaw (degrees)
//! [[box]]                            # an obstacle, z up from the ground (m)
//! min = [2.0, -1.0, 0.0]
//! max = [5.0, -0.5, 1.0]
//! ```
//!
//! Unknown keys, boxes with min > max, starts inside (or touching, with the
//! robot's radius) obstacles, starts or goals off the world are errors that
//! name the line.

use nalgebra::{Point3, Vector3};
use nbv_core::Pose2;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The built-in worlds' files.
pub const OPEN_TOML: &str = include_str!("../../../config/worlds/open.toml");
pub const ROOM_TOML: &str = include_str!("../../../config/worlds/room.toml");

/// An axis-aligned obstacle (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aabb {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Aabb {
    /// Entry distance of the ray `origin + t·dir` into the box, if any, for
    /// t in (0, t_max] (slab test).
    pub fn ray_hit(&self, origin: &Point3<f64>, dir: &Vector3<f64>, t_max: f64) -> Option<f64> {
        let mut t0: f64 = 0.0;
        let mut t1 = t_max;
        for a in 0..3 {
            let inv = 1.0 / dir[a];
            let mut near = (self.min[a] - origin[a]) * inv;
            let mut far = (self.max[a] - origin[a]) * inv;
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            // NaN (origin on a slab with a zero direction) keeps the bounds.
            if near > t0 {
                t0 = near;
            }
            if far < t1 {
                t1 = far;
            }
            if t0 > t1 {
                return None;
            }
        }
        (t0 > 0.0).then_some(t0)
    }

    /// Distance in the plane from (x, y) to the box's footprint (0 inside).
    pub fn distance_xy(&self, x: f64, y: f64) -> f64 {
        let dx = (self.min[0] - x).max(0.0).max(x - self.max[0]);
        let dy = (self.min[1] - y).max(0.0).max(y - self.max[1]);
        dx.hypot(dy)
    }
}

/// A start pose and the table row it belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Start {
    pub group: String,
    pub pose: Pose2,
}

/// A world. Serialised only as a checked copy (an experiment shard's
/// record of what it ran); world files go through [`World::from_toml`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct World {
    pub name: String,
    /// `[x_min, y_min, x_max, y_max]` (m): the robot stays inside.
    pub bounds: [f64; 4],
    pub goal: (f64, f64),
    pub goal_radius_m: f64,
    pub starts: Vec<Start>,
    pub boxes: Vec<Aabb>,
}

/// A malformed world file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}:{line}: {message}")]
pub struct WorldError {
    pub source_name: String,
    pub line: usize,
    pub message: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WorldFile {
    name: String,
    bounds: toml::Spanned<[f64; 4]>,
    goal: toml::Spanned<[f64; 2]>,
    goal_radius: Option<f64>,
    #[serde(default)]
    start: Vec<toml::Spanned<StartEntry>>,
    #[serde(default, rename = "box")]
    boxes: Vec<toml::Spanned<Aabb>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StartEntry {
    group: String,
    pose: [f64; 3],
}

/// Default radius of the goal region (m).
pub const GOAL_RADIUS_M: f64 = 0.5;

impl World {
    /// Parses a world; `robot_radius_m` is the clearance a start needs.
    pub fn from_toml(
        text: &str,
        source_name: &str,
        robot_radius_m: f64,
    ) -> Result<Self, WorldError> {
        let line_of =
            |span: Range<usize>| text[..span.start.min(text.len())].matches('\n').count() + 1;
        let err = |line: usize, message: String| WorldError {
            source_name: source_name.to_owned(),
            line,
            message,
        };
        let file: WorldFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(0, line_of);
            err(line, e.message().to_owned())
        })?;
        let b = *file.bounds.get_ref();
        if !b.iter().all(|v| v.is_finite()) || b[0] >= b[2] || b[1] >= b[3] {
            return Err(err(
                line_of(file.bounds.span()),
                format!("bounds {b:?} are not x_min < x_max, y_min < y_max"),
            ));
        }
        let inside = |x: f64, y: f64| x > b[0] && x < b[2] && y > b[1] && y < b[3];
        let goal = *file.goal.get_ref();
        if !inside(goal[0], goal[1]) {
            return Err(err(
                line_of(file.goal.span()),
                format!("goal {goal:?} lies off the world {b:?}"),
            ));
        }
        let goal_radius_m = file.goal_radius.unwrap_or(GOAL_RADIUS_M);
        if !(goal_radius_m.is_finite() && goal_radius_m > 0.0) {
            return Err(err(
                0,
                format!("goal_radius must be > 0, got {goal_radius_m}"),
            ));
        }
        let mut boxes = Vec::new();
        for sb in &file.boxes {
            let bx = *sb.get_ref();
            let ok = (0..3)
                .all(|a| bx.min[a].is_finite() && bx.max[a].is_finite() && bx.min[a] <= bx.max[a]);
            if !ok {
                return Err(err(
                    line_of(sb.span()),
                    format!("box min {:?} is not below max {:?}", bx.min, bx.max),
                ));
            }
            boxes.push(bx);
        }
        let mut starts = Vec::new();
        for ss in &file.start {
            let s = ss.get_ref();
            let [x, y, yaw] = s.pose;
            let line = line_of(ss.span());
            if !(x.is_finite() && y.is_finite() && yaw.is_finite() && inside(x, y)) {
                return Err(err(line, format!("start {:?} lies off the world", s.pose)));
            }
            if let Some(bx) = boxes
                .iter()
                .find(|bx| bx.distance_xy(x, y) < robot_radius_m)
            {
                return Err(err(
                    line,
                    format!(
                        "start {:?} lies inside or against the box {:?} – {:?}",
                        s.pose, bx.min, bx.max
                    ),
                ));
            }
            starts.push(Start {
                group: s.group.clone(),
                pose: Pose2::new(x, y, yaw.to_radians()),
            });
        }
        Ok(Self {
            name: file.name,
            bounds: b,
            goal: (goal[0], goal[1]),
            goal_radius_m,
            starts,
            boxes,
        })
    }

    /// A built-in world by name (`open`, `room`), or a TOML file.
    pub fn load(name_or_path: &str, robot_radius_m: f64) -> Result<Self, WorldError> {
        match name_or_path {
            "open" => Self::from_toml(OPEN_TOML, "config/worlds/open.toml", robot_radius_m),
            "room" => Self::from_toml(ROOM_TOML, "config/worlds/room.toml", robot_radius_m),
            path => {
                let text = std::fs::read_to_string(path).map_err(|e| WorldError {
                    source_name: path.to_owned(),
                    line: 0,
                    message: e.to_string(),
                })?;
                Self::from_toml(&text, path, robot_radius_m)
            }
        }
    }

    /// The same world moved by (dx, dy): boxes, starts, goal and bounds.
    pub fn translated(&self, dx: f64, dy: f64) -> Self {
        let mut w = self.clone();
        for b in &mut w.boxes {
            b.min[0] += dx;
            b.max[0] += dx;
            b.min[1] += dy;
            b.max[1] += dy;
        }
        for s in &mut w.starts {
            s.pose = Pose2::new(s.pose.x + dx, s.pose.y + dy, s.pose.yaw);
        }
        w.goal = (w.goal.0 + dx, w.goal.1 + dy);
        w.bounds = [
            w.bounds[0] + dx,
            w.bounds[1] + dy,
            w.bounds[2] + dx,
            w.bounds[3] + dy,
        ];
        w
    }

    /// The same world without its edge: the ground and the boxes, and no
    /// rectangle the robot may not leave. The bounds frame an episode's
    /// map grid, which ends there; a mapper that keeps what the camera sees
    /// (the ground beyond the bounds, seen free) has no such end, and a
    /// planner on its map may lead the robot past them. A body stopped by
    /// an edge no sensor sees is pinned there with its local planner
    /// seeing free space all round, a wall real robots never meet.
    pub fn without_edge(&self) -> Self {
        let mut w = self.clone();
        w.bounds = [
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::INFINITY,
        ];
        w
    }

    /// The built-in Open world.
    pub fn open() -> Self {
        Self::load("open", 0.0).expect("the built-in open world is valid")
    }

    /// A world with no obstacles.
    pub fn empty(bounds: [f64; 4], goal: (f64, f64)) -> Self {
        Self {
            name: "empty".into(),
            bounds,
            goal,
            goal_radius_m: GOAL_RADIUS_M,
            starts: Vec::new(),
            boxes: Vec::new(),
        }
    }

    /// Distance along a ray to the first box or the ground, up to `t_max`,
    /// and whether it was a box.
    pub fn ray_cast_labelled(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        t_max: f64,
    ) -> Option<(f64, bool)> {
        let mut best = if dir.z < -1e-12 {
            Some(-origin.z / dir.z)
                .filter(|t| *t > 0.0 && *t <= t_max)
                .map(|t| (t, false))
        } else {
            None
        };
        for b in &self.boxes {
            if let Some(t) = b.ray_hit(origin, dir, best.map_or(t_max, |b| b.0)) {
                best = Some((t, true));
            }
        }
        best
    }

    /// Distance along a ray to the first box or the ground, up to `t_max`.
    pub fn ray_cast(&self, origin: &Point3<f64>, dir: &Vector3<f64>, t_max: f64) -> Option<f64> {
        self.ray_cast_labelled(origin, dir, t_max).map(|h| h.0)
    }

    /// Whether a disc of `radius` at (x, y) touches a box or leaves the bounds.
    pub fn collides(&self, x: f64, y: f64, radius: f64) -> bool {
        let b = self.bounds;
        x - radius < b[0]
            || x + radius > b[2]
            || y - radius < b[1]
            || y + radius > b[3]
            || self.boxes.iter().any(|bx| bx.distance_xy(x, y) < radius)
    }

    /// Whether a rectangle centred on `pose`, `half_length` along its
    /// heading and `half_width` across, overlaps a box or leaves the bounds
    /// (separating axes: the world's two and the rectangle's two).
    pub fn rectangle_collides(&self, pose: &Pose2, half_length: f64, half_width: f64) -> bool {
        let (s, c) = pose.yaw.sin_cos();
        // Half extents of the rectangle along the world's axes.
        let ex = half_length * c.abs() + half_width * s.abs();
        let ey = half_length * s.abs() + half_width * c.abs();
        let b = self.bounds;
        if pose.x - ex < b[0] || pose.x + ex > b[2] || pose.y - ey < b[1] || pose.y + ey > b[3] {
            return true;
        }
        self.boxes.iter().any(|bx| {
            let (hx, hy) = (0.5 * (bx.max[0] - bx.min[0]), 0.5 * (bx.max[1] - bx.min[1]));
            let dx = pose.x - 0.5 * (bx.min[0] + bx.max[0]);
            let dy = pose.y - 0.5 * (bx.min[1] + bx.max[1]);
            dx.abs() < hx + ex
                && dy.abs() < hy + ey
                && (dx * c + dy * s).abs() < half_length + hx * c.abs() + hy * s.abs()
                && (-dx * s + dy * c).abs() < half_width + hx * s.abs() + hy * c.abs()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

    #[test]
    fn a_rectangle_touches_a_box_only_where_its_outline_does() {
        let mut w = World::empty([-10.0, -10.0, 10.0, 10.0], (0.0, 0.0));
        w.boxes.push(Aabb {
            min: [1.0, -1.0, 0.0],
            max: [2.0, 1.0, 1.0],
        });
        // Heading at the box: the front edge reaches 0.25 m ahead.
        assert!(!w.rectangle_collides(&Pose2::new(0.74, 0.0, 0.0), 0.25, 0.2));
        assert!(w.rectangle_collides(&Pose2::new(0.76, 0.0, 0.0), 0.25, 0.2));
        // Side on: only the half width (0.2 m) matters.
        assert!(!w.rectangle_collides(&Pose2::new(0.79, 0.0, FRAC_PI_2), 0.25, 0.2));
        // Beside the box's corner (1, 1), rotated 45°: the rectangle's own
        // axes separate it although its bounding box overlaps the box...
        assert!(!w.rectangle_collides(&Pose2::new(0.85, 1.15, FRAC_PI_4), 0.25, 0.1));
        // ...and the corner inside it collides.
        assert!(w.rectangle_collides(&Pose2::new(0.9, 1.0, FRAC_PI_4), 0.25, 0.1));
        // The world's bounds.
        assert!(w.rectangle_collides(&Pose2::new(9.8, 0.0, 0.0), 0.25, 0.2));
        assert!(!w.rectangle_collides(&Pose2::new(9.8, 0.0, FRAC_PI_2), 0.25, 0.15));
    }

    #[test]
    fn built_in_worlds_parse_with_the_papers_starts() {
        let open = World::load("open", 0.3).unwrap();
        assert_eq!(open.goal, (1.0, 1.0));
        assert_eq!(open.starts.len(), 18);
        assert_eq!(open.starts.iter().filter(|s| s.group == "right").count(), 6);
        let room = World::load("room", 0.3).unwrap();
        assert_eq!(room.goal, (2.2, 0.0));
        assert_eq!(room.starts.len(), 14);
        // The core's 2-D copy of the Open world (benchmarks, demo) matches the file.
        let core: Vec<[f64; 4]> = nbv_core::scenes::OPEN_WORLD.to_vec();
        let file: Vec<[f64; 4]> = open
            .boxes
            .iter()
            .map(|b| [b.min[0], b.min[1], b.max[0], b.max[1]])
            .collect();
        assert_eq!(core, file);
    }

    #[test]
    fn malformed_worlds_name_the_line() {
        let base = "name = \"w\"\nbounds = [-5.0, -5.0, 5.0, 5.0]\ngoal = [1.0, 1.0]\n";
        let e = World::from_toml(&format!("{base}colour = 3\n"), "w.toml", 0.3).unwrap_err();
        assert_eq!(e.line, 4, "{e}");
        assert!(e.message.contains("colour"), "{e}");
        let e = World::from_toml(
            &format!("{base}[[box]]\nmin = [1.0, 0.0, 0.0]\nmax = [0.0, 1.0, 1.0]\n"),
            "w.toml",
            0.3,
        )
        .unwrap_err();
        assert_eq!(e.line, 4, "the [[box]] line: {e}");
        assert!(e.message.contains("not below"), "{e}");
        let e = World::from_toml(&format!("{base}[[box]]\nmin = [2.0, 2.0, 0.0]\nmax = [3.0, 3.0, 1.0]\n[[start]]\ngroup = \"a\"\npose = [2.5, 2.5, 0.0]\n"), "w.toml", 0.3).unwrap_err();
        assert_eq!(e.line, 7, "the [[start]] line: {e}");
        assert!(e.message.contains("inside"), "{e}");
        let e = World::from_toml(
            "name = \"w\"\nbounds = [-5.0, -5.0, 5.0, 5.0]\ngoal = [9.0, 1.0]\n",
            "w.toml",
            0.3,
        )
        .unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        assert!(e.message.contains("off the world"), "{e}");
        let e = World::from_toml(
            &format!("{base}[[start]]\ngroup = \"a\"\npose = [20.0, 0.0, 0.0]\n"),
            "w.toml",
            0.3,
        )
        .unwrap_err();
        assert_eq!(e.line, 4, "{e}");
        let e = World::from_toml(
            &format!("{base}[[start]]\ngroup = \"a\"\npose = [2.0, 0.0]\n"),
            "w.toml",
            0.3,
        )
        .unwrap_err();
        assert_eq!(e.line, 6, "{e}");
        assert!(e.to_string().starts_with("w.toml:"));
    }
}
