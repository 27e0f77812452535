//! A full OctoMap kept as its node stream, for planning from maps that
//! arrive whole (docs/DESIGN.md §23, "Grid extraction").
//!
//! octomap_server sends the planner a complete tree with every map update.
//! OctoMap's reader allocates every node on its own, and the planning
//! grid's walk then chases those pointers: on a 1000 × 1000 map at 0.05 m
//! the read took about 125 ms and each walk 25 ms, several times the
//! planner's own call. The planner only ever reads column maxima of the
//! obstacle band, so the stream is kept as it came — one log-odds value
//! and one byte of child bits per node, depth first — in one flat array,
//! each inner node with the index where its subtree ends, so that a
//! subtree outside the window or the band is stepped over whole. And since
//! a map serves every plan call until the next one arrives, the band's
//! columns can be read once per map ([`FullMap::prepare`]) into tiles that
//! each extraction copies.

use crate::error::{OctomapError, Result};
use crate::grid::{
    band_keys, extract_columns, log_odds_to_probabilities, ColumnBox, Columns, GridExtraction,
    PlanningGrid,
};
use crate::io::{check_message, check_size, ot_data, read_bytes, read_full_data};
use std::collections::HashMap;
use std::path::Path;

/// A full map as its node stream, depth first as OctoMap writes it.
#[derive(Debug, Clone)]
pub struct FullMap {
    resolution: f64,
    nodes: Vec<Node>,
    /// The band's columns over the whole map, when prepared.
    tiles: Option<Tiles>,
    /// The top of the known space, found by the first band without an
    /// upper limit that needs it (a walk), then kept.
    top: std::sync::OnceLock<f64>,
}

/// The planning grid's values of one band over the whole map, in tiles of
/// [`TILE`] × [`TILE`] columns aligned with the keys; a tile no voxel of
/// the band reaches is absent (its columns unknown).
#[derive(Debug, Clone)]
struct Tiles {
    /// The band, as z keys (closed).
    band: (u16, u16),
    /// Tile (x key, y key) / TILE → its columns' probabilities (NaN for
    /// unknown), row by row.
    cells: HashMap<(u16, u16), Box<[f32]>>,
}

/// Columns per side of a tile: 64 (3.2 m at 0.05 m), so a 1000 × 1000
/// window copies rows of at most 64 values from about 17 × 17 tiles.
const TILE: u32 = 64;

/// Most tiles a prepared map keeps (16 KB each: 64 MB, 200 m × 200 m of
/// columns at 0.05 m). A map whose band covers more is walked by every
/// extraction instead.
const MAX_TILES: usize = 4096;

/// One node of the stream. One array of these rather than one per field:
/// the walk reads all three of a node together.
#[derive(Debug, Clone, Copy)]
struct Node {
    log_odds: f32,
    /// For an inner node, the index of the first node after its subtree
    /// (unused for leaves: the next node follows them).
    after: u32,
    /// Child bits (bit i: child i exists; 0 for a leaf).
    children: u8,
}

/// Keys per side of the whole tree (16 levels).
const ROOT_SIZE: u32 = 1 << 16;

impl FullMap {
    /// A map from an `octomap_msgs/Octomap` message's fields, checked as
    /// [`crate::OcTree::from_message`] checks them.
    pub fn from_message(
        id: &str,
        resolution: f64,
        binary: bool,
        data: &[u8],
        expected: Option<f64>,
    ) -> Result<Self> {
        check_message(id, resolution, binary, expected)?;
        Self::from_full_data(resolution, data)
    }

    /// A map from the bytes of an `.ot` file.
    pub fn from_ot_bytes(bytes: &[u8], expected: Option<f64>) -> Result<Self> {
        let (header, data) = ot_data(bytes, expected)?;
        let map = Self::from_full_data(header.resolution, data)?;
        check_size(&header, map.node_count())?;
        Ok(map)
    }

    /// Reads an `.ot` file (a `.bt` file is refused as a binary map).
    pub fn read_file(path: &Path, expected: Option<f64>) -> Result<Self> {
        Self::from_ot_bytes(&read_bytes(path)?, expected)
    }

    /// A map from a full-data stream (empty: an empty map).
    fn from_full_data(resolution: f64, data: &[u8]) -> Result<Self> {
        let nodes = data.len() / 5;
        if u32::try_from(nodes).is_err() {
            return Err(OctomapError::InvalidInput(format!(
                "a map of {nodes} nodes is more than this reader indexes (2^32)"
            )));
        }
        let mut list = Vec::with_capacity(nodes);
        if !data.is_empty() {
            let mut ends = Vec::new();
            read_full_data(
                data,
                |log_odds, children| {
                    list.push(Node {
                        log_odds,
                        after: 0,
                        children,
                    })
                },
                // Fits: the node count was checked above.
                |node, end| ends.push((node, end as u32)),
            )?;
            for (node, end) in ends {
                list[node].after = end;
            }
        }
        Ok(Self {
            resolution,
            nodes: list,
            tiles: None,
            top: std::sync::OnceLock::new(),
        })
    }

    /// The map's resolution (m).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The number of nodes, inner ones included (OctoMap's `size()`).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// The top of the known space (m): the highest leaf's upper face, as
    /// OctoMap's bounds give it (0 for an empty map).
    fn top_m(&self) -> f64 {
        *self.top.get_or_init(|| {
            if self.node_count() == 0 {
                return 0.0;
            }
            let mut top = 0u32;
            self.walk_tops(0, 0, ROOT_SIZE, &mut top);
            (i64::from(top) - 32768) as f64 * self.resolution
        })
    }

    /// Raises `top` to the upper face (in keys) of every leaf under node
    /// `i`, whose box starts at key `bz` and is `size` keys tall; children
    /// above their siblings are visited first, and a subtree whose top
    /// cannot beat `top` is stepped over.
    fn walk_tops(&self, i: usize, bz: u32, size: u32, top: &mut u32) {
        if self.nodes[i].children == 0 {
            *top = (*top).max(bz + size);
            return;
        }
        let half = size / 2;
        for upper in [true, false] {
            let cz = bz + if upper { half } else { 0 };
            if cz + half <= *top {
                continue;
            }
            self.for_children(i, |c, j| {
                if (c & 4 != 0) == upper {
                    self.walk_tops(j, cz, half, top);
                }
            });
        }
    }

    /// Calls `f(child index c, node index)` for each child of inner node `i`.
    #[inline]
    fn for_children(&self, i: usize, mut f: impl FnMut(u32, usize)) {
        let mut mask = self.nodes[i].children;
        let mut j = i + 1;
        while mask != 0 {
            let c = mask.trailing_zeros();
            mask &= mask - 1;
            f(c, j);
            j = self.next(j);
        }
    }

    /// The index of the node after node `j`'s subtree.
    #[inline]
    fn next(&self, j: usize) -> usize {
        let n = &self.nodes[j];
        if n.children == 0 {
            j + 1
        } else {
            n.after as usize
        }
    }

    /// Reads the columns of `cfg`'s band over the whole map once, so that
    /// each extraction with that band copies them instead of walking the
    /// stream: the plugin does this when a map arrives, on the subscriber's
    /// thread, and plans on the map until the next one. False (nothing
    /// kept) when the band holds no voxel centre or the map's columns would
    /// take more than [`MAX_TILES`] tiles.
    pub fn prepare(&mut self, cfg: &GridExtraction) -> Result<bool> {
        self.tiles = None;
        cfg.validate()?;
        let Some(band) = band_keys(self.resolution, || self.top_m(), cfg)? else {
            return Ok(false);
        };
        let mut cells = HashMap::new();
        if self.node_count() > 0 && !self.tile_walk(0, 0, 0, 0, ROOT_SIZE, band, &mut cells) {
            return Ok(false);
        }
        for tile in cells.values_mut() {
            log_odds_to_probabilities(tile);
        }
        self.tiles = Some(Tiles { band, cells });
        Ok(true)
    }

    /// Whether extractions with `cfg`'s band copy prepared columns.
    pub fn prepared_for(&self, cfg: &GridExtraction) -> bool {
        match (
            &self.tiles,
            band_keys(self.resolution, || self.top_m(), cfg),
        ) {
            (Some(t), Ok(Some(band))) => t.band == band,
            _ => false,
        }
    }

    /// The column maxima of node `i` (box from key (bx, by, bz), `size`
    /// keys a side, reaching the band in z) into the tiles; false when
    /// they would exceed [`MAX_TILES`].
    #[allow(clippy::too_many_arguments)]
    fn tile_walk(
        &self,
        i: usize,
        bx: u32,
        by: u32,
        bz: u32,
        size: u32,
        band: (u16, u16),
        tiles: &mut HashMap<(u16, u16), Box<[f32]>>,
    ) -> bool {
        let node = self.nodes[i];
        if size <= TILE {
            // Within one tile: walked as a window of it.
            let Some(mut w) = tile(tiles, bx / TILE, by / TILE, band) else {
                return false;
            };
            if node.children == 0 {
                w.leaf(node.log_odds, bx, by, size);
            } else {
                self.column_max(i, bx, by, bz, size, &mut w);
            }
            return true;
        }
        if node.children == 0 {
            // A leaf wider than a tile covers whole tiles (refused at once
            // when they alone are too many: a tree of a few huge leaves).
            if ((size / TILE) as usize).pow(2) > MAX_TILES {
                return false;
            }
            for ty in by / TILE..(by + size) / TILE {
                for tx in bx / TILE..(bx + size) / TILE {
                    let Some(mut w) = tile(tiles, tx, ty, band) else {
                        return false;
                    };
                    w.leaf(node.log_odds, tx * TILE, ty * TILE, TILE);
                }
            }
            return true;
        }
        let half = size / 2;
        let mut ok = true;
        self.for_children(i, |c, j| {
            let cz = bz + ((c >> 2) & 1) * half;
            if ok && cz <= u32::from(band.1) && cz + half > u32::from(band.0) {
                let cx = bx + (c & 1) * half;
                let cy = by + ((c >> 1) & 1) * half;
                ok = self.tile_walk(j, cx, cy, cz, half, band, tiles);
            }
        });
        ok
    }

    /// The planning grid over `window`, cell for cell the grid
    /// [`crate::grid::extract`] reads from the tree this stream describes:
    /// copied from the prepared columns when they are of `cfg`'s band,
    /// otherwise walked from the stream.
    pub fn extract(&self, window: [f64; 4], cfg: &GridExtraction) -> Result<PlanningGrid> {
        extract_columns(
            self.resolution,
            || self.top_m(),
            window,
            cfg,
            |b, cells| {
                if let Some(t) = self.tiles.as_ref().filter(|t| t.band == (b.z0, b.z1)) {
                    t.copy(b, cells);
                    return Ok(Columns::Probabilities);
                }
                if self.node_count() == 0 {
                    return Ok(Columns::LogOdds);
                }
                let mut walk = Walk::new(b, cells);
                if walk.outside(0, 0, 0, ROOT_SIZE) {
                    return Ok(Columns::LogOdds);
                }
                if self.nodes[0].children == 0 {
                    walk.leaf(self.nodes[0].log_odds, 0, 0, ROOT_SIZE);
                } else {
                    self.column_max(0, 0, 0, 0, ROOT_SIZE, &mut walk);
                }
                Ok(Columns::LogOdds)
            },
        )
    }

    /// The column maxima under inner node `i` (box from key (bx, by, bz),
    /// `size` keys a side), inside the walk's box.
    fn column_max(&self, i: usize, bx: u32, by: u32, bz: u32, size: u32, w: &mut Walk) {
        let half = size / 2;
        let mut mask = self.nodes[i].children;
        let mut j = i + 1;
        while mask != 0 {
            let c = u32::from(mask.trailing_zeros() as u8);
            mask &= mask - 1;
            let node = self.nodes[j];
            let cx = bx + (c & 1) * half;
            let cy = by + ((c >> 1) & 1) * half;
            let cz = bz + ((c >> 2) & 1) * half;
            let inside = !w.outside(cx, cy, cz, half);
            if node.children == 0 {
                if inside {
                    w.leaf(node.log_odds, cx, cy, half);
                }
                j += 1;
            } else {
                if inside {
                    self.column_max(j, cx, cy, cz, half, w);
                }
                j = node.after as usize;
            }
        }
    }
}

/// A walk over tile (tx, ty), made when missing; `None` when a new tile
/// would exceed [`MAX_TILES`].
fn tile(
    tiles: &mut HashMap<(u16, u16), Box<[f32]>>,
    tx: u32,
    ty: u32,
    band: (u16, u16),
) -> Option<Walk<'_>> {
    let key = (tx as u16, ty as u16);
    if tiles.len() >= MAX_TILES && !tiles.contains_key(&key) {
        return None;
    }
    let cells = tiles
        .entry(key)
        .or_insert_with(|| vec![f32::NEG_INFINITY; (TILE * TILE) as usize].into());
    Some(Walk {
        x0: tx * TILE,
        x1: (tx + 1) * TILE,
        y0: ty * TILE,
        y1: (ty + 1) * TILE,
        z0: u32::from(band.0),
        z1: u32::from(band.1),
        width: TILE as usize,
        cells,
    })
}

impl Tiles {
    /// The box's columns, row by row, from the tiles.
    fn copy(&self, b: &ColumnBox, cells: &mut [f32]) {
        let (x0, y0) = (u32::from(b.x0), u32::from(b.y0));
        let side = TILE as usize;
        for (r, out) in cells.chunks_exact_mut(b.width).take(b.height).enumerate() {
            let ky = y0 + r as u32;
            let (ty, row) = (ky / TILE, (ky % TILE) as usize);
            let mut x = 0;
            while x < b.width {
                let kx = x0 + x as u32;
                let (tx, col) = (kx / TILE, (kx % TILE) as usize);
                let n = (side - col).min(b.width - x);
                match self.cells.get(&(tx as u16, ty as u16)) {
                    Some(t) => out[x..x + n].copy_from_slice(&t[row * side + col..][..n]),
                    None => out[x..x + n].fill(f32::NAN),
                }
                x += n;
            }
        }
    }
}

/// The box being extracted, in keys (half-open in x and y, closed in z),
/// and its cells.
struct Walk<'a> {
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
    z0: u32,
    z1: u32,
    width: usize,
    cells: &'a mut [f32],
}

impl<'a> Walk<'a> {
    fn new(b: &ColumnBox, cells: &'a mut [f32]) -> Self {
        Self {
            x0: u32::from(b.x0),
            x1: u32::from(b.x0) + b.width as u32,
            y0: u32::from(b.y0),
            y1: u32::from(b.y0) + b.height as u32,
            z0: u32::from(b.z0),
            z1: u32::from(b.z1),
            width: b.width,
            cells,
        }
    }

    #[inline]
    fn outside(&self, bx: u32, by: u32, bz: u32, size: u32) -> bool {
        bx >= self.x1
            || bx + size <= self.x0
            || by >= self.y1
            || by + size <= self.y0
            || bz > self.z1
            || bz + size <= self.z0
    }

    /// A leaf of log-odds `l` covering keys [bx, bx + size)² in x and y.
    #[inline]
    fn leaf(&mut self, l: f32, bx: u32, by: u32, size: u32) {
        // Branch-free maxima: whether a voxel raises its column is a coin
        // toss. Leaves of a fine map are mostly 1, 2 or 4 voxels wide and
        // inside the box: those get loops of fixed length.
        if size <= 4
            && bx >= self.x0
            && bx + size <= self.x1
            && by >= self.y0
            && by + size <= self.y1
        {
            let base = (by - self.y0) as usize * self.width + (bx - self.x0) as usize;
            match size {
                1 => self.cells[base] = self.cells[base].max(l),
                2 => self.square::<2>(base, l),
                _ => self.square::<4>(base, l),
            }
            return;
        }
        let (x0, x1) = (bx.max(self.x0), (bx + size).min(self.x1));
        let (y0, y1) = (by.max(self.y0), (by + size).min(self.y1));
        for y in y0..y1 {
            let row = (y - self.y0) as usize * self.width;
            for c in &mut self.cells[row + (x0 - self.x0) as usize..row + (x1 - self.x0) as usize] {
                *c = c.max(l);
            }
        }
    }

    /// Raises the N × N cells from `base` to `l`.
    #[inline]
    fn square<const N: usize>(&mut self, base: usize, l: f32) {
        for r in 0..N {
            let row: &mut [f32; N] = (&mut self.cells[base + r * self.width..][..N])
                .try_into()
                .expect("N cells");
            for c in row {
                *c = c.max(l);
            }
        }
    }
}
