//! One bit per cell of the planning grid, and the footprint operations that
//! build A\*'s configuration space from it (Sec. IV-A: a pose is valid when
//! c(p) holds no O cell and at most C_N N cells).
//!
//! Each row is stored in whole 64-bit words with at least one blocked
//! (zero) column either side and one zero row above and below, so
//!
//! * dilating a mask by the footprint is word-parallel: shift each row
//!   sideways by every half-width of the disc, then OR the rows the disc
//!   spans — 64 cells per operation instead of a count per cell;
//! * jump-point search scans 64 cells of a line per step
//!   ([`BitGrid::window`]) and needs no bounds checks, since every line
//!   ends in a zero bit;
//! * the transposed grid ([`BitGrid::transpose`]) makes vertical scans
//!   horizontal ones.
//!
//! A cell (ix, iy) lives at bit `(iy + 1) · stride + ix + 1`; that padded
//! index is what the search works with.

use crate::budget::{Deadline, OutOfTime};
use crate::footprint::Footprint;

/// A padded bit per cell; see the module documentation for the layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BitGrid {
    width: usize,
    height: usize,
    /// Bits per stored row: a multiple of 64, at least `width + 2`.
    stride: usize,
    words: Vec<u64>,
}

impl BitGrid {
    /// All cells clear.
    pub fn new(width: usize, height: usize) -> Self {
        let stride = (width + 2).div_ceil(64) * 64;
        Self {
            width,
            height,
            stride,
            words: vec![0; (height + 2) * stride / 64],
        }
    }

    /// `f(index)` for every cell (row-major, unpadded index).
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize) -> bool) -> Self {
        let mut grid = Self::new(width, height);
        for iy in 0..height {
            for ix in 0..width {
                if f(iy * width + ix) {
                    grid.set_bit(grid.pad(ix, iy), true);
                }
            }
        }
        grid
    }

    /// Width of the grid (cells).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the grid (cells).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Bits from one stored row to the next.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Padded bit index of cell (ix, iy).
    #[inline]
    pub fn pad(&self, ix: usize, iy: usize) -> usize {
        (iy + 1) * self.stride + ix + 1
    }

    /// Cell (ix, iy) of a padded index.
    #[inline]
    pub fn unpad(&self, p: usize) -> (usize, usize) {
        (p % self.stride - 1, p / self.stride - 1)
    }

    /// Bits in the store (the largest padded index plus one).
    pub fn bits(&self) -> usize {
        self.words.len() * 64
    }

    #[inline]
    /// The bit at padded index `p`.
    pub fn get_bit(&self, p: usize) -> bool {
        self.words[p / 64] >> (p % 64) & 1 == 1
    }

    #[inline]
    /// Sets the bit at padded index `p`.
    pub fn set_bit(&mut self, p: usize, value: bool) {
        let (w, b) = (p / 64, p % 64);
        if value {
            self.words[w] |= 1 << b;
        } else {
            self.words[w] &= !(1 << b);
        }
    }

    /// Cell (ix, iy); false off the grid.
    pub fn get(&self, ix: usize, iy: usize) -> bool {
        ix < self.width && iy < self.height && self.get_bit(self.pad(ix, iy))
    }

    /// Sets cell (ix, iy); cells off the grid are left alone (the padding
    /// stays clear).
    pub fn set(&mut self, ix: usize, iy: usize, value: bool) {
        if ix < self.width && iy < self.height {
            self.set_bit(self.pad(ix, iy), value);
        }
    }

    /// The 64 bits from padded index `start` on: bit k is index start + k.
    /// Indices outside the store read as 0.
    #[inline]
    pub fn window(&self, start: isize) -> u64 {
        let word = start.div_euclid(64);
        let shift = start.rem_euclid(64) as u32;
        let at = |w: isize| {
            if w < 0 {
                0
            } else {
                self.words.get(w as usize).copied().unwrap_or(0)
            }
        };
        let lo = at(word) >> shift;
        if shift == 0 {
            lo
        } else {
            lo | at(word + 1) << (64 - shift)
        }
    }

    /// Clears every cell.
    pub fn clear_all(&mut self) {
        self.words.fill(0);
    }

    /// Sets exactly the cells set in `other` (same dimensions).
    pub fn copy_from(&mut self, other: &BitGrid) {
        assert_eq!((self.width, self.height), (other.width, other.height));
        self.words.copy_from_slice(&other.words);
    }

    /// Whether rows `iy` of `self` and of `other` (same width) hold the
    /// same cells.
    pub fn row_eq(&self, iy: usize, other: &BitGrid, other_iy: usize) -> bool {
        debug_assert_eq!(self.width, other.width);
        let words = self.stride / 64;
        let a = (iy + 1) * words;
        let b = (other_iy + 1) * words;
        self.words[a..a + words] == other.words[b..b + words]
    }

    /// Rows `from..from + n` of `other` (same width) into rows `to..to + n`.
    pub fn copy_rows(&mut self, to: usize, other: &BitGrid, from: usize, n: usize) {
        debug_assert_eq!(self.width, other.width);
        let words = self.stride / 64;
        let (a, b) = ((to + 1) * words, (from + 1) * words);
        self.words[a..a + n * words].copy_from_slice(&other.words[b..b + n * words]);
    }

    /// Flips every cell (the padding stays clear).
    pub fn complement(&mut self) {
        let words = self.stride / 64;
        for w in &mut self.words {
            *w = !*w;
        }
        self.words[..words].fill(0);
        let last = (self.height + 1) * words;
        self.words[last..].fill(0);
        self.clear_padding();
    }

    /// Sets, in each of `grids`, the cells of row `iy` whose code in
    /// `codes` (one per cell, each below 4: a [`crate::cells::CellClass`])
    /// equals that grid's code in `wanted`: the O and N masks of a class
    /// grid in one pass over it. Sixty-four cells per step, read as eight
    /// words; of each word the low and the high bit of every byte are
    /// gathered into a byte by one multiplication each, a code's cells are
    /// those two bytes (or their complements) and-ed, and each grid gets
    /// one 64-bit store. Built this way, both masks together take
    /// about a third of what a byte-equality test per mask took. The row's
    /// cells must be clear.
    pub fn fill_row_eq<const K: usize, T: Copy + Into<u8>>(
        grids: [&mut BitGrid; K],
        iy: usize,
        codes: &[T],
        wanted: [u8; K],
    ) {
        debug_assert!(wanted.iter().all(|&c| c < 4));
        for g in grids.iter() {
            debug_assert_eq!(codes.len(), g.width);
        }
        // The row's words in each grid. A row's first cell is bit 1 of its
        // first word (the padding column before it), so the 64 cells from
        // cell 64k on are the top 63 bits of word k and bit 0 of word k + 1.
        let mut rows = grids.map(|g| {
            let words = g.stride / 64;
            &mut g.words[(iy + 1) * words..(iy + 2) * words]
        });
        let chunks = codes.chunks_exact(64);
        let rest = chunks.remainder();
        let full = codes.len() / 64;
        for (k, c) in chunks.enumerate() {
            let cells: &[T; 64] = c.try_into().expect("a chunk of 64");
            Self::put_codes(
                &mut rows,
                &wanted,
                k,
                std::array::from_fn(|i| cells[i].into()),
                64,
            );
        }
        if !rest.is_empty() {
            let mut cells = [0u8; 64];
            for (b, &c) in cells.iter_mut().zip(rest) {
                *b = c.into();
            }
            Self::put_codes(&mut rows, &wanted, full, cells, rest.len());
        }
    }

    /// [`Self::fill_row_eq`]'s step: the first `n` of 64 cells from cell 64k
    /// on into each row. Inlined, so that the cells stay in registers (as a
    /// closure it was called with them on the stack, at 2.5 times the cost).
    #[inline(always)]
    fn put_codes<const K: usize>(
        rows: &mut [&mut [u64]; K],
        wanted: &[u8; K],
        k: usize,
        cells: [u8; 64],
        n: usize,
    ) {
        const ONES: u64 = 0x0101_0101_0101_0101;
        // Bit k of the result: bit 0 of byte k of `x`.
        let gather = |x: u64| (x & ONES).wrapping_mul(0x0102_0408_1020_4080) >> 56;
        debug_assert!(cells.iter().all(|&c| c < 4));
        // The cells' low and high code bits, one bit per cell.
        let (mut lo, mut hi) = (0u64, 0u64);
        for j in 0..8 {
            let x = u64::from_le_bytes(std::array::from_fn(|i| cells[8 * j + i]));
            lo |= gather(x) << (8 * j);
            hi |= gather(x >> 1) << (8 * j);
        }
        // Past the row's end the zero bytes may match code 0.
        let keep = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
        for (row, &c) in rows.iter_mut().zip(wanted) {
            let lo = if c & 1 == 1 { lo } else { !lo };
            let hi = if c & 2 == 2 { hi } else { !hi };
            let b = lo & hi & keep;
            row[k] |= b << 1;
            // (Only a full chunk has a 64th cell; the stride leaves its
            // word in the row.)
            if let Some(next) = row.get_mut(k + 1) {
                *next |= b >> 63;
            }
        }
    }

    /// Whether any cell is set.
    pub fn any(&self) -> bool {
        self.words.iter().any(|&w| w != 0)
    }

    /// Clears every cell set in `other` (same dimensions).
    pub fn subtract(&mut self, other: &BitGrid) {
        debug_assert_eq!((self.width, self.height), (other.width, other.height));
        for (a, b) in self.words.iter_mut().zip(&other.words) {
            *a &= !b;
        }
    }

    /// Sets every cell set in `other` too (same dimensions).
    pub fn union(&mut self, other: &BitGrid) {
        debug_assert_eq!((self.width, self.height), (other.width, other.height));
        for (a, b) in self.words.iter_mut().zip(&other.words) {
            *a |= b;
        }
    }

    /// Keeps only the cells also set in `other` (same dimensions).
    pub fn intersect(&mut self, other: &BitGrid) {
        debug_assert_eq!((self.width, self.height), (other.width, other.height));
        for (a, b) in self.words.iter_mut().zip(&other.words) {
            *a &= b;
        }
    }

    /// Padded indices of the set cells, in index order.
    pub fn ones(&self) -> impl Iterator<Item = usize> + '_ {
        self.words.iter().enumerate().flat_map(|(w, &word)| {
            let mut rest = word;
            std::iter::from_fn(move || {
                (rest != 0).then(|| {
                    let b = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    w * 64 + b
                })
            })
        })
    }

    /// The same cells with the axes swapped: cell (ix, iy) of `self` is
    /// cell (iy, ix) of the result. 64 × 64 tiles are transposed in
    /// registers (Hacker's Delight, 7–3), so this costs a few operations per
    /// word rather than one per cell.
    pub fn transpose(&self) -> BitGrid {
        let mut out = BitGrid::new(self.height, self.width);
        self.transpose_into(&mut out);
        out
    }

    /// [`BitGrid::transpose`] into `out` (`height` × `width`, overwritten).
    pub fn transpose_into(&self, out: &mut BitGrid) {
        assert_eq!((self.width, self.height), (out.height, out.width));
        let (rows_in, words_in) = (self.height + 2, self.stride / 64);
        let (rows_out, words_out) = (out.height + 2, out.stride / 64);
        let mut tile = [0u64; 64];
        for ty in 0..rows_in.div_ceil(64) {
            for tx in 0..words_in {
                // Stored rows ty·64.. of word column tx, one word each.
                let mut any = 0;
                for (k, t) in tile.iter_mut().enumerate() {
                    let r = ty * 64 + k;
                    *t = if r < rows_in {
                        self.words[r * words_in + tx]
                    } else {
                        0
                    };
                    any |= *t;
                }
                if any != 0 {
                    transpose64(&mut tile);
                }
                // Tile word k now holds stored column tx·64 + k, rows ty·64...
                for (k, &t) in tile.iter().enumerate() {
                    let r = tx * 64 + k;
                    if r < rows_out && ty < words_out {
                        out.words[r * words_out + ty] = t;
                    }
                }
            }
        }
    }

    /// The cells whose footprint (a pose at the cell's centre) holds a set
    /// cell; cells off the grid are never set.
    pub fn dilate(&self, footprint: &Footprint, deadline: &Deadline) -> Result<BitGrid, OutOfTime> {
        let mut out = BitGrid::new(self.width, self.height);
        self.dilate_into(footprint, deadline, &mut out)?;
        Ok(out)
    }

    /// [`BitGrid::dilate`] into `out` (same dimensions, overwritten).
    ///
    /// Row dy of the disc spans dx ∈ [−h(dy), h(dy)], so the result is the
    /// OR over rows of (the grid shifted by dy, widened sideways by h(dy)).
    /// Widening distributes over OR and widening by a then by b is widening
    /// by a + b, so with the half-widths in decreasing order h₁ > h₂ > …
    /// the result is, Horner-like, widen_{h_m}(… widen_{h₁−h₂}(V₁) | V₂ …)
    /// where V_k ORs the shifted rows of half-width h_k: one pass per
    /// footprint row plus h₁ one-cell widenings, each 64 cells per word
    /// operation, and no buffer but `out`. The budget is checked once per
    /// pass.
    pub fn dilate_into(
        &self,
        footprint: &Footprint,
        deadline: &Deadline,
        out: &mut BitGrid,
    ) -> Result<(), OutOfTime> {
        assert_eq!((self.width, self.height), (out.width, out.height));
        out.words.fill(0);
        if !self.any() {
            return Ok(());
        }
        let words = self.stride / 64;
        let mut rows: Vec<(i32, i32)> = footprint
            .row_spans()
            .iter()
            .map(|&(dy, _, h)| (h, dy))
            .collect();
        rows.sort_unstable_by(|a, b| b.cmp(a));
        let mut last_h = rows[0].0;
        for &(h, dy) in &rows {
            if deadline.expired() {
                return Err(OutOfTime("footprint dilation"));
            }
            out.widen(last_h - h);
            last_h = h;
            for y in 1..=self.height {
                let src = y as i64 + i64::from(dy);
                if src < 1 || src > self.height as i64 {
                    continue;
                }
                let src = src as usize * words;
                let dst = &mut out.words[y * words..(y + 1) * words];
                for (a, b) in dst.iter_mut().zip(&self.words[src..src + words]) {
                    *a |= b;
                }
            }
        }
        out.widen(last_h);
        out.clear_padding();
        Ok(())
    }

    /// Sets every cell within `d` cells of a set cell along its row. Bits
    /// may spill into the padding columns (cleared by the caller); they
    /// stay within the dilation of real cells, so spreading them further
    /// changes no real cell wrongly.
    fn widen(&mut self, d: i32) {
        let words = self.stride / 64;
        for _ in 0..d {
            for row in self.words.chunks_exact_mut(words) {
                let mut before = 0u64;
                for k in 0..words {
                    let cur = row[k];
                    let after = if k + 1 < words { row[k + 1] } else { 0 };
                    row[k] = cur | cur << 1 | before >> 63 | cur >> 1 | after << 63;
                    before = cur;
                }
            }
        }
    }

    /// How many set cells the footprint of a pose at the centre of (ix, iy)
    /// holds, counted up to `cap + 1` (widest rows first, so a count that
    /// passes the cap usually does so early).
    pub fn count_in_footprint(&self, ix: usize, iy: usize, footprint: &Footprint, cap: u32) -> u32 {
        let mut n = 0;
        for &(dy, lo, hi) in footprint.row_spans() {
            let y = iy as i64 + i64::from(dy);
            if y < 0 || y >= self.height as i64 {
                continue;
            }
            // Padded columns, clamped to the stored row (its padding is clear).
            let a = (ix as i64 + i64::from(lo) + 1).max(0) as usize;
            let b = (ix as i64 + i64::from(hi) + 1).min(self.stride as i64 - 1) as usize;
            let row = (y as usize + 1) * self.stride;
            n += self.count_range(row + a, row + b + 1);
            if n > cap {
                return cap + 1;
            }
        }
        n
    }

    /// Set bits in padded indices [a, b).
    fn count_range(&self, a: usize, b: usize) -> u32 {
        let mut n = 0;
        let mut p = a;
        while p < b {
            let len = (b - p).min(64);
            let w = self.window(p as isize);
            n += if len == 64 { w } else { w & ((1 << len) - 1) }.count_ones();
            p += len;
        }
        n
    }

    /// Clears the padding columns (shifts can carry bits into them).
    fn clear_padding(&mut self) {
        let words = self.stride / 64;
        let mut row_mask = vec![0u64; words];
        for x in 1..=self.width {
            row_mask[x / 64] |= 1 << (x % 64);
        }
        for (k, w) in self.words.iter_mut().enumerate() {
            *w &= row_mask[k % words];
        }
    }
}

/// Transposes a 64 × 64 bit matrix in place: bit j of word i moves to bit
/// i of word j.
fn transpose64(m: &mut [u64; 64]) {
    let mut j = 32;
    let mut mask: u64 = 0x0000_0000_ffff_ffff;
    while j != 0 {
        let mut k = 0;
        while k < 64 {
            // Swap the upper-right block of rows k..k+j with the lower-left
            // block of rows k+j..k+2j.
            for i in k..k + j {
                let t = ((m[i] >> j) ^ m[i + j]) & mask;
                m[i] ^= t << j;
                m[i + j] ^= t;
            }
            k += 2 * j;
        }
        j /= 2;
        mask ^= mask << j;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: u64) -> impl FnMut() -> u64 {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            s >> 33
        }
    }

    #[test]
    fn transpose_swaps_the_axes() {
        for (w, h) in [(1, 1), (5, 70), (63, 2), (130, 67), (200, 9)] {
            let mut r = lcg((w * 1000 + h) as u64);
            let g = BitGrid::from_fn(w, h, |_| r().is_multiple_of(3));
            let t = g.transpose();
            assert_eq!((t.width(), t.height()), (h, w));
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(g.get(x, y), t.get(y, x), "({x}, {y}) of {w}×{h}");
                }
            }
            assert_eq!(t.transpose(), g);
        }
    }

    #[test]
    fn transpose64_moves_bit_j_of_word_i_to_bit_i_of_word_j() {
        let mut r = lcg(9);
        let mut m = [0u64; 64];
        for w in m.iter_mut() {
            *w = r() << 31 ^ r();
        }
        let orig = m;
        transpose64(&mut m);
        for (i, row) in orig.iter().enumerate() {
            for (j, col) in m.iter().enumerate() {
                assert_eq!(row >> j & 1, col >> i & 1);
            }
        }
    }

    #[test]
    fn dilation_and_counts_match_the_footprint_cell_by_cell() {
        for (w, h, radius, res) in [
            (20, 15, 0.34, 0.25),
            (70, 9, 0.34, 0.05),
            (129, 40, 1.0, 0.05),
            (3, 3, 0.0, 0.25),
        ] {
            let fp = Footprint::new(radius, res);
            let mut r = lcg((w * h) as u64);
            let g = BitGrid::from_fn(w, h, |_| r().is_multiple_of(17));
            let d = g.dilate(&fp, &Deadline::none()).unwrap();
            for y in 0..h {
                for x in 0..w {
                    let direct = fp
                        .offsets()
                        .iter()
                        .filter(|&&(dx, dy)| {
                            let (a, b) = (x as i64 + i64::from(dx), y as i64 + i64::from(dy));
                            a >= 0 && b >= 0 && g.get(a as usize, b as usize)
                        })
                        .count() as u32;
                    assert_eq!(d.get(x, y), direct > 0, "({x}, {y})");
                    for cap in [0, 2, 100] {
                        assert_eq!(
                            g.count_in_footprint(x, y, &fp, cap),
                            direct.min(cap + 1),
                            "({x}, {y}) cap {cap}"
                        );
                    }
                }
            }
            // Nothing leaks into the padding.
            assert_eq!(
                d.ones()
                    .filter(|&p| !(1..=w).contains(&(p % d.stride())))
                    .count(),
                0
            );
        }
    }

    #[test]
    fn rows_filled_a_word_at_a_time_and_complements_match_cell_by_cell() {
        for (w, h) in [(1, 1), (63, 3), (64, 2), (65, 3), (130, 5), (1000, 3)] {
            let mut r = lcg((w + h) as u64);
            let cells: Vec<bool> = (0..w * h).map(|_| r().is_multiple_of(3)).collect();
            let mut g = BitGrid::from_fn(w, h, |i| cells[i]);
            g.complement();
            assert_eq!(g, BitGrid::from_fn(w, h, |i| !cells[i]));
            let codes: Vec<u8> = (0..w * h).map(|_| (r() % 4) as u8).collect();
            for code in 0..4 {
                let mut g = BitGrid::new(w, h);
                let other = (code + 1) % 4;
                let mut o = BitGrid::new(w, h);
                for y in 0..h {
                    let row = &codes[y * w..(y + 1) * w];
                    BitGrid::fill_row_eq([&mut g, &mut o], y, row, [code, other]);
                }
                assert_eq!(g, BitGrid::from_fn(w, h, |i| codes[i] == code));
                assert_eq!(o, BitGrid::from_fn(w, h, |i| codes[i] == other));
                let mut one = BitGrid::new(w, h);
                for y in 0..h {
                    BitGrid::fill_row_eq([&mut one], y, &codes[y * w..(y + 1) * w], [code]);
                }
                assert_eq!(one, g);
            }
            let mut full = BitGrid::new(w, h);
            full.complement();
            assert_eq!(full, BitGrid::from_fn(w, h, |_| true));
        }
    }

    #[test]
    fn windows_read_zero_outside_the_store() {
        let mut g = BitGrid::new(3, 1);
        g.set(0, 0, true);
        let p = g.pad(0, 0) as isize;
        assert_eq!(g.window(p), 1);
        assert_eq!(g.window(p - 63), 1 << 63);
        assert_eq!(g.window(-1000), 0);
        assert_eq!(g.window(1 << 20), 0);
        assert_eq!(g.ones().collect::<Vec<_>>(), vec![p as usize]);
    }
}
