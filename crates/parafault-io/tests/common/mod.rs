//! Shared by the integration tests of parafault-io.

use parafault::map::accum::MapStats;
use parafault::map::Sweep;
use parafault_io::map::{MapSink, Row};

/// A pipeline sink that only accumulates the statistics of summary.json (no files).
pub struct Stats(pub MapStats, pub parafault::map::PoseGrid);

impl<const M: usize> MapSink<M> for Stats {
    fn append(
        &mut self,
        _: &Sweep<M>,
        start: usize,
        rows: &[Row],
        _: &[u8],
    ) -> parafault_io::Result<()> {
        for (k, r) in rows.iter().enumerate() {
            self.0.add_pose(&self.1, start + k, &r.r);
        }
        Ok(())
    }
    fn wants_text(&self) -> bool {
        false
    }
}
