//! The rows of a map kept in memory by a front end that hands them out later (Python's
//! `MapResult`: its `.table`, `.write`, `.write_part`), in an eighth of the space of
//! [`Row`]s.
//!
//! A [`Row`] is 204 bytes: the grid coordinates, which the grid gives again from the pose
//! index, and a [`PoseResult`] whose `--limits`, `--modes` and `--wrench` fields are empty
//! in most maps. Keeping a million of them touches 200 MB page by page, which cost the
//! Python map a third more wall-clock time than the CLI (README.md, "Python",
//! "Overhead"). A [`RowStore`] keeps only the measures of the default columns (24 bytes
//! a pose) as long as every pose fits them, and the whole [`PoseResult`] otherwise;
//! [`RowStore::row`] gives back the [`Row`] the pipeline made, bit for bit.

use parafault::map::{PoseGrid, PoseResult};

use crate::map::Row;

/// The measures of a pose of a map without `--limits`, `--modes` or `--wrench` (their
/// fields of [`PoseResult`] are `None` there).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Measures {
    worst_sigma_min: f64,
    min_relative_manipulability: f64,
    n_full: u32,
    reachable: bool,
    all_single_full: bool,
}

impl Measures {
    /// The measures of `r`, or `None` when `r` has a field that they do not hold.
    fn of(r: &PoseResult) -> Option<Measures> {
        let m = Measures {
            worst_sigma_min: r.worst_sigma_min,
            min_relative_manipulability: r.min_relative_manipulability,
            n_full: r.n_full,
            reachable: r.reachable,
            all_single_full: r.all_single_full,
        };
        (m.result() == *r).then_some(m)
    }

    fn result(&self) -> PoseResult {
        PoseResult {
            reachable: self.reachable,
            worst_sigma_min: self.worst_sigma_min,
            min_relative_manipulability: self.min_relative_manipulability,
            n_full: self.n_full,
            all_single_full: self.all_single_full,
            ..PoseResult::default()
        }
    }
}

/// Asks Linux for transparent huge pages (2 MB) for the buffer of `v` while it is still
/// untouched, as numpy does for its large arrays: the kept rows of a million-pose map are
/// 24 MB, whose ~6,000 first-touch faults of 4 KB pages cost more than 5% of the map's
/// time on the benchmark machine; with `madvise` mode (the usual default) they become a
/// dozen. Only the 2 MB-aligned part of a buffer of at least 4 MB is advised; the advice
/// is a hint (an error, or another OS, leaves the ordinary pages).
fn advise_huge_pages<T>(v: &Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = v.capacity().saturating_mul(std::mem::size_of::<T>());
        if bytes < 2 * HUGE {
            return;
        }
        let p = v.as_ptr() as usize;
        let start = p.div_ceil(HUGE).saturating_mul(HUGE);
        let end = p.saturating_add(bytes) / HUGE * HUGE;
        if end > start {
            // SAFETY: [start, end) lies inside the allocation of `v`; MADV_HUGEPAGE only
            // changes how its pages are backed, never their contents.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

#[derive(Clone, Debug)]
enum Kept {
    Measures(Vec<Measures>),
    Full(Vec<PoseResult>),
}

/// The rows of poses `start ..` of a map over `grid`, in pose order.
#[derive(Clone, Debug)]
pub struct RowStore {
    grid: PoseGrid,
    /// The task coordinates that the grid does not set (m, rad), one per coordinate of
    /// the manipulator (3 planar, 6 spatial).
    fixed: Vec<f64>,
    start: usize,
    kept: Kept,
}

impl RowStore {
    /// An empty store for the rows of poses `start ..` of `grid` with the fixed task
    /// coordinates `fixed` (the [`parafault::map::MapOptions::fixed`] of the sweep, 3 or
    /// 6 entries, m and rad), with room for `capacity` rows.
    pub fn new(grid: PoseGrid, fixed: &[f64], start: usize, capacity: usize) -> Self {
        let v = Vec::with_capacity(capacity);
        advise_huge_pages(&v);
        RowStore {
            grid,
            fixed: fixed.to_vec(),
            start,
            kept: Kept::Measures(v),
        }
    }

    /// Appends the measures of `rows`, the next poses in order (their coordinates are
    /// the grid's and are not kept).
    pub fn extend(&mut self, rows: &[Row]) {
        for row in rows {
            if let Kept::Measures(v) = &mut self.kept {
                match Measures::of(&row.r) {
                    Some(m) => {
                        v.push(m);
                        continue;
                    }
                    // a field the compact form does not hold: keep whole results from now
                    None => {
                        let mut full = Vec::with_capacity(v.capacity());
                        full.extend(v.iter().map(Measures::result));
                        self.kept = Kept::Full(full);
                    }
                }
            }
            if let Kept::Full(v) = &mut self.kept {
                v.push(row.r);
            }
        }
    }

    /// The grid of the map.
    pub fn grid(&self) -> &PoseGrid {
        &self.grid
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        match &self.kept {
            Kept::Measures(v) => v.len(),
            Kept::Full(v) => v.len(),
        }
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The measures of row `k` (from 0, pose `start + k`).
    ///
    /// # Panics
    /// If `k >= self.len()`.
    pub fn result(&self, k: usize) -> PoseResult {
        match &self.kept {
            Kept::Measures(v) => v[k].result(),
            Kept::Full(v) => v[k],
        }
    }

    /// Row `k` (from 0, pose `start + k`) as the pipeline made it.
    ///
    /// # Panics
    /// If `k >= self.len()`.
    pub fn row(&self, k: usize) -> Row {
        let mut c = [0.0; 6];
        let c = &mut c[..self.fixed.len()];
        c.copy_from_slice(&self.fixed);
        self.grid.fill(self.start + k, c);
        Row::at(c, self.result(k))
    }

    /// The rows in order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = Row> + '_ {
        (0..self.len()).map(|k| self.row(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parafault::map::grid::GridAxis;
    use parafault::map::{Axis, ModeResult};

    /// x and y over 5 x 3 points; for a spatial grid also roll (coordinate 3).
    fn grid(dim: usize) -> PoseGrid {
        let ax = |coord, min, max, n| GridAxis {
            coord,
            axis: Axis::new(min, max, n).unwrap(),
        };
        let mut axes = vec![ax(0, -1.0, 1.0, 5), ax(1, 0.0, 2.0, 3)];
        if dim == 6 {
            axes.push(ax(3, -0.2, 0.2, 2));
        }
        PoseGrid::new(axes, dim).unwrap()
    }

    /// Row of pose `p` as the pipeline makes it (`Sweep::coords`: fixed, then the grid).
    fn row(store: &RowStore, p: usize, r: PoseResult) -> Row {
        let mut c = store.fixed.clone();
        store.grid.fill(p, &mut c);
        Row::at(&c, r)
    }

    #[test]
    fn spatial_rows_keep_the_fixed_coordinates() {
        let fixed = [0.0, 0.0, 1.0, 0.0, 0.1, 0.3];
        let mut s = RowStore::new(grid(6), &fixed, 0, 30);
        let rows: Vec<Row> = (0..30).map(|p| row(&s, p, PoseResult::default())).collect();
        s.extend(&rows);
        // pose 23: x index 3, y index 1, roll index 1 (the first axis fastest)
        let got = s.row(23);
        assert_eq!([got.x, got.y, got.phi], [rows[23].x, rows[23].y, 0.3]);
        assert!((got.x - 0.5).abs() < 1e-15 && (got.y - 1.0).abs() < 1e-15);
        assert_eq!(got.zrp, [1.0, rows[23].zrp[1], 0.1]);
        assert!((got.zrp[1] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn a_store_of_a_million_poses_is_advised_and_reads_back() {
        // 24 MB of capacity: the huge-page advice applies (a hint; the rows are the same)
        let mut s = RowStore::new(grid(3), &[0.0, 0.0, -0.5], 0, 1_000_000);
        let rows: Vec<Row> = (0..15)
            .map(|p| {
                let r = PoseResult {
                    reachable: true,
                    n_full: p as u32,
                    ..PoseResult::default()
                };
                row(&s, p, r)
            })
            .collect();
        s.extend(&rows);
        assert_eq!(s.len(), 15);
        assert!((0..15).all(|k| s.result(k).n_full == k as u32));
    }

    #[test]
    fn rows_come_back_as_pushed_compact_then_whole() {
        let mut s = RowStore::new(grid(3), &[0.0, 0.0, -0.5], 4, 8);
        let plain = |k: usize| PoseResult {
            reachable: !k.is_multiple_of(3),
            worst_sigma_min: 0.1 * k as f64,
            min_relative_manipulability: 1.0 / (k + 1) as f64,
            n_full: k as u32,
            all_single_full: k.is_multiple_of(2),
            ..PoseResult::default()
        };
        let mut want: Vec<Row> = (0..5).map(|k| row(&s, 4 + k, plain(k))).collect();
        s.extend(&want);
        assert!(matches!(s.kept, Kept::Measures(_)));
        // a pose with a --modes field switches the store to whole results
        let mut r = plain(5);
        r.modes[0] = Some(ModeResult {
            n_full: 2,
            tolerant: true,
        });
        let more = vec![row(&s, 9, r), row(&s, 10, plain(6))];
        s.extend(&more);
        assert!(matches!(s.kept, Kept::Full(_)));
        want.extend(more);
        assert_eq!(s.len(), 7);
        for (k, w) in want.iter().enumerate() {
            let got = s.row(k);
            assert_eq!(got.r, w.r, "row {k}");
            assert_eq!(
                [got.x, got.y, got.phi],
                [w.x, w.y, w.phi],
                "coordinates of row {k}"
            );
        }
        assert_eq!(s.rows().count(), 7);
    }
}
