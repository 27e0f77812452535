//! One planning call's view of the map: classes and the A\* validity of
//! every pose, computed once and shared by every step of the call.

use crate::astar::{AStar, GoalRegion, GridPath, Passable, SearchFailure};
use crate::bitgrid::BitGrid;
use crate::budget::{Deadline, OutOfTime};
use crate::cells::{CellClass, ClassGrid, Thresholds};
use crate::footprint::Footprint;
use crate::map::{GridGeometry, OccupancyMap};
use std::borrow::Cow;
use std::sync::Arc;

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
    /// The cell classes of the map.
    pub classes: ClassGrid,
    /// The footprint c(p).
    pub footprint: Footprint,
    /// Poses at cell centres whose footprint holds no O cell.
    pub clear: BitGrid,
    /// A\* validity (no O, at most C_N N, U free) of a pose at each cell centre.
    pub passable: Passable,
    /// C_N.
    pub c_n: u32,
}

/// The large allocations of a snapshot, kept by a planner from one call to
/// the next so that a call on a map of the last one's size allocates none
/// (fresh memory costs about half a millisecond per megabyte to fault in,
/// which on a 1000 × 1000 map was as much as the rest of the snapshot),
/// and the last call's configuration space, which the next call redoes
/// only where the map changed (docs/DESIGN.md §23).
#[derive(Debug, Default)]
pub struct Buffers {
    /// Class grids of the last calls; the newest is still shared with the
    /// last report, so the one before it is the one to reuse.
    classes: Vec<Arc<Vec<CellClass>>>,
    probs: Vec<f32>,
    bits: Vec<BitGrid>,
    /// The last call's configuration space, for the next call to redo only
    /// the rows a change of the map reaches.
    carried: Option<Carried>,
    /// The last snapshot's A\* grid with its transpose: a call whose grid
    /// is the same, row for row, takes the transpose instead of redoing it.
    last_passable: Option<Passable>,
}

/// The configuration space of the last call (docs/DESIGN.md §23): the O
/// and N masks it came from and what they gave — the poses clear of O
/// cells and those A\* may use — before the robot's own disc is opened.
/// A pose's validity depends only on the mask rows its footprint spans, so
/// on the next call only the output rows within the footprint's reach of a
/// changed mask row are recomputed; every other row is the carried one.
#[derive(Debug)]
struct Carried {
    footprint_rows: Vec<(i32, i32, i32)>,
    c_n: u32,
    obstacle: BitGrid,
    uncertain: BitGrid,
    clear: BitGrid,
    passable: BitGrid,
}

impl Carried {
    /// Whether it was computed for this grid size, footprint and C_N.
    fn fits(&self, w: usize, h: usize, footprint: &Footprint, c_n: u32) -> bool {
        (self.obstacle.width(), self.obstacle.height()) == (w, h)
            && self.c_n == c_n
            && self.footprint_rows == footprint.row_spans()
    }

    /// The bands of output rows `[a, b)` to recompute for the new masks:
    /// every row within `reach` of a row where either mask changed, merged.
    /// None when they cover more than half the grid (then recomputing all
    /// of it is as cheap and simpler).
    fn changed_bands(
        &self,
        obstacle: &BitGrid,
        uncertain: &BitGrid,
        reach: usize,
    ) -> Option<Vec<(usize, usize)>> {
        let h = obstacle.height();
        let mut bands: Vec<(usize, usize)> = Vec::new();
        for y in 0..h {
            if obstacle.row_eq(y, &self.obstacle, y) && uncertain.row_eq(y, &self.uncertain, y) {
                continue;
            }
            let (a, b) = (y.saturating_sub(reach), (y + reach + 1).min(h));
            match bands.last_mut() {
                Some(last) if a <= last.1 => last.1 = b,
                _ => bands.push((a, b)),
            }
        }
        let rows: usize = bands.iter().map(|(a, b)| b - a).sum();
        (2 * rows <= h).then_some(bands)
    }
}

impl Buffers {
    /// A class buffer nobody else holds, or an empty one.
    fn take_classes(&mut self) -> Vec<CellClass> {
        match self.classes.iter().position(|a| Arc::strong_count(a) == 1) {
            Some(k) => Arc::try_unwrap(self.classes.swap_remove(k)).unwrap_or_default(),
            None => Vec::new(),
        }
    }

    /// A cleared bit grid of the given size.
    fn bit_grid(&mut self, width: usize, height: usize) -> BitGrid {
        match self
            .bits
            .iter()
            .position(|b| (b.width(), b.height()) == (width, height))
        {
            Some(k) => {
                let mut b = self.bits.swap_remove(k);
                b.clear_all();
                b
            }
            None => BitGrid::new(width, height),
        }
    }

    /// Drops the carried configuration space, keeping the allocations: the
    /// next snapshot computes every row (what a call cost before the space
    /// was carried; `nbv bench-families` times both in one run).
    pub fn forget_space(&mut self) {
        if let Some(c) = self.carried.take() {
            self.keep([c.obstacle, c.uncertain, c.clear, c.passable]);
        }
    }

    /// Takes back a snapshot's allocations.
    pub fn recycle(&mut self, snap: Snapshot) {
        let (classes, probs) = snap.classes.into_buffers();
        self.classes.push(classes);
        if self.classes.len() > 2 {
            self.classes.remove(0);
        }
        self.probs = probs;
        self.keep([snap.clear]);
        if let Some(old) = self.last_passable.replace(snap.passable) {
            let (rows, cols) = old.into_parts();
            self.keep([rows, cols]);
        }
    }

    fn keep(&mut self, grids: impl IntoIterator<Item = BitGrid>) {
        self.bits.extend(grids);
        // A snapshot uses at most six grids at once (three kept, three
        // temporary); older sizes go.
        let excess = self.bits.len().saturating_sub(8);
        self.bits.drain(..excess);
    }
}

impl Snapshot {
    /// The snapshot of `map` (the robot, if given, at `robot`: its own
    /// footprint holds no U or N), allocating its own buffers.
    pub fn new<M: OccupancyMap + ?Sized>(
        map: &M,
        thresholds: Thresholds,
        footprint_radius_m: f64,
        c_n: u32,
        robot: Option<(f64, f64)>,
        deadline: &Deadline,
    ) -> Result<Self, SnapshotError> {
        let mut buffers = Buffers::default();
        Self::with_buffers(
            map,
            thresholds,
            footprint_radius_m,
            c_n,
            robot,
            deadline,
            &mut buffers,
        )
    }

    /// [`Snapshot::new`] reusing the allocations in `buffers` (hand the
    /// snapshot back with [`Buffers::recycle`] when the call is done).
    pub fn with_buffers<M: OccupancyMap + ?Sized>(
        map: &M,
        thresholds: Thresholds,
        footprint_radius_m: f64,
        c_n: u32,
        robot: Option<(f64, f64)>,
        deadline: &Deadline,
        buffers: &mut Buffers,
    ) -> Result<Self, SnapshotError> {
        let mut classes = ClassGrid::classify_into(
            map,
            thresholds,
            buffers.take_classes(),
            std::mem::take(&mut buffers.probs),
        )
        .map_err(SnapshotError::Map)?;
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
        let (clear, mut passable) = Self::validity(&classes, &footprint, c_n, deadline, buffers)
            .map_err(SnapshotError::Budget)?;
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
                        passable.set(ix, iy, true);
                    }
                }
            }
        }
        let passable = match buffers.last_passable.take() {
            Some(last) if *last.rows() == passable => {
                buffers.keep([passable]);
                last
            }
            last => {
                if let Some(last) = last {
                    let (rows, cols) = last.into_parts();
                    buffers.keep([rows, cols]);
                }
                let cols = buffers.bit_grid(g.height, g.width);
                Passable::from_rows_into(passable, cols)
            }
        };
        Ok(Self {
            classes,
            footprint,
            clear,
            passable,
            c_n,
        })
    }

    /// The poses clear of O cells, and those A\* may use: also at most
    /// `c_n` N cells ([`Self::validity_of_masks`]), from the classes' O and
    /// N masks — recomputed only in the rows a change of the masks reaches
    /// when `buffers` carries the last call's ([`Carried`]).
    fn validity(
        classes: &ClassGrid,
        footprint: &Footprint,
        c_n: u32,
        deadline: &Deadline,
        buffers: &mut Buffers,
    ) -> Result<(BitGrid, BitGrid), OutOfTime> {
        let g = classes.geometry();
        let (w, h) = (g.width, g.height);
        let cells = classes.classes();
        let mut obstacle = buffers.bit_grid(w, h);
        let mut uncertain = buffers.bit_grid(w, h);
        for y in 0..h {
            let row = &cells[y * w..(y + 1) * w];
            BitGrid::fill_row_eq(
                [&mut obstacle, &mut uncertain],
                y,
                row,
                [CellClass::Obstacle as u8, CellClass::Uncertain as u8],
            );
        }
        let carried = buffers
            .carried
            .take()
            .filter(|c| c.fits(w, h, footprint, c_n));
        let reach = footprint
            .row_spans()
            .iter()
            .map(|&(dy, _, _)| dy.unsigned_abs() as usize)
            .max()
            .unwrap_or(0);
        let bands = carried
            .as_ref()
            .and_then(|c| c.changed_bands(&obstacle, &uncertain, reach));
        // Nothing changed: the carried space is already the result.
        let unchanged = bands.as_ref().is_some_and(|b| b.is_empty());
        let result = match (&carried, bands) {
            (Some(c), Some(bands)) => (|| {
                let mut clear = buffers.bit_grid(w, h);
                let mut passable = buffers.bit_grid(w, h);
                clear.copy_from(&c.clear);
                passable.copy_from(&c.passable);
                // Each band from the mask rows its footprints span, as a
                // grid of its own: rows outside it are never read.
                let mut scratch = Buffers::default();
                for (a, b) in bands {
                    let (s0, s1) = (a.saturating_sub(reach), (b + reach).min(h));
                    let mut o = BitGrid::new(w, s1 - s0);
                    let mut u = BitGrid::new(w, s1 - s0);
                    o.copy_rows(0, &obstacle, s0, s1 - s0);
                    u.copy_rows(0, &uncertain, s0, s1 - s0);
                    let (sc, sp) =
                        Self::validity_of_masks(&o, &u, footprint, c_n, deadline, &mut scratch)?;
                    clear.copy_rows(a, &sc, a - s0, b - a);
                    passable.copy_rows(a, &sp, a - s0, b - a);
                }
                Ok((clear, passable))
            })(),
            _ => Self::validity_of_masks(&obstacle, &uncertain, footprint, c_n, deadline, buffers),
        };
        match &result {
            Ok((clear, passable)) => {
                let mut next = match carried {
                    Some(mut c) => {
                        buffers.keep([
                            std::mem::replace(&mut c.obstacle, obstacle),
                            std::mem::replace(&mut c.uncertain, uncertain),
                        ]);
                        c
                    }
                    None => Carried {
                        footprint_rows: footprint.row_spans().to_vec(),
                        c_n,
                        obstacle,
                        uncertain,
                        clear: BitGrid::new(w, h),
                        passable: BitGrid::new(w, h),
                    },
                };
                if !unchanged {
                    next.clear.copy_from(clear);
                    next.passable.copy_from(passable);
                }
                buffers.carried = Some(next);
            }
            Err(_) => {
                // The carried space still matches its own masks.
                buffers.carried = carried;
                buffers.keep([obstacle, uncertain]);
            }
        }
        result
    }

    /// [`Self::validity`] from the O and N masks: both come from dilating
    /// the O and N cells by the footprint ([`BitGrid::dilate`]); N cells
    /// are counted only where the dilation says the footprint holds one
    /// and `c_n` allows some.
    fn validity_of_masks(
        obstacle: &BitGrid,
        uncertain: &BitGrid,
        footprint: &Footprint,
        c_n: u32,
        deadline: &Deadline,
        buffers: &mut Buffers,
    ) -> Result<(BitGrid, BitGrid), OutOfTime> {
        let (w, h) = (obstacle.width(), obstacle.height());
        let mut clear = buffers.bit_grid(w, h);
        let mut passable = buffers.bit_grid(w, h);
        let mut touched = buffers.bit_grid(w, h);
        let result = (|| {
            obstacle.dilate_into(footprint, deadline, &mut clear)?;
            clear.complement();
            passable.copy_from(&clear);
            if uncertain.any() {
                uncertain.dilate_into(footprint, deadline, &mut touched)?;
                if c_n == 0 {
                    passable.subtract(&touched);
                } else {
                    touched.intersect(&clear);
                    for p in touched.ones() {
                        let (x, y) = touched.unpad(p);
                        if uncertain.count_in_footprint(x, y, footprint, c_n) > c_n {
                            passable.set_bit(p, false);
                        }
                    }
                }
            }
            Ok(())
        })();
        buffers.keep([touched]);
        result.map(|()| (clear, passable))
    }

    /// The grid's geometry.
    pub fn geometry(&self) -> &GridGeometry {
        self.classes.geometry()
    }

    /// RRT safety of a pose at an arbitrary position (no O, no U, ≤ C_N N).
    pub fn safe_at(&self, x: f64, y: f64) -> bool {
        self.footprint.safe_at(&self.classes, x, y, self.c_n)
    }

    /// The A\* bitmap with every pose valid whose footprint holds no
    /// obstacle cell, however many uncertain cells it holds (the robot's
    /// own cells stay valid as in `passable`).
    pub fn passable_tolerating_uncertain(&self) -> Passable {
        let mut rows = self.clear.clone();
        rows.union(self.passable.rows());
        Passable::from_rows(rows)
    }

    /// A\* from cell `start` to `goal` as every stage searches, with the
    /// validity the path was found under. The usual rule (no O, at most C_N
    /// N cells per footprint) first. Uncertain cells are what a view
    /// resolves, not proof of anything: when the goal region holds no valid
    /// pose, its uncertain cells are tolerated (docs/DESIGN.md §19); when
    /// no path exists, uncertain cells are tolerated everywhere, so that
    /// "unreachable" rests on obstacle cells alone (§36). The path then
    /// crosses those cells, which makes it uncertain: Stage 1 looks at
    /// them, Stage 3 drives on and the map resolves them from near.
    pub fn search(
        &self,
        astar: &mut AStar,
        start: usize,
        goal: &GoalRegion,
    ) -> Result<(GridPath, Cow<'_, Passable>), SearchFailure> {
        let g = self.geometry();
        // The usual rule's search is the one every call makes first; it is
        // answered from the last call's when the question is the same.
        let failure = match astar.search_carried(g, &self.passable, start, goal) {
            Ok(path) => return Ok((path, Cow::Borrowed(&self.passable))),
            Err(SearchFailure::GoalBlocked) => {
                let relaxed = self.passable_with_uncertain_goal(goal);
                match astar.search(g, &relaxed, start, goal) {
                    Ok(path) => return Ok((path, Cow::Owned(relaxed))),
                    Err(f) => f,
                }
            }
            Err(f) => f,
        };
        match failure {
            SearchFailure::NoPath | SearchFailure::GoalBlocked => {
                let tolerant = self.passable_tolerating_uncertain();
                let path = astar.search(g, &tolerant, start, goal)?;
                Ok((path, Cow::Owned(tolerant)))
            }
            f => Err(f),
        }
    }

    /// Makes the poses standing on `cells` invalid under every rule (the
    /// footprint of another pose may still hold them): the cells no look
    /// resolves ([`crate::unresolved`]).
    pub fn forbid_centres(&mut self, cells: &[(usize, usize)]) {
        for &(ix, iy) in cells {
            self.passable.block(ix, iy);
            self.clear.set(ix, iy, false);
        }
    }

    /// The A\* bitmap with the goal region's poses valid whenever no
    /// obstacle cell lies in their footprint, however many uncertain cells
    /// it holds (docs/DESIGN.md §19). Everywhere else
    /// the usual rule holds, so a path still never crosses more than C_N
    /// uncertain cells on its way.
    pub fn passable_with_uncertain_goal(&self, goal: &GoalRegion) -> Passable {
        let g = self.geometry();
        let mut passable = self.passable.clone();
        for i in goal.cells(g) {
            let (ix, iy) = g.coords(i);
            if self.clear.get(ix, iy) {
                passable.unblock(ix, iy);
            }
        }
        passable
    }
}
