//! `--format dataset`: parts written per shard merge, in any order, into the statistics of
//! a single run (to the last bit of the histogram means); a part written again has the
//! same bytes; the statistics encode exactly.

mod common;
use common::Stats;
use parafault::map::accum::MapStats;
use parafault::map::{GridSpec, MapOptions, Shard, Sweep};
use parafault::nalgebra::SVector;
use parafault::robot::Robot;
use parafault_io::dataset::{merge_parts, merged_summary, part_name, read_parts, write_part};
use parafault_io::map::RASTER_CELLS;

#[test]
fn parts_merge_in_any_order_into_a_single_run() {
    let robot = Robot::load("redundant-6pups").unwrap();
    let m = robot.as_spatial().unwrap();
    let spec = GridSpec::parse("x=-0.1:0.1:3,z=0.9:1.1:3,roll=-5:5:2,yaw=-10:10:2", 6).unwrap();
    let grid = spec.grid(6).unwrap();
    let twist = SVector::<f64, 6>::from_column_slice(&[0.1, 0.0, 0.05, 0.0, 0.0, 0.2]);
    let mut fixed = SVector::<f64, 6>::zeros();
    for &(k, v) in &spec.fixed {
        fixed[k] = v;
    }
    let sweep = Sweep::new(m, grid.clone(), MapOptions::new(twist, fixed)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let count = 4;
    for i in 1..=count {
        write_part(dir.path(), m, &sweep, Shard::new(i, count).unwrap(), 1).unwrap();
    }
    let p2 = dir.path().join(part_name(2, count));
    let before = std::fs::read(&p2).unwrap();
    write_part(dir.path(), m, &sweep, Shard::new(2, count).unwrap(), 2).unwrap();
    assert_eq!(std::fs::read(&p2).unwrap(), before, "a part written again");

    // the single run's statistics
    let plane = grid.plane(fixed.as_slice());
    let mut single = Stats(
        MapStats::with_axes(&grid, &plane, sweep.sets_per_pose(), RASTER_CELLS),
        grid.clone(),
    );
    parafault_io::map::run(&sweep, 0..grid.len(), 1, &mut single, &mut |_| Ok(())).unwrap();

    let parts = read_parts(dir.path()).unwrap();
    assert_eq!(parts.len(), count);
    let (_, merged, _, _) = merge_parts(parts.clone()).unwrap();
    assert_eq!(merged.poses, single.0.poses);
    assert_eq!(merged.reachable, single.0.reachable);
    assert_eq!(merged.single_fault_tolerant, single.0.single_fault_tolerant);
    assert_eq!(merged.n_full.counts, single.0.n_full.counts);
    assert_eq!(merged.sigma_min.counts, single.0.sigma_min.counts);
    assert_eq!(merged.marginals, single.0.marginals);
    assert_eq!(merged.sigma_raster, single.0.sigma_raster);
    // the exact sums too: the merged statistics are the single run's, word for word
    assert_eq!(merged.encode(), single.0.encode());
    assert_eq!(MapStats::decode(&merged.encode()).as_ref(), Some(&merged));
    let want = merged_summary(parts.clone()).unwrap();
    // every order of the parts (all 24): the same summary, to the byte; and the
    // statistics merged in that order without sorting (MapStats::merge alone) the same
    // words
    let mut perms: Vec<Vec<usize>> = vec![vec![]];
    for _ in 0..count {
        perms = perms
            .into_iter()
            .flat_map(|p| {
                (0..count)
                    .filter(|k| !p.contains(k))
                    .map(|k| {
                        let mut q = p.clone();
                        q.push(k);
                        q
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
    }
    assert_eq!(perms.len(), 24);
    let decoded: Vec<MapStats> = parts
        .iter()
        .map(|p| MapStats::decode(&p.stats).unwrap())
        .collect();
    for o in &perms {
        let shuffled: Vec<_> = o.iter().map(|&k| parts[k].clone()).collect();
        assert_eq!(merged_summary(shuffled).unwrap(), want, "{o:?}");
        let mut m = decoded[o[0]].clone();
        for &k in &o[1..] {
            m.merge(&decoded[k]);
        }
        assert_eq!(m.encode(), single.0.encode(), "{o:?}");
    }
    // a missing or doubled part is refused
    assert!(merge_parts(parts[..3].to_vec()).is_err());
    let mut doubled = parts.clone();
    doubled[1] = parts[0].clone();
    assert!(merge_parts(doubled).is_err());
}
