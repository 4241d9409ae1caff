//! Packing by outline on a grid of cells, for atlases whose boxes leave the square poorly
//! used. A ring's box packs its empty middle, two discs' boxes cannot share a corner, and a
//! sphere's two halves cut at cones are ragged: packed as boxes, such atlases used 22–47 %
//! of the square. Here every chart is rasterised conservatively (the cells its outline
//! touches and those inside it) in the rotation its box was packed in and a quarter turn of
//! it (every eighth of a turn when there are few charts), and placed, largest box first,
//! where its top is lowest and then leftmost among the positions whose cells keep one free
//! cell from every chart placed before (a ring's hole takes the small charts; a grid row is
//! searched at once for where a few of the chart's rows fit, and only those places are tested
//! whole). A cell is at least the gap wide, so one free cell keeps the gap; the grid starts
//! half a gap inside the square. The global scale is searched by bisection above the box
//! packer's, and the grid's result is kept only when it packs larger. A few charts are then
//! searched again on the finest grid, each in the rotation found (see [`pack`]).

use crate::buckets::Buckets;
use crate::geom::{signed_area2, V2};
use crate::pack::{rotated_bounds, Placement};
use rustc_hash::FxHashMap;

/// Most bisection steps on the scale between the box packer's and the bound of a full square.
const BISECTION_STEPS: usize = 6;
/// The first scale tried is this much above the box packer's.
const FIRST_STEP: f64 = 0.01;
/// Cells across the square: about this many per √(chart count) ...
const CELLS_PER_SQRT_CHART: f64 = 32.0;
/// ... within these bounds (a cell is never narrower than the gap). At 64 a lone sphere's two
/// pieces had cells of 16 texels at 1024² and used 0.383 of the square; at 128, 0.399
/// (`occt_bug24283_spheres` 0.496 → 0.530), for a few percent more UV time.
const MIN_CELLS: f64 = 128.0;
const MAX_CELLS: f64 = 256.0;
/// Atlases of at most this many charts try each chart in every eighth of a turn (see
/// [`turns`]); at 40, `trimesh_base_interface` (30 charts) went 0.44 → 0.46 for eight times
/// its UV time.
const FEW_CHARTS: usize = 8;
/// A triangle whose box spans at most this many cells marks them all untested.
const SMALL_BOX_CELLS: usize = 4;
/// A cell is tested against a triangle inflated by this fraction of a cell, so that rounding
/// of the corners never leaves a touched cell unmarked.
const CELL_EPS: f64 = 1e-6;

/// One chart to pack: its triangles' (u,v), the scale that brings them to their 3D size,
/// and the rotation (cos, sin) it starts in.
pub(crate) struct Outline<'a> {
    uv: &'a [[V2; 3]],
    density: f64,
    rotation: (f64, f64),
    /// The chart's outline, found once ([`outline_of`]).
    outline: Option<Vec<[V2; 2]>>,
}

impl<'a> Outline<'a> {
    pub(crate) fn new(uv: &'a [[V2; 3]], density: f64, rotation: (f64, f64)) -> Self {
        Outline { uv, density, rotation, outline: outline_of(uv) }
    }
}

/// A chart rasterised in one orientation: `w` × `h` cells, `rows` bitsets of `words` words
/// each, and the same cells grown by one in every direction (`grown`, (w + 2) × (h + 2),
/// `grown_words` per row), which is what a placed chart blocks.
struct Mask {
    w: usize,
    h: usize,
    words: usize,
    rows: Vec<u64>,
    grown_words: usize,
    grown: Vec<u64>,
    /// The rotation (cos, sin) and the low corner of the rotated, scaled chart in cells.
    cos: f64,
    sin: f64,
    low: V2,
    /// Per row, the longest run of touched cells: a grid row with no free run as long cannot
    /// take that row.
    need: Vec<u16>,
    /// A few rows (the first, the last, the middle and the widest) as runs (row, start,
    /// length) of touched cells: where they fit is found for a whole grid row at once.
    probe: Vec<(usize, usize, usize)>,
}

/// The outline of a chart: its edges that no other of its triangles uses (reversed), or
/// `None` when a triangle turns clockwise (a fold the finish step flattens later), where the
/// inside is not the region the outline bounds. Unlike `metrics::uv_boundary_segments` it
/// matches directed edges by their exact corners, so that the outline's crossings pair up.
fn outline_of(uv: &[[V2; 3]]) -> Option<Vec<[V2; 2]>> {
    if uv.iter().any(|q| signed_area2(q[0], q[1], q[2]) < 0.0) {
        return None;
    }
    let key = |a: V2, b: V2| [a[0].to_bits(), a[1].to_bits(), b[0].to_bits(), b[1].to_bits()];
    let mut open: FxHashMap<[u64; 4], [V2; 2]> = FxHashMap::default();
    for q in uv {
        for e in 0..3 {
            let (a, b) = (q[e], q[(e + 1) % 3]);
            if open.remove(&key(b, a)).is_none() {
                open.insert(key(a, b), [a, b]);
            }
        }
    }
    let mut edges: Vec<([u64; 4], [V2; 2])> = open.into_iter().collect();
    edges.sort_unstable_by_key(|e| e.0);
    Some(edges.into_iter().map(|e| e.1).collect())
}

/// The low corner of the chart scaled by `k` (cells per chart unit) in the rotation (cos, sin),
/// and the cells it spans across and up.
fn extent(o: &Outline, k: f64, cos: f64, sin: f64) -> (V2, usize, usize) {
    // The extremes of the outline (else of every corner), rotated; scaling by k > 0 keeps
    // them the extremes of the scaled rotation, to the bit.
    let (low, high) = match &o.outline {
        Some(edges) => rotated_bounds(edges.iter().flatten(), cos, sin),
        None => rotated_bounds(o.uv.iter().flatten(), cos, sin),
    };
    let (mut low, mut high) = (low.map(|v| k * v), high.map(|v| k * v));
    if !low[0].is_finite() {
        low = [0.0; 2];
        high = [0.0; 2];
    }
    let w = ((high[0] - low[0] + 2.0 * CELL_EPS).ceil() as usize).max(1);
    let h = ((high[1] - low[1] + 2.0 * CELL_EPS).ceil() as usize).max(1);
    (low, w, h)
}

/// A `w` × `h` grid of cells, each row a bitset of `words` words.
struct Cells {
    w: usize,
    h: usize,
    words: usize,
    bits: Vec<u64>,
}

impl Cells {
    fn new(w: usize, h: usize) -> Self {
        let words = w.div_ceil(64);
        Cells { w, h, words, bits: vec![0; words * h] }
    }

    /// Sets cells `first..=last` (`first` ≤ `last` < `w`) of row `y`.
    fn set_run(&mut self, y: usize, first: usize, last: usize) {
        debug_assert!(first <= last && last < self.w, "run {first}..={last} of {} cells", self.w);
        let row = &mut self.bits[y * self.words..(y + 1) * self.words];
        let (a, b) = (first / 64, last / 64);
        let low = u64::MAX << (first % 64);
        let high = u64::MAX >> (63 - last % 64);
        if a == b {
            row[a] |= low & high;
        } else {
            row[a] |= low;
            row[a + 1..b].fill(u64::MAX);
            row[b] |= high;
        }
    }

    fn is_empty(&self) -> bool {
        self.bits.iter().all(|&v| v == 0)
    }

    /// Whether cell `x` of row `y` is set.
    #[cfg(test)]
    fn is_set(&self, x: usize, y: usize) -> bool {
        self.bits[y * self.words + x / 64] >> (x % 64) & 1 == 1
    }

    fn clear(&mut self) {
        self.bits.fill(0);
    }
}

/// Conservative rasterisation of the chart at `scale` (global) in the rotation (cos, sin) into
/// cells of `cell` UV units (nothing when it spans more than `max_cells`): the cells its outline
/// touches and those whose centre is inside it (a cell the outline misses is wholly in or out),
/// else those its triangles touch.
fn rasterise(o: &Outline, scale: f64, cos: f64, sin: f64, cell: f64, max_cells: usize) -> Mask {
    let k = scale * o.density / cell;
    let rot = |p: V2| [k * (cos * p[0] - sin * p[1]), k * (sin * p[0] + cos * p[1])];
    let (low, w, h) = extent(o, k, cos, sin);
    if w > max_cells || h > max_cells {
        // Larger than the grid: nothing to rasterise, it fits nowhere.
        let (need, probe) = (Vec::new(), Vec::new());
        return Mask {
            w,
            h,
            words: 0,
            rows: Vec::new(),
            grown_words: 0,
            grown: Vec::new(),
            cos,
            sin,
            low,
            need,
            probe,
        };
    }
    // Corners in cells, shifted so the chart's low corner sits CELL_EPS inside cell 0.
    let to_cells = |p: V2| {
        let r = rot(p);
        [r[0] - low[0] + CELL_EPS, r[1] - low[1] + CELL_EPS]
    };
    let mut hit = Cells::new(w, h);
    // An outline that marks nothing (none, or not finite) leaves it to the triangles.
    let filled = o.outline.as_ref().is_some_and(|edges| {
        let edges: Vec<[V2; 2]> = edges.iter().map(|e| e.map(to_cells)).collect();
        for e in &edges {
            mark_triangle(e, &mut hit);
        }
        fill_inside(&edges, &mut hit) && !hit.is_empty()
    });
    if !filled {
        hit.clear();
        for q in o.uv {
            mark_triangle(&q.map(to_cells), &mut hit);
        }
    }
    let Cells { words, bits: rows, .. } = hit;
    let (gw, gh) = (w + 2, h + 2);
    let grown_words = gw.div_ceil(64);
    let mut grown = vec![0u64; grown_words * gh];
    let need: Vec<u16> = (0..h).map(|y| longest_run(&rows[y * words..(y + 1) * words], 0, w, true)).collect();
    grow(&rows, words, h, &mut grown, grown_words);
    let widest = (0..h).max_by_key(|&y| (need[y], std::cmp::Reverse(y))).unwrap_or(0);
    let mut probe_rows = vec![0, h - 1, h / 2, widest];
    probe_rows.sort_unstable();
    probe_rows.dedup();
    let mut probe = Vec::new();
    for y in probe_rows {
        let row = &rows[y * words..(y + 1) * words];
        let mut x = next_bit(row, 0, true);
        while x < w {
            let stop = next_bit(row, x, false).min(w);
            probe.push((y, x, stop - x));
            x = next_bit(row, stop, true);
        }
    }
    Mask { w, h, words, rows, grown_words, grown, cos, sin, low, need, probe }
}

/// The first bit at or after `from` of `bits` that is `set` (1) or not, or `bits.len() × 64`
/// when there is none.
fn next_bit(bits: &[u64], from: usize, set: bool) -> usize {
    let mut k = from / 64;
    if k >= bits.len() {
        return bits.len() * 64;
    }
    let flip = |v: u64| if set { v } else { !v };
    let mut v = flip(bits[k]) & (u64::MAX << (from % 64));
    loop {
        if v != 0 {
            return 64 * k + v.trailing_zeros() as usize;
        }
        k += 1;
        if k == bits.len() {
            return bits.len() * 64;
        }
        v = flip(bits[k]);
    }
}

/// The longest run of bits equal to `set` among bits `from..end` of `bits` (bits past the end
/// of `bits` are not counted), a run at a time.
fn longest_run(bits: &[u64], from: usize, end: usize, set: bool) -> u16 {
    let end = end.min(64 * bits.len());
    let (mut x, mut longest) = (from, 0usize);
    while x < end {
        let start = next_bit(bits, x, set);
        if start >= end {
            break;
        }
        let stop = next_bit(bits, start, !set).min(end);
        longest = longest.max(stop - start);
        x = stop;
    }
    longest as u16
}

/// Sets in `grown` (`grown_words` per row, two more rows than `rows`) every cell within one of
/// a set cell of `rows` (`words` per row, `h` rows), shifted one cell along x and y: cell
/// (x, y) of `rows` sets cells x..=x + 2 of rows y..=y + 2. A row at a time, by shifting words.
fn grow(rows: &[u64], words: usize, h: usize, grown: &mut [u64], grown_words: usize) {
    let mut spread = vec![0u64; grown_words];
    for y in 0..h {
        spread.fill(0);
        for (i, &v) in rows[y * words..(y + 1) * words].iter().enumerate() {
            spread[i] |= v | (v << 1) | (v << 2);
            if let Some(next) = spread.get_mut(i + 1) {
                *next |= (v >> 63) | (v >> 62);
            }
        }
        for gy in y..y + 3 {
            for (g, &sp) in grown[gy * grown_words..(gy + 1) * grown_words].iter_mut().zip(&spread) {
                *g |= sp;
            }
        }
    }
}

/// `⌊v⌋` clamped to `0..n` (`n` > 0), for `v` finite or NaN (0): by truncation, which is the
/// floor for `v` ≥ 0 and any `v` < 0 clamps to 0 (a call to `floor` was a fifth of the
/// marking's instructions).
fn floor_in(v: f64, n: usize) -> usize {
    (v.max(0.0) as usize).min(n - 1)
}

/// `⌈max(v, lo)⌉`, for `v` finite or NaN (`lo`); it is `max(⌈v⌉, lo)` as `lo` is whole.
fn ceil_from(v: f64, lo: usize) -> usize {
    let v = v.max(lo as f64);
    let t = v as usize;
    if (t as f64) < v {
        t.saturating_add(1)
    } else {
        t
    }
}

/// Marks the cells of the `w` × `h` grid whose centre the closed outline `edges` (in cells)
/// encloses, by the parity of its crossings on each row of centres; `false` when a row has
/// an odd count (an outline that does not close).
fn fill_inside(edges: &[[V2; 2]], hit: &mut Cells) -> bool {
    let (w, h) = (hit.w, hit.h);
    // Each edge, lower end first, with the rows whose centre j + ½ lies in [p.y, q.y).
    let spans = || {
        edges.iter().filter_map(move |&[a, b]| {
            let (p, q) = if a[1] <= b[1] { (a, b) } else { (b, a) };
            (p[1] != q[1]).then(|| (p, q, ceil_from(p[1] - 0.5, 0), ceil_from(q[1] - 0.5, 0).min(h)))
        })
    };
    // The crossings of all rows in one array, row after row: a vector per row was an
    // allocation per row of every chart's every rasterisation (on assembly_parts, growing and
    // freeing them took the rasterisation from 1.47 to 1.67 G instructions).
    let mut crossings = Buckets::new(
        h,
        spans().flat_map(|(_, _, first, end)| first..end),
        spans().flat_map(|(p, q, first, end)| {
            (first..end).map(move |j| (j, p[0] + (j as f64 + 0.5 - p[1]) * (q[0] - p[0]) / (q[1] - p[1])))
        }),
    );
    for j in 0..h {
        let row = crossings.get_mut(j);
        if row.len() % 2 == 1 {
            return false;
        }
        row.sort_by(f64::total_cmp);
        for pair in row.chunks(2) {
            let first = ceil_from(pair[0] - 0.5, 0);
            let end = ceil_from(pair[1] - 0.5, 0).min(w);
            if first < end {
                hit.set_run(j, first, end - 1);
            }
        }
    }
    true
}

/// Marks every cell of `hit` that the triangle or segment `t` (its two or three corners, in
/// cells) touches, the cell's box inflated by [`CELL_EPS`].
///
/// Row by row: the triangle cut to the row's band is convex, so the row's touched cells are
/// those whose span meets the x-range of that cut, which is found from the corners inside the
/// band and the sides' crossings of its two lines.
fn mark_triangle(t: &[V2], hit: &mut Cells) {
    let (w, h) = (hit.w, hit.h);
    let lo_x = t.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min) - CELL_EPS;
    let hi_x = t.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max) + CELL_EPS;
    let lo_y = t.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min) - CELL_EPS;
    let hi_y = t.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max) + CELL_EPS;
    if !(lo_x.is_finite() && hi_x.is_finite() && lo_y.is_finite() && hi_y.is_finite()) {
        return;
    }
    let (x0, x1, y0, y1) = (floor_in(lo_x, w), floor_in(hi_x, w), floor_in(lo_y, h), floor_in(hi_y, h));
    if (x1 - x0 + 1) * (y1 - y0 + 1) <= SMALL_BOX_CELLS {
        // A small triangle: its box's cells are marked without testing (conservative, and
        // its neighbours touch them anyway).
        for y in y0..=y1 {
            hit.set_run(y, x0, x1);
        }
        return;
    }
    for y in y0..=y1 {
        let Some((from, to)) = band_span(t, y as f64 - CELL_EPS, y as f64 + 1.0 + CELL_EPS) else {
            continue;
        };
        // Cell x spans [x − ε, x + 1 + ε]: it meets [from, to] when x ≥ from − 1 − ε and
        // x ≤ to + ε (none when that is left of cell 0).
        if to + CELL_EPS < 0.0 {
            continue;
        }
        let first = ceil_from(from - 1.0 - CELL_EPS, x0);
        let last = floor_in(to + CELL_EPS, w).min(x1);
        if first <= last {
            hit.set_run(y, first, last);
        }
    }
}

/// The x-range of the triangle or segment `t` cut to the band `b0 ≤ y ≤ b1`, or `None` when
/// they do not meet.
fn band_span(t: &[V2], b0: f64, b1: f64) -> Option<(f64, f64)> {
    let (mut from, mut to) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |x: f64| {
        from = from.min(x);
        to = to.max(x);
    };
    for (i, p) in t.iter().enumerate() {
        if (b0..=b1).contains(&p[1]) {
            take(p[0]);
        }
        let q = t[(i + 1) % t.len()];
        let (ylo, yhi) = if p[1] <= q[1] { (p[1], q[1]) } else { (q[1], p[1]) };
        if ylo == yhi {
            continue;
        }
        for b in [b0, b1] {
            if ylo < b && b < yhi {
                take(p[0] + (b - p[1]) * (q[0] - p[0]) / (q[1] - p[1]));
            }
        }
    }
    (from <= to).then_some((from, to))
}

/// Whether `row` (a bitset) has any of `mask`'s bits set once shifted left by `shift` bits.
fn collides(row: &[u64], mask: &[u64], shift: usize) -> bool {
    let (w0, sh) = (shift / 64, shift % 64);
    for (k, &m) in mask.iter().enumerate() {
        if m == 0 {
            continue;
        }
        if row[w0 + k] & (m << sh) != 0 {
            return true;
        }
        if sh > 0 && row[w0 + k + 1] & (m >> (64 - sh)) != 0 {
            return true;
        }
    }
    false
}

/// ORs `mask` shifted left by `shift` bits into `row`.
fn stamp(row: &mut [u64], mask: &[u64], shift: usize) {
    let (w0, sh) = (shift / 64, shift % 64);
    for (k, &m) in mask.iter().enumerate() {
        row[w0 + k] |= m << sh;
        if sh > 0 {
            row[w0 + k + 1] |= m >> (64 - sh);
        }
    }
}

/// Word `i` of the bitset `v` shifted towards bit 0 by `k` bits (bits from beyond are 0).
fn word_down(v: &[u64], i: usize, k: usize) -> u64 {
    let (q, sh) = (k / 64, k % 64);
    let lo = v.get(i + q).copied().unwrap_or(0);
    let hi = v.get(i + q + 1).copied().unwrap_or(0);
    if sh == 0 {
        lo
    } else {
        (lo >> sh) | (hi << (64 - sh))
    }
}

/// `dst` = `src` shifted towards bit 0 by `k` bits.
fn shift_down(src: &[u64], k: usize, dst: &mut [u64]) {
    for (i, d) in dst.iter_mut().enumerate() {
        *d = word_down(src, i, k);
    }
}

/// `v` = OR of `v` shifted down by 0 ..= `len` − 1 bits (by doubling: about log₂ len shifts).
fn spread_down(v: &mut [u64], len: usize) {
    let mut covered = 1;
    while covered < len {
        let k = covered.min(len - covered);
        // Ascending: word i reads only words ≥ i, not yet changed.
        for i in 0..v.len() {
            v[i] |= word_down(v, i, k);
        }
        covered += k;
    }
}

/// The grid: `n` × `n` cells of `cell` UV units from (origin, origin); `blocked` has a border
/// of one cell (index = cell + 1) and `words` words per row, two spare.
struct Grid {
    n: usize,
    words: usize,
    blocked: Vec<u64>,
    /// Per row of `blocked`, the longest run of free cells inside the grid.
    free_run: Vec<u16>,
}

impl Grid {
    fn new(n: usize) -> Self {
        let words = (n + 2).div_ceil(64) + 2;
        Grid { n, words, blocked: vec![0; words * (n + 2)], free_run: vec![n as u16; n + 2] }
    }

    fn update_free_run(&mut self, row: usize) {
        let bits = &self.blocked[row * self.words..(row + 1) * self.words];
        self.free_run[row] = longest_run(bits, 1, self.n + 1, false);
    }

    fn fits(&self, m: &Mask, x: usize, y: usize, first: &mut usize) -> bool {
        // The row that collided last is tried first: neighbouring positions collide alike.
        let row = |r: usize| &self.blocked[(y + r + 1) * self.words..(y + r + 2) * self.words];
        let mrow = |r: usize| &m.rows[r * m.words..(r + 1) * m.words];
        if *first < m.h && collides(row(*first), mrow(*first), x + 1) {
            return false;
        }
        for r in 0..m.h {
            if r != *first && collides(row(r), mrow(r), x + 1) {
                *first = r;
                return false;
            }
        }
        true
    }

    fn place(&mut self, m: &Mask, x: usize, y: usize) {
        for r in 0..m.h + 2 {
            let row = &mut self.blocked[(y + r) * self.words..(y + r + 1) * self.words];
            stamp(row, &m.grown[r * m.grown_words..(r + 1) * m.grown_words], x);
            self.update_free_run(y + r);
        }
    }

    /// Lowest top, then leftmost, position of any of `masks` (the orientations of one chart):
    /// (orientation, x, y), or `None` when none fits.
    fn find(&self, masks: &[Mask]) -> Option<(usize, usize, usize)> {
        let mut best: Option<(usize, usize, usize, usize)> = None; // top, x, orientation, y
        for (o, m) in masks.iter().enumerate() {
            if m.w > self.n || m.h > self.n {
                continue;
            }
            let mut first = 0;
            let last_x = self.n - m.w;
            let (mut blocked_x, mut run) = (vec![0u64; self.words], vec![0u64; self.words]);
            'rows: for y in 0..=self.n - m.h {
                if best.is_some_and(|b| y + m.h > b.0) {
                    break;
                }
                if (0..m.h).any(|r| self.free_run[y + r + 1] < m.need[r]) {
                    continue;
                }
                // Bit x of `blocked_x`: a probe row collides at (x, y).
                blocked_x.fill(0);
                for &(r, start, len) in &m.probe {
                    let row = &self.blocked[(y + r + 1) * self.words..(y + r + 2) * self.words];
                    shift_down(row, 1 + start, &mut run);
                    spread_down(&mut run, len);
                    for (b, r) in blocked_x.iter_mut().zip(&run) {
                        *b |= r;
                    }
                }
                for (k, &word) in blocked_x.iter().enumerate() {
                    let mut open = !word;
                    while open != 0 {
                        let x = 64 * k + open.trailing_zeros() as usize;
                        if x > last_x {
                            continue 'rows;
                        }
                        open &= open - 1;
                        if self.fits(m, x, y, &mut first) {
                            let key = (y + m.h, x);
                            if best.is_none_or(|b| key < (b.0, b.1)) {
                                best = Some((key.0, key.1, o, y));
                            }
                            break 'rows;
                        }
                    }
                }
            }
        }
        best.map(|b| (b.2, b.1, b.3))
    }
}

/// The rotations (cos, sin) each chart is tried in, after its box's: the box's own and its
/// quarter turn (half turns packed no better over the corpus, for twice the time), and with
/// few charts every eighth of a turn. Two discs, a sphere's halves or four triangles nest
/// turned: `axom_tet` 0.43 → 0.54 of the square, `cone` 0.54 → 0.62, the sphere 0.40 → 0.43,
/// `kcl_ball-bearing` 0.495 → 0.512, `occt_bug28414` 0.46 → 0.49; the UV time of those nine
/// files, alternating runs, 3.60–4.47 s against 4.16–4.28 s before. Every sixteenth of a turn
/// packed no better for twice the time.
fn turns(charts: usize) -> Vec<(f64, f64)> {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    if charts <= FEW_CHARTS {
        // Exact where exact values exist: the quarter turns stay quarter turns to the bit.
        vec![(1.0, 0.0), (h, h), (0.0, 1.0), (-h, h), (-1.0, 0.0), (-h, -h), (0.0, -1.0), (h, -h)]
    } else {
        vec![(1.0, 0.0), (0.0, 1.0)]
    }
}

/// Cells across the square of the grid the charts are packed on first.
fn coarse_cells(charts: usize) -> f64 {
    (CELLS_PER_SQRT_CHART * (charts as f64).sqrt()).clamp(MIN_CELLS, MAX_CELLS)
}

/// Packs the charts at global `scale` on a grid of `cells_across` cells, each chart tried in
/// `turns` of its rotation; `None` when one does not fit.
fn pack_at(
    outlines: &[Outline],
    scale: f64,
    gap: f64,
    cells_across: f64,
    turns: &[(f64, f64)],
) -> Option<Vec<Placement>> {
    let cell = ((1.0 - gap) / cells_across).max(gap);
    let n = ((1.0 - gap) / cell).floor() as usize;
    let origin = 0.5 * gap;
    // A chart's masks are made when it is placed: a packing that fails does not rasterise the
    // charts after the one that does not fit.
    let masks_of = |o: &Outline| -> Vec<Mask> {
        let (c, s) = o.rotation;
        turns.iter().map(|&(tc, ts)| rasterise(o, scale, tc * c - ts * s, ts * c + tc * s, cell, n)).collect()
    };
    let box_cells: Vec<usize> = outlines
        .iter()
        .map(|o| {
            let (_, w, h) = extent(o, scale * o.density / cell, o.rotation.0, o.rotation.1);
            w.saturating_mul(h)
        })
        .collect();
    let mut order: Vec<usize> = (0..outlines.len()).collect();
    order.sort_by(|&a, &b| box_cells[b].cmp(&box_cells[a]).then(a.cmp(&b)));
    let mut grid = Grid::new(n);
    let mut out = vec![Placement { scale: 0.0, cos: 1.0, sin: 0.0, offset: [0.0; 2] }; outlines.len()];
    for i in order {
        let masks = masks_of(&outlines[i]);
        let (o, x, y) = grid.find(&masks)?;
        let m = &masks[o];
        grid.place(m, x, y);
        let k = scale * outlines[i].density;
        // The rotated chart's low corner (in cells, CELL_EPS inside) goes to cell (x, y).
        out[i] = Placement {
            scale: k,
            cos: m.cos,
            sin: m.sin,
            offset: [
                origin + cell * (x as f64 + CELL_EPS - m.low[0]),
                origin + cell * (y as f64 + CELL_EPS - m.low[1]),
            ],
        };
    }
    Some(out)
}

/// The largest scale above `floor` (the box packer's) at which the grid packs every chart,
/// with its placements; `None` when it packs none above `floor`. `bound` is the scale at
/// which the charts' area would fill the square.
///
/// Few charts are then packed again on the finest grid, each in the rotation the first packing
/// gave it, from the scale found upwards: on the coarse grid a cell of 8 texels at 1024² keeps
/// twice the gap of 4 between charts, and a torus in three rings used 0.4996 of the square
/// (`occt_bug28414`; now 0.510 at 2 texels).
pub(crate) fn pack(outlines: &[Outline], gap: f64, floor: f64, bound: f64) -> Option<(f64, Vec<Placement>)> {
    let coarse = coarse_cells(outlines.len());
    let (scale, placed) = search(outlines, gap, floor, bound, coarse, &turns(outlines.len()))?;
    if outlines.len() > FEW_CHARTS || coarse >= MAX_CELLS {
        return Some((scale, placed));
    }
    let turned: Vec<Outline> = outlines
        .iter()
        .zip(&placed)
        .map(|(o, p)| Outline { uv: o.uv, density: o.density, rotation: (p.cos, p.sin), outline: o.outline.clone() })
        .collect();
    match search(&turned, gap, scale, bound, MAX_CELLS, &[(1.0, 0.0)]) {
        Some(fine) => Some(fine),
        None => Some((scale, placed)),
    }
}

/// The bisection of [`pack`] on one grid.
fn search(
    outlines: &[Outline],
    gap: f64,
    floor: f64,
    bound: f64,
    cells_across: f64,
    turns: &[(f64, f64)],
) -> Option<(f64, Vec<Placement>)> {
    let (mut lo, mut hi) = (floor, bound);
    let mut best = None;
    for step in 0..BISECTION_STEPS {
        if hi <= lo {
            break;
        }
        // First just above the boxes' scale: most atlases that the grid does not improve fail
        // there, on one packing.
        let mid = if step == 0 { (floor * (1.0 + FIRST_STEP)).min(hi) } else { 0.5 * (lo + hi) };
        match pack_at(outlines, mid, gap, cells_across, turns) {
            Some(p) => {
                lo = mid;
                best = Some((mid, p));
            }
            None if step == 0 => return None,
            None => hi = mid,
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{min_gap_texels, overlap_texels};

    /// `n` segments between radii `r` and `big` about the origin, segment i from angle(i) to
    /// angle(i + 1).
    fn band(n: usize, angle: impl Fn(usize) -> f64, r: f64, big: f64) -> Vec<[V2; 3]> {
        let at = |rad: f64, i: usize| [rad * angle(i).cos(), rad * angle(i).sin()];
        (0..n)
            .flat_map(|i| [[at(r, i), at(big, i), at(big, i + 1)], [at(r, i), at(big, i + 1), at(r, i + 1)]])
            .collect()
    }

    /// A ring (annulus) of `n` segments between radii `r` and `big`, centred at the origin (its
    /// last segment ends on its first corners' exact values, so its outline closes).
    fn ring(n: usize, r: f64, big: f64) -> Vec<[V2; 3]> {
        band(n, |i| std::f64::consts::TAU * (i % n) as f64 / n as f64, r, big)
    }

    fn square(side: f64) -> Vec<[V2; 3]> {
        vec![[[0.0, 0.0], [side, 0.0], [side, side]], [[0.0, 0.0], [side, side], [0.0, side]]]
    }

    /// Shifting and spreading across words: bit x of the result is set where any of bits
    /// x + k ..= x + k + len − 1 of the source is.
    #[test]
    fn a_row_is_shifted_and_spread_across_words() {
        let src = [1u64 << 3, 1u64 << 5, 0];
        for (k, len) in [(0, 1), (2, 1), (1, 7), (60, 9), (3, 70)] {
            let mut v = [0u64; 3];
            shift_down(&src, k, &mut v);
            spread_down(&mut v, len);
            for x in 0..192 {
                let any = (x + k..x + k + len).any(|b| b < 192 && src[b / 64] >> (b % 64) & 1 == 1);
                assert_eq!(v[x / 64] >> (x % 64) & 1 == 1, any, "k {k} len {len} x {x}");
            }
        }
    }

    /// The cells a triangle or segment touches, by the separating-axis test on each cell of
    /// its box: the reference for [`mark_triangle`]'s rows.
    fn touched_cell_by_cell(t: &[V2; 3], w: usize, h: usize) -> Vec<bool> {
        let mut hit = vec![false; w * h];
        let twice_area = (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[1][1] - t[0][1]) * (t[2][0] - t[0][0]);
        for y in 0..h {
            for x in 0..w {
                let (a0, a1) = (x as f64 - CELL_EPS, x as f64 + 1.0 + CELL_EPS);
                let (b0, b1) = (y as f64 - CELL_EPS, y as f64 + 1.0 + CELL_EPS);
                let off_box = t.iter().all(|p| p[0] < a0) || t.iter().all(|p| p[0] > a1);
                let off_box = off_box || t.iter().all(|p| p[1] < b0) || t.iter().all(|p| p[1] > b1);
                let corners = [[a0, b0], [a1, b0], [a0, b1], [a1, b1]];
                let off_side = (0..3).any(|e| {
                    let (p, q) = (t[e], t[(e + 1) % 3]);
                    let side = |c: &V2| (q[0] - p[0]) * (c[1] - p[1]) - (q[1] - p[1]) * (c[0] - p[0]);
                    if twice_area == 0.0 {
                        corners.iter().all(|c| side(c) > 0.0) || corners.iter().all(|c| side(c) < 0.0)
                    } else {
                        corners.iter().all(|c| twice_area.signum() * side(c) < 0.0)
                    }
                });
                hit[y * w + x] = !off_box && !off_side;
            }
        }
        hit
    }

    /// Marking a triangle's or a segment's cells row by row marks what the per-cell test
    /// marks: thin, wide, steep, axis-aligned and degenerate ones, corners on cell lines,
    /// ones partly or wholly off the grid, rows across words; a segment, given by its ends
    /// or as a triangle with a repeated corner. (Boxes of at most [`SMALL_BOX_CELLS`] cells
    /// are marked whole, untested.)
    #[test]
    fn rows_of_a_triangle_are_the_cells_it_touches() {
        let (w, h) = (150, 20);
        let shapes: [[V2; 3]; 13] = [
            [[0.3, 0.2], [22.7, 3.1], [5.5, 18.9]],
            [[1.1, 0.5], [23.2, 1.4], [23.2, 1.4]],
            [[2.5, 19.5], [3.0, 0.25], [3.0, 0.25]],
            [[0.5, 4.0], [20.5, 4.0], [20.5, 4.0]],
            [[7.0, 2.0], [7.0, 15.0], [12.0, 15.0]],
            [[2.0, 3.0], [10.0, 11.0], [18.0, 19.0]],
            [[21.9, 0.1], [0.1, 19.9], [0.2, 19.95]],
            [[5.0, 5.0], [15.0, 5.0], [10.0, 5.0 + 1e-9]],
            [[1.5, 2.5], [148.5, 9.0], [60.0, 17.5]],
            [[-10.0, 2.0], [-5.0, 12.0], [-3.0, 4.0]],
            [[-5.0, 3.0], [30.0, 9.0], [10.0, 25.0]],
            [[140.0, -4.0], [160.0, 8.0], [145.0, 30.0]],
            [[70.0, -3.0], [200.0, 0.5], [200.0, 0.5]],
        ];
        let marked = |t: &[V2]| {
            let mut cells = Cells::new(w, h);
            mark_triangle(t, &mut cells);
            (0..w * h).map(|c| cells.is_set(c % w, c / w)).collect::<Vec<bool>>()
        };
        for t in shapes {
            let hit = marked(&t);
            let span = |a: usize, n: usize| {
                let low = t.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min) - CELL_EPS;
                let high = t.iter().map(|p| p[a]).fold(f64::NEG_INFINITY, f64::max) + CELL_EPS;
                floor_in(high, n) - floor_in(low, n) + 1
            };
            if span(0, w) * span(1, h) > SMALL_BOX_CELLS {
                assert_eq!(hit, touched_cell_by_cell(&t, w, h), "{t:?}");
            }
            if t[1] == t[2] {
                // A segment given by its two ends marks what it does as a triangle.
                assert_eq!(marked(&t[..2]), hit, "{t:?}");
            }
        }
    }

    /// Cell coordinates by truncation are the floor's and the ceiling's, clamped: negative,
    /// whole, fractional, huge and NaN values.
    #[test]
    fn truncation_rounds_as_floor_and_ceil() {
        for v in [-3.5, -1.0, -0.25, -0.0, 0.0, 0.5, 1.0, 6.999_999, 7.0, 7.25, 1e30, f64::NAN] {
            let floor = (v.floor().max(0.0) as usize).min(9);
            assert_eq!(floor_in(v, 10), floor, "floor of {v}");
            for lo in [0, 3] {
                assert_eq!(ceil_from(v, lo), v.ceil().max(lo as f64) as usize, "ceiling of {v} from {lo}");
            }
        }
    }

    /// A run of cells is set a word at a time within a word, across one edge and across
    /// several, and leaves the other rows alone.
    #[test]
    fn runs_of_cells_are_set_across_words() {
        for (first, last) in [(0, 0), (3, 60), (63, 64), (10, 130), (0, 199), (128, 191), (199, 199)] {
            let mut cells = Cells::new(200, 3);
            cells.set_run(1, first, last);
            for y in 0..3 {
                for x in 0..200 {
                    assert_eq!(
                        cells.is_set(x, y),
                        y == 1 && (first..=last).contains(&x),
                        "{first}..={last} at {x}, {y}"
                    );
                }
            }
        }
    }

    /// The longest run of set or clear bits in a range, found a run at a time, is what a walk
    /// over the bits one by one finds.
    #[test]
    fn longest_runs_match_a_bit_by_bit_walk() {
        let patterns: [[u64; 3]; 5] = [
            [0, 0, 0],
            [u64::MAX; 3],
            [0xF0F0_0000_FFFF_0001, 0x8000_0000_0000_0001, 0x00FF],
            [1 << 63, 1, 0],
            [0x5555_5555_5555_5555, 0, u64::MAX],
        ];
        for bits in patterns {
            for (from, end) in
                [(0, 192), (1, 130), (3, 64), (63, 65), (64, 128), (70, 191), (5, 5), (0, 200), (192, 192)]
            {
                for set in [false, true] {
                    let (mut run, mut longest) = (0u16, 0u16);
                    for x in from..end.min(192) {
                        run = if (bits[x / 64] >> (x % 64) & 1 == 1) == set { run + 1 } else { 0 };
                        longest = longest.max(run);
                    }
                    assert_eq!(longest_run(&bits, from, end, set), longest, "{bits:x?} {from}..{end} {set}");
                }
            }
        }
    }

    /// `grow` sets what marking each cell's 3 × 3 block did, across word boundaries too.
    #[test]
    fn growing_by_words_marks_each_cells_block() {
        for w in [1usize, 5, 62, 63, 64, 65, 127, 130] {
            let h = 4;
            let mut rows = Cells::new(w, h);
            let mut naive = Cells::new(w + 2, h + 2);
            for y in 0..h {
                for x in 0..w {
                    // A pattern with runs and gaps, and the last cells of each row.
                    if (x * 7 + y * 3) % 5 < 2 || x + 1 == w {
                        rows.set_run(y, x, x);
                        for gy in y..y + 3 {
                            naive.set_run(gy, x, x + 2);
                        }
                    }
                }
            }
            let mut grown = vec![0u64; naive.bits.len()];
            grow(&rows.bits, rows.words, h, &mut grown, naive.words);
            assert_eq!(grown, naive.bits, "w {w}");
        }
    }

    /// The outline of a ring is its two circles; its hole is left empty on the grid.
    #[test]
    fn a_rings_hole_stays_free() {
        let uv = ring(48, 0.6, 1.0);
        let outline = Outline::new(&uv, 1.0, (1.0, 0.0));
        assert_eq!(outline.outline.as_ref().map(Vec::len), Some(96));
        let m = rasterise(&outline, 1.0, 1.0, 0.0, 0.05, 64);
        // 2 / 0.05 = 40 cells, plus the margin of rounding.
        assert!(m.w == m.h && (40..=41).contains(&m.w), "{} × {}", m.w, m.h);
        let bit = |x: usize, y: usize| m.rows[y * m.words + x / 64] >> (x % 64) & 1 == 1;
        assert!(!bit(20, 20), "the centre is free");
        assert!(bit(20, 3) && bit(3, 20), "the ring is marked");
        assert!(!bit(0, 0), "the box's corner is free");
    }

    /// The charts as placed stay half a gap inside the square, do not overlap at 1024² and
    /// keep 4 texels between them.
    fn assert_placed_apart(charts: &[Vec<[V2; 3]>], placed: &[Placement], gap: f64) {
        let mut corner_uvs = Vec::new();
        let mut chart_of = Vec::new();
        for (ci, (c, p)) in charts.iter().zip(placed).enumerate() {
            for q in c {
                corner_uvs.push(q.map(|v| p.apply(v)));
                chart_of.push(ci as u32);
            }
        }
        assert!(corner_uvs.iter().flatten().all(|p| p.iter().all(|&x| (0.5 * gap..=1.0 - 0.5 * gap).contains(&x))));
        assert_eq!(overlap_texels(&corner_uvs, 1024), 0);
        assert!(min_gap_texels(&corner_uvs, &chart_of, 1024, 8.0) >= 4.0);
    }

    /// Two right isosceles triangles make a square only with one turned half round, which
    /// neither a box's rotation nor its quarter turn gives (boxes side by side reach a scale of
    /// 1/2): with few charts every eighth of a turn is tried, and they nest.
    #[test]
    fn two_right_triangles_nest_half_turned() {
        let tri: Vec<[V2; 3]> = vec![[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]];
        let charts = [tri.clone(), tri];
        let outlines: Vec<Outline> = charts.iter().map(|c| Outline::new(c, 1.0, (1.0, 0.0))).collect();
        let gap = 4.0 / 1024.0;
        let (scale, placed) = pack(&outlines, gap, 0.5, 1.0).expect("packs above the boxes' scale");
        assert!(scale > 0.9, "scale {scale}");
        assert_placed_apart(&charts, &placed, gap);
    }

    /// A sector of a ring: `n` segments over `turn` radians between radii `r` and `big`.
    fn sector(n: usize, turn: f64, r: f64, big: f64) -> Vec<[V2; 3]> {
        band(n, |i| turn * i as f64 / n as f64, r, big)
    }

    /// Three ring sectors (a torus's charts): the finest grid packs them larger than the first
    /// one did, apart and without overlap.
    #[test]
    fn few_charts_are_packed_again_on_the_finest_grid() {
        let charts = [sector(32, 2.4, 0.6, 1.0), sector(32, 2.0, 0.6, 1.0), sector(32, 1.6, 0.6, 1.0)];
        let outlines: Vec<Outline> = charts.iter().map(|c| Outline::new(c, 1.0, (1.0, 0.0))).collect();
        let gap = 4.0 / 1024.0;
        let (floor, bound) = (0.2, 1.0);
        let coarse =
            search(&outlines, gap, floor, bound, coarse_cells(3), &turns(3)).expect("packs on the coarse grid");
        let (scale, placed) = pack(&outlines, gap, floor, bound).expect("packs");
        assert!(scale > coarse.0, "{scale} against {}", coarse.0);
        assert_placed_apart(&charts, &placed, gap);
    }

    /// A small square goes into a ring's hole: the outlines pack at a larger scale than the
    /// boxes can (the square beside the ring), with no overlap and the gap kept.
    #[test]
    fn a_small_chart_nests_in_a_ring() {
        let charts = [ring(64, 0.6, 1.0), square(0.7)];
        let outlines: Vec<Outline> = charts.iter().map(|c| Outline::new(c, 1.0, (1.0, 0.0))).collect();
        let gap = 4.0 / 1024.0;
        // The boxes side by side: 2 + 0.7 wide, so at most 1 / 2.7 of the scale.
        let floor = 1.0 / 2.7;
        let (scale, placed) = pack(&outlines, gap, floor, 0.6).expect("packs above the boxes' scale");
        assert!(scale > 0.45, "scale {scale}");
        assert_placed_apart(&charts, &placed, gap);
    }
}
