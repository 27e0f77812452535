//! Worlds: axis-aligned boxes standing on a flat ground at z = 0.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// An axis-aligned obstacle (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

    /// Whether the box covers the point (x, y) at some height.
    pub fn covers_xy(&self, x: f64, y: f64) -> bool {
        x >= self.min[0] && x <= self.max[0] && y >= self.min[1] && y <= self.max[1]
    }
}

/// A world: its boxes (the ground plane z = 0 is implicit).
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    pub name: String,
    pub boxes: Vec<Aabb>,
}

impl World {
    /// The built-in Open world, from the 2-D layout of `nbv_core::scenes`
    /// with 1 m tall boxes.
    pub fn open() -> Self {
        Self {
            name: "open".into(),
            boxes: nbv_core::scenes::OPEN_WORLD
                .iter()
                .map(|r| Aabb {
                    min: [r[0], r[1], 0.0],
                    max: [r[2], r[3], 1.0],
                })
                .collect(),
        }
    }

    /// Distance along a ray to the first box or the ground, up to `t_max`.
    pub fn ray_cast(&self, origin: &Point3<f64>, dir: &Vector3<f64>, t_max: f64) -> Option<f64> {
        let mut best = if dir.z < -1e-12 {
            Some(-origin.z / dir.z).filter(|t| *t > 0.0 && *t <= t_max)
        } else {
            None
        };
        for b in &self.boxes {
            if let Some(t) = b.ray_hit(origin, dir, best.unwrap_or(t_max)) {
                best = Some(t);
            }
        }
        best
    }
}
