//! One planning call's view of the map: classes, footprint counts and the
//! A\* validity bitmap, computed once and shared by every step of the call.

use crate::astar::{GoalRegion, Passable};
use crate::budget::{Deadline, OutOfTime};
use crate::cells::{CellClass, ClassGrid, Thresholds};
use crate::footprint::{Footprint, FootprintStats};
use crate::map::{GridGeometry, OccupancyMap};

/// Why no snapshot could be made.
#[derive(Debug, Clone, PartialEq)]
pub enum SnapshotError {
    /// The map itself is unusable.
    Map(String),
    /// The footprint is too large for the map's resolution.
    Footprint(String),
    /// The time budget ran out.
    Budget(OutOfTime),
}

/// The map as one planning call sees it.
#[derive(Debug, Clone)]
pub struct Snapshot {
    pub classes: ClassGrid,
    pub footprint: Footprint,
    pub stats: FootprintStats,
    /// A\* validity (no O, at most C_N N, U free) of a pose at each cell centre.
    pub passable: Passable,
    pub c_n: u32,
}

impl Snapshot {
    pub fn new<M: OccupancyMap + ?Sized>(
        map: &M,
        thresholds: Thresholds,
        footprint_radius_m: f64,
        c_n: u32,
        robot: Option<(f64, f64)>,
        deadline: &Deadline,
    ) -> Result<Self, SnapshotError> {
        let mut classes = ClassGrid::classify(map, thresholds).map_err(SnapshotError::Map)?;
        let g = *classes.geometry();
        let footprint = Footprint::bounded(footprint_radius_m, g.resolution)
            .map_err(SnapshotError::Footprint)?;
        // The robot's own footprint holds no unknown or uncertain space: the
        // robot stands there. Without this rule the unknown cells behind a
        // robot that has just started (its camera looks ahead) would make
        // every path "cross unknown space" and the RRT unable to leave its
        // root. Obstacle cells stay: with footprints that cover every cell
        // the robot's disc touches, a wall face one cell away is real.
        if let Some((x, y)) = robot {
            footprint.for_each_at(&g, x, y, |c| {
                if let Some(i) = c {
                    if matches!(classes.class(i), CellClass::Unknown | CellClass::Uncertain) {
                        classes.set_class(i, CellClass::Free);
                    }
                }
            });
        }
        let stats = FootprintStats::compute(&classes, &footprint, c_n, deadline)
            .map_err(SnapshotError::Budget)?;
        let mut passable = Passable::from_fn(&g, |i| stats.passable(i, c_n));
        // A robot whose footprint touches an obstacle cell (passing a
        // narrow gap, or pushed against a wall by its local planner) must
        // still be able to plan its way out, as navfn does by clearing the
        // robot's cell: the cells the robot's disc already covers are
        // passable unless they are obstacle cells themselves. Without it,
        // every call made while the robot is in such a spot fails with "no
        // path", and move_base counts those failures towards aborting.
        if let Some((x, y)) = robot {
            let reach = (footprint_radius_m / g.resolution).ceil() as i64 + 1;
            let (cx, cy) = g.cell_of_signed(x, y);
            for iy in cy - reach..=cy + reach {
                for ix in cx - reach..=cx + reach {
                    if ix < 0 || iy < 0 || ix as usize >= g.width || iy as usize >= g.height {
                        continue;
                    }
                    let (ix, iy) = (ix as usize, iy as usize);
                    let (px, py) = g.center(ix, iy);
                    let covered = (px - x).hypot(py - y) <= footprint_radius_m;
                    if covered && classes.class(g.index(ix, iy)) != CellClass::Obstacle {
                        passable.unblock(ix, iy);
                    }
                }
            }
        }
        Ok(Self {
            classes,
            footprint,
            stats,
            passable,
            c_n,
        })
    }

    pub fn geometry(&self) -> &GridGeometry {
        self.classes.geometry()
    }

    /// RRT safety of a pose at an arbitrary position (no O, no U, ≤ C_N N).
    pub fn safe_at(&self, x: f64, y: f64) -> bool {
        self.footprint.safe_at(&self.classes, x, y, self.c_n)
    }

    /// The A\* bitmap with the goal region's poses valid whenever no
    /// obstacle cell lies in their footprint, however many uncertain cells
    /// it holds (docs/DESIGN.md, "Uncertain goal regions"). Everywhere else
    /// the usual rule holds, so a path still never crosses more than C_N
    /// uncertain cells on its way.
    pub fn passable_with_uncertain_goal(&self, goal: &GoalRegion) -> Passable {
        let g = self.geometry();
        let mut passable = self.passable.clone();
        for i in goal.cells(g) {
            if self.stats.passable(i, u32::MAX) {
                let (ix, iy) = g.coords(i);
                passable.unblock(ix, iy);
            }
        }
        passable
    }
}
