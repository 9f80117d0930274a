"""Fault-tolerance maps past one machine, on Dask (``dask.distributed``).

``map(robot, grid, client, parts=N, out=DIR)`` splits the pose grid into ``N``
contiguous parts (the shards ``I/N`` of ``parafault map --shard``), runs one task per
part on the cluster of ``client`` and returns the merged summary. Each task computes its
part with the Rust engine (``Robot.map(..., shard=(i, N))``, the GIL released) and
writes it atomically into ``out`` (``part-IIIII-of-NNNNN.parquet`` and
``_stats/part-IIIII-of-NNNNN.json``: a temporary file renamed into place), so ``out``
must be storage every worker and the driver see (a shared file system). A task lost with
its worker is run again and rewrites its part with the same bytes. The driver then
merges the statistics of the parts (in any order, the same result) into
``summary.json``: the directory is that of ``parafault map --format dataset --parts N``,
row for row.

From a shell, against a running scheduler (``dask scheduler`` / ``dask worker``)::

    python -m parafault.dask map redundant-6pups \\
        --grid x=-0.1:0.1:11,y=-0.1:0.1:11,z=0.9:1.1:5 --parts 16 --out /shared/map \\
        --scheduler tcp://host:8786
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

import parafault

Grid = Union[str, Mapping[str, Union[float, Tuple[float, float, int]]]]


def _grid_text(grid: Grid) -> str:
    """The text of ``--grid`` for a text or dict grid (shortest round-trip floats, as
    ``Robot.map`` converts a dict)."""
    if isinstance(grid, str):
        return grid
    items = []
    for k, v in grid.items():
        if isinstance(v, (tuple, list)):
            lo, hi, n = v
            items.append(f"{k}={float(lo)!r}:{float(hi)!r}:{int(n)}")
        else:
            items.append(f"{k}={float(v)!r}")
    return ",".join(items)


def _part(
    model: str,
    grid: str,
    index: int,
    parts: int,
    out: str,
    twist: Optional[Sequence[float]],
    failures: int,
    modes: Optional[Sequence[str]],
    threads: int,
    hook: Optional[Callable[[int], None]],
    force: bool = False,
    wrench: Optional[Sequence[float]] = None,
    wrench_fail: Optional[Mapping[str, str]] = None,
    wrench_box: Optional[Sequence[float]] = None,
) -> int:
    """One task: part ``index`` of ``parts``, computed and written into ``out``."""
    if hook is not None:
        hook(index)
    robot = parafault.load(model)
    result = robot.map(
        grid=grid,
        twist=twist,
        failures=failures,
        modes=modes,
        shard=(index, parts),
        threads=threads,
        force=force,
        wrench=wrench,
        wrench_fail=wrench_fail,
        wrench_box=wrench_box,
    )
    result.write_part(out)
    return index


def map(
    robot: Union["parafault.Robot", str],
    grid: Grid,
    client: Any,
    parts: int,
    out: Union[str, "os.PathLike[str]"],
    twist: Optional[Sequence[float]] = None,
    failures: int = 2,
    modes: Optional[Sequence[str]] = None,
    threads: int = 1,
    retries: int = 3,
    force: bool = False,
    _hook: Optional[Callable[[int], None]] = None,
    wrench: Optional[Sequence[float]] = None,
    wrench_fail: Optional[Mapping[str, str]] = None,
    wrench_box: Optional[Sequence[float]] = None,
) -> Dict[str, Any]:
    """The map of ``robot`` (a :class:`parafault.Robot` of a built-in model, or a model
    name or file path every worker can open) over ``grid`` (the text of ``--grid`` or a
    dict ``{"x": (min, max, n), "z": value}``, m and degrees) in ``parts`` tasks on the
    cluster of the ``dask.distributed`` ``client``, into the dataset directory ``out``
    (shared storage). ``twist``, ``failures``, ``modes``, ``wrench``, ``wrench_fail``,
    ``wrench_box`` (the wrench-feasible workspace, ``--wrench`` / ``--wrench-fail`` / ``--wrench-box``): as
    :meth:`Robot.map`;
    ``threads``: Rust threads per task (1: one task per worker thread); ``retries``: how
    often a failed task is run again; ``force``: run a grid past the limits of
    ``parafault map`` without ``--force`` (more than 10^8 poses or 8 GB of files, about
    4 x 10^7 poses), which is refused otherwise, naming ``force=True``, before any
    directory or task is made.
    Returns the merged summary (also written to ``out/summary.json``)."""
    model = robot if isinstance(robot, str) else robot.name
    if not isinstance(parts, int) or parts < 1:
        raise parafault.InputError(f"parts: must be a whole number >= 1, got {parts!r}")
    text = _grid_text(grid)
    # checks every argument on the driver before any task runs: a part of no pose (the
    # first of 2^62 shards) validates the grid, twist and modes and computes nothing
    probe = parafault.load(model).map(
        grid=text,
        twist=twist,
        failures=failures,
        modes=modes,
        shard=(1, 1 << 62),
        threads=1,
        wrench=wrench,
        wrench_fail=wrench_fail,
        wrench_box=wrench_box,
    )
    g = probe.summary["grid"]
    axes = g.get("axes") or [g["x"], g["y"]]
    poses = 1
    for a in axes:
        poses *= a["n"]
    # the limits of `parafault map --format dataset` without --force, on the whole grid
    parafault._parafault._check_map_size(poses, probe.summary["sets_per_pose"], False, force)
    if parts > poses:
        raise parafault.InputError(f"parts: {parts} is more than the {poses} poses")
    out = os.fspath(out)
    os.makedirs(out, exist_ok=True)
    futures = client.map(
        _part,
        [model] * parts,
        [text] * parts,
        range(1, parts + 1),
        [parts] * parts,
        [out] * parts,
        [twist] * parts,
        [failures] * parts,
        [modes] * parts,
        [threads] * parts,
        [_hook] * parts,
        [force] * parts,
        [wrench] * parts,
        [dict(wrench_fail) if wrench_fail else None] * parts,
        [wrench_box] * parts,
        key=[f"parafault-part-{i}-of-{parts}" for i in range(1, parts + 1)],
        retries=retries,
        pure=False,
    )
    client.gather(futures)
    return parafault.finish_dataset(out)


def _main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m parafault.dask",
        description="parafault map on a Dask cluster: a --format dataset directory.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    m = sub.add_parser("map", help="the map of a model over an N-D grid, in parts")
    m.add_argument("model", help="built-in model name or model file (seen by every worker)")
    m.add_argument("--grid", required=True, help="NAME=MIN:MAX:N or NAME=VALUE, comma-separated (m, degrees)")
    m.add_argument("--parts", type=int, required=True, help="number of tasks (parts)")
    m.add_argument("--out", required=True, help="dataset directory on storage every worker sees")
    m.add_argument("--twist", help="required twist, comma-separated (m/s, rad/s)")
    m.add_argument("--failures", type=int, default=2, help="largest number of jammed joints per set")
    m.add_argument("--modes", help="platform-level modes, comma-separated among jam, free, broken")
    m.add_argument("--threads", type=int, default=1, help="Rust threads per task")
    m.add_argument("--force", action="store_true", help="run a grid past the size limits (10^8 poses, 8 GB of files)")
    m.add_argument("--wrench", help="wrench-feasible workspace: W, comma-separated (N, N m)")
    m.add_argument("--wrench-fail", action="append", default=[],
                   help="LEG.JOINT=MODE in force for the wrench columns (repeatable)")
    m.add_argument("--wrench-box", help="half-widths of a disturbance box around W, comma-separated (N, N m)")
    g = m.add_mutually_exclusive_group(required=True)
    g.add_argument("--scheduler", help="address of a running scheduler, e.g. tcp://host:8786")
    g.add_argument("--workers", type=int, help="start a local cluster of this many worker processes")
    a = p.parse_args(argv)
    from dask.distributed import Client, LocalCluster

    try:
        twist = [float(v) for v in a.twist.split(",")] if a.twist else None
    except ValueError:
        print(f"error: --twist: not numbers: '{a.twist}'", file=sys.stderr)
        return 2
    modes = a.modes.split(",") if a.modes else None
    try:
        wrench = [float(v) for v in a.wrench.split(",")] if a.wrench else None
    except ValueError:
        print(f"error: --wrench: not numbers: '{a.wrench}'", file=sys.stderr)
        return 2
    try:
        wrench_box = [float(v) for v in a.wrench_box.split(",")] if a.wrench_box else None
    except ValueError:
        print(f"error: --wrench-box: not numbers: '{a.wrench_box}'", file=sys.stderr)
        return 2
    wrench_fail = {}
    for f in a.wrench_fail:
        key, sep, mode = f.partition("=")
        if not sep:
            print(f"error: --wrench-fail: expected LEG.JOINT=MODE, got '{f}'", file=sys.stderr)
            return 2
        wrench_fail[key] = mode
    cluster = None
    try:
        if a.scheduler:
            client = Client(a.scheduler)
        else:
            cluster = LocalCluster(n_workers=a.workers, processes=True, threads_per_worker=1)
            client = Client(cluster)
        with client:
            s = map(a.model, a.grid, client, a.parts, a.out, twist=twist,
                    failures=a.failures, modes=modes, threads=a.threads, force=a.force,
                    wrench=wrench, wrench_fail=wrench_fail or None, wrench_box=wrench_box)
    except (parafault.InputError, parafault.ModelError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    finally:
        if cluster is not None:
            cluster.close()
    print(
        f"{s['poses']} poses ({s['reachable']} reachable, {s['single_fault_tolerant']} "
        f"fault tolerant to any single failure) in {a.parts} parts -> {a.out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(_main())
