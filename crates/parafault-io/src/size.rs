//! The size guard of a map, shared by `parafault map` (`--force`), Python's `Robot.map`
//! and `parafault.dask.map` (`force=True`): more than [`MAX_POSES_UNFORCED`] poses, or
//! an output estimated at more than [`MAX_BYTES_UNFORCED`] bytes, is refused unless
//! forced, before anything is allocated or written. Checked arithmetic throughout: a
//! product that overflows counts as too large.

/// Without forcing, maps of more poses than this are refused (a 10,000 x 10,000 grid).
pub const MAX_POSES_UNFORCED: usize = 100_000_000;
/// Without forcing, maps whose estimated output passes this many bytes are refused.
pub const MAX_BYTES_UNFORCED: u64 = 8_000_000_000;
/// Estimated bytes per pose of map.csv + map.parquet + the heatmaps' share (measured: 108
/// + 57 bytes on paper-3prpr with `--limits`, rounded up).
pub const BYTES_PER_POSE: u64 = 200;
/// Estimated bytes per row of sets.csv (measured: 42 planar, ~50 spatial, rounded up).
pub const BYTES_PER_SET_ROW: u64 = 64;

/// Why a map is too large to run without forcing.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TooLarge {
    /// More than [`MAX_POSES_UNFORCED`] poses.
    Poses(usize),
    /// An output estimated at `bytes` (`None`: past `u64`), most of it `sets.csv` when
    /// `per_set`.
    Bytes {
        /// The estimate (bytes).
        bytes: Option<u64>,
        /// Whether the per-set rows are written.
        per_set: bool,
    },
}

impl TooLarge {
    /// The one-line message, naming the grid argument `what` (`--grid`, `grid`) and the
    /// way to force it (`--force`, `force=True`).
    pub fn message(&self, what: &str, force: &str) -> String {
        match self {
            TooLarge::Poses(poses) => {
                format!("{what}: {poses} poses is more than {MAX_POSES_UNFORCED} without {force}")
            }
            TooLarge::Bytes { bytes, per_set } => format!(
                "{what}: the output would take about {} GB{}, more than {} GB without {force}",
                bytes.map_or("> 10^10".to_string(), |b| format!("{:.1}", b as f64 / 1e9)),
                if *per_set {
                    " (most of it sets.csv of --per-set)"
                } else {
                    ""
                },
                MAX_BYTES_UNFORCED / 1_000_000_000
            ),
        }
    }
}

/// Checks a map of `poses` poses with `sets_per_pose` failure sets each, with
/// (`per_set`) or without the per-set rows, against the limits.
///
/// # Errors
///
/// [`TooLarge`] past [`MAX_POSES_UNFORCED`] poses or [`MAX_BYTES_UNFORCED`] bytes.
pub fn check_size(poses: usize, sets_per_pose: usize, per_set: bool) -> Result<(), TooLarge> {
    if poses > MAX_POSES_UNFORCED {
        return Err(TooLarge::Poses(poses));
    }
    let per_pose = if per_set {
        (sets_per_pose as u64)
            .checked_mul(BYTES_PER_SET_ROW)
            .and_then(|b| b.checked_add(BYTES_PER_POSE))
    } else {
        Some(BYTES_PER_POSE)
    };
    let bytes = per_pose.and_then(|b| b.checked_mul(poses as u64));
    match bytes {
        Some(b) if b <= MAX_BYTES_UNFORCED => Ok(()),
        _ => Err(TooLarge::Bytes { bytes, per_set }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limits_are_inclusive_and_overflow_is_too_large() {
        // 200 bytes a pose: the 8 GB bind first, at 4 x 10^7 poses
        assert!(check_size(40_000_000, 1, false).is_ok());
        assert!(matches!(
            check_size(40_000_001, 1, false),
            Err(TooLarge::Bytes { per_set: false, .. })
        ));
        assert!(matches!(
            check_size(MAX_POSES_UNFORCED, 1, false),
            Err(TooLarge::Bytes { .. })
        ));
        assert_eq!(
            check_size(MAX_POSES_UNFORCED + 1, 1, false),
            Err(TooLarge::Poses(MAX_POSES_UNFORCED + 1))
        );
        // 10^6 poses x 168 sets x 64 bytes = 11.0 GB of files, most of it sets.csv
        let e = check_size(1_000_000, 168, true).unwrap_err();
        assert!(e.message("grid", "force=True").contains("about 11.0 GB"));
        assert!(check_size(1_000_000, 168, false).is_ok());
        assert_eq!(
            check_size(1000, usize::MAX, true),
            Err(TooLarge::Bytes {
                bytes: None,
                per_set: true
            })
        );
    }
}
