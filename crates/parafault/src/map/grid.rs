//! The pose grid of a workspace map: two axes `MIN:MAX:N` (N points from MIN to MAX
//! inclusive, spaced as `numpy.linspace`), x running fastest (pose index
//! `p = iy * nx + ix`), and contiguous shards `I/N` of that index range.

use super::MapError;

/// One grid axis: `n` points from `min` to `max` inclusive (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// First value (m).
    pub min: f64,
    /// Last value (m); equal to `min` when `n = 1`.
    pub max: f64,
    /// Number of points, at least 1.
    pub n: usize,
}

impl Axis {
    /// Checks the axis: finite ends and a finite span `max - min` (`-1e308:1e308` would
    /// overflow to inf and give NaN points), `min <= max`, `n >= 1`, `min = max` only when
    /// `n = 1`.
    ///
    /// # Errors
    ///
    /// [`MapError::BadAxis`] when any of these fails.
    pub fn new(min: f64, max: f64, n: usize) -> Result<Self, MapError> {
        let ok = min.is_finite()
            && max.is_finite()
            && (max - min).is_finite()
            && n >= 1
            && min <= max
            && (n == 1 || min < max);
        if !ok {
            return Err(MapError::BadAxis { min, max, n });
        }
        Ok(Axis { min, max, n })
    }

    /// The i-th value, `min + i (max - min) / (n - 1)`, the last one exactly `max` (the
    /// same arithmetic as `numpy.linspace`, so grids agree bit for bit).
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 {
            return self.min;
        }
        if i + 1 == self.n {
            return self.max;
        }
        let step = (self.max - self.min) / (self.n - 1) as f64;
        i as f64 * step + self.min
    }
}

/// The x-y grid of a map, x running fastest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// The x axis (m).
    pub x: Axis,
    /// The y axis (m).
    pub y: Axis,
}

/// Most poses a map handles: 2^40 (about 10^12), far past any grid a machine sweeps and
/// low enough that every pose index and count fits a `u64` and an `f64` exactly.
pub const MAX_POSES: u64 = 1 << 40;

impl Grid {
    /// Number of poses `nx * ny`, saturating (a grid past [`MAX_POSES`] is refused by
    /// [`Grid::checked_len`] and by `Sweep::new`).
    pub fn len(&self) -> usize {
        self.x.n.saturating_mul(self.y.n)
    }

    /// Number of poses `nx * ny`, checked against overflow and [`MAX_POSES`].
    ///
    /// # Errors
    ///
    /// [`MapError::TooManyPoses`] when the product overflows or passes the limit.
    pub fn checked_len(&self) -> Result<usize, MapError> {
        self.x
            .n
            .checked_mul(self.y.n)
            .filter(|&n| n as u64 <= MAX_POSES)
            .ok_or(MapError::TooManyPoses {
                nx: self.x.n,
                ny: self.y.n,
                max: MAX_POSES,
            })
    }

    /// Whether the grid is empty (never, for checked axes).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(ix, iy)` of pose index `p` (x fastest).
    pub fn indices(&self, p: usize) -> (usize, usize) {
        (p % self.x.n, p / self.x.n)
    }

    /// `(x, y)` of pose index `p` (m).
    pub fn point(&self, p: usize) -> (f64, f64) {
        let (ix, iy) = self.indices(p);
        (self.x.value(ix), self.y.value(iy))
    }
}

/// Part `index` (from 1) of `count` contiguous parts of the pose index range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which part, from 1.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

impl Shard {
    /// Checks `1 <= index <= count`.
    ///
    /// # Errors
    ///
    /// [`MapError`] for an empty, reversed, non-finite or oversized range or shard.
    pub fn new(index: usize, count: usize) -> Result<Self, MapError> {
        if index == 0 || index > count {
            return Err(MapError::BadShard { index, count });
        }
        Ok(Shard { index, count })
    }

    /// The whole grid as one part.
    pub fn whole() -> Self {
        Shard { index: 1, count: 1 }
    }

    /// The pose indices `start..end` of this part of `poses` poses: `floor(poses (I-1) / N)`
    /// to `floor(poses I / N)`, so the parts are contiguous, disjoint and cover every pose.
    pub fn range(&self, poses: usize) -> std::ops::Range<usize> {
        let at = |k: usize| ((poses as u128 * k as u128) / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_ends_are_exact() {
        let a = Axis::new(-1.5, 1.5, 100).unwrap();
        assert_eq!(a.value(0), -1.5);
        assert_eq!(a.value(99), 1.5);
        assert_eq!(a.value(1), -1.4696969696969697);
        assert_eq!(Axis::new(2.0, 2.0, 1).unwrap().value(0), 2.0);
        assert!(Axis::new(1.0, 0.0, 3).is_err());
        assert!(Axis::new(0.0, 0.0, 3).is_err());
        assert!(Axis::new(0.0, 1.0, 0).is_err());
    }

    #[test]
    fn an_axis_whose_span_overflows_is_refused() {
        // Regression: -1e308:1e308 made the step inf, the points NaN and the heatmap's
        // tick computation loop forever.
        assert!(Axis::new(-1e308, 1e308, 2).is_err());
        assert!(Axis::new(-f64::MAX, f64::MAX, 3).is_err());
        assert!(Axis::new(-1e307, 1e307, 3).is_ok());
    }

    #[test]
    fn shards_cover_the_range_once() {
        for poses in [0usize, 1, 7, 100, 1001] {
            for count in 1..6 {
                let mut next = 0;
                for index in 1..=count {
                    let r = Shard::new(index, count).unwrap().range(poses);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, poses);
            }
        }
        assert!(Shard::new(0, 2).is_err());
        assert!(Shard::new(3, 2).is_err());
    }
}
