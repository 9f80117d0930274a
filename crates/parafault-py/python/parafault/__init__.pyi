"""parafault: fault tolerance of parallel manipulators after joint failure.

Conventions (those of the Rust library and of the CLI's JSON):

- Poses are task coordinates: planar ``[px, py, phi]``, spatial
  ``[x, y, z, roll, pitch, yaw]``; m and rad (``degrees=True``: the angles in degrees,
  converted exactly as the CLI's ``--pose`` does).
- Twists ``V`` are taken at the platform point P and written in the base frame, linear
  part first: planar ``[vx, vy, wz]``, spatial ``[vx, vy, vz, wx, wy, wz]``; m/s, rad/s.
- Joint values in rad (revolute, in (-pi, pi]) and m (prismatic); joint velocities in
  rad/s and m/s; vectors in each leg's joint order.
- Legs and joints are numbered from 1 where a person names them: ``"1.d"`` is joint
  ``d`` of leg 1, ``"2.3"`` joint 3 of leg 2.
- Arrays are numpy ``float64``; sequences or arrays are accepted as input.
- Equation numbers are those of *Motion Recovery after Joint Failure in Parallel
  Manipulators*.

Errors: :class:`ModelError`, :class:`InputError` and :class:`KinematicsError`, all
subclasses of ``ValueError``, carrying the CLI's messages.
"""

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import os
import numpy as np
import numpy.typing as npt

__version__: str
MAX_POSES_UNFORCED: int
"""Most poses :meth:`Robot.map` and :func:`parafault.dask.map` compute without
``force=True`` (10^8, the limit of ``parafault map`` without ``--force``)."""

ArrayLike = Union[Sequence[float], npt.NDArray[np.float64]]
FloatArray = npt.NDArray[np.float64]
LegRef = Union[int, str]
FailureValue = Union[float, str]

class ModelError(ValueError):
    """A model name that is no built-in and no readable file, or a model file that does
    not validate (the message names the file, line or key)."""

class InputError(ValueError):
    """A bad argument: wrong length, NaN or infinite value, a leg or joint that does not
    exist, a bad option. The message names the argument, as the CLI's names the flag."""

class KinematicsError(ValueError):
    """A pose out of reach of a leg, or reachable only with a joint outside its range."""

def load(name_or_path: str) -> Robot:
    """Loads a built-in model by name (see :func:`models`), or else a model file (TOML)
    by path. Raises :class:`ModelError`."""

def models() -> List[Dict[str, Any]]:
    """The built-in models: ``[{"name", "dimension" (3 or 6), "kind" ("planar" or
    "spatial"), "description"}]``."""

def finish_dataset(dir: Union[str, "os.PathLike[str]"]) -> Dict[str, Any]:
    """Merge the statistics of every part of the ``--format dataset`` directory ``dir``
    (written in any order by :meth:`MapResult.write_part`, ``parafault.dask.map`` or
    ``parafault map --format dataset``), write its ``summary.json`` and return it.
    Raises :class:`InputError` when the parts are not every part of one map."""

def failure_measures(
    jacobian: Union[npt.ArrayLike, FloatArray],
    k: int,
    twist: Optional[ArrayLike] = None,
) -> List[Dict[str, Any]]:
    """The per-failure-set measures of ``inspect`` on any user Jacobian.

    ``jacobian``: ``m x n`` (1 <= m <= 6 twist components as rows, n joints as columns),
    e.g. a leg Jacobian of eq. 3 that no model file describes. ``k``: every set of 1 up
    to ``k`` locked (jammed) joints is evaluated, single joints first, then pairs in
    lexicographic order, ... ``twist``: the required ``V`` (length m).

    Returns one dict per set: ``joints`` (numbered from 1), ``rank`` of ``J_f`` (eq. 7),
    ``sigma_min`` (the m-th singular value of the healthy columns, 0 with fewer than m),
    ``relative_manipulability`` ``r = sqrt(det(J_f J_f^T) / det(J J^T))`` (0 when ``J``
    itself is singular), and with a twist ``verdict`` ("full"/"partial", from
    ``V_perp = (I - J_f J_f^#) V`` of eq. 14) and ``v_perp_norm``; None without one.
    For ``J`` of full row rank, the sum of ``r**2`` over the sets of size i is
    ``C(n - m, i)`` (Cauchy-Binet). The GIL is released during the evaluation.
    """

class Configuration:
    """Joint values of every leg at one platform pose (from
    :meth:`Robot.inverse_kinematics`). ``config[i]`` is leg i's joint vector (i from 1)."""

    @property
    def pose(self) -> FloatArray:
        """The platform pose as task coordinates (m, rad), shape (m,)."""
    @property
    def q(self) -> List[FloatArray]:
        """Joint values of each leg (rad, m), one array of shape (l_i,) per leg."""
    def __len__(self) -> int: ...
    def __getitem__(self, leg: int) -> FloatArray:
        """Joint values of leg ``leg`` (from 1)."""
    def to_dict(self) -> Dict[str, Any]:
        """``{"pose": [...], "q": [[...] per leg]}``."""

class LegRecovery:
    """Every quantity of sec. 3.1 for one failed leg (the keys of ``recover --json``).
    Twists have shape (m,), joint vectors (l,) for a leg of l joints."""

    @property
    def leg(self) -> int:
        """The leg, numbered from 1."""
    @property
    def q(self) -> FloatArray:
        """Joint values of the leg (rad, m)."""
    @property
    def jacobian(self) -> FloatArray:
        """The leg Jacobian ``J`` (eq. 3), shape (m, l): column k is joint k's unit twist
        at P in the base frame."""
    @property
    def q_dot(self) -> FloatArray:
        """Required joint velocities ``q_dot = J^# V + (I - J^# J) lambda`` (eq. 24)."""
    @property
    def q_dot_f(self) -> FloatArray:
        """Joint velocities after the failure, failed entries at their actual velocity
        (eq. 4, 27)."""
    @property
    def v_f(self) -> FloatArray:
        """Platform twist after the failure ``V_f = J q_dot_f`` (eq. 4, 28)."""
    @property
    def dv_f(self) -> FloatArray:
        """Lost twist ``dV_f = V - V_f`` (eq. 5)."""
    @property
    def v_perp(self) -> FloatArray:
        """``V_perp = (I - J_f J_f^#) V`` (eq. 14): zero when a jam is fully recoverable."""
    @property
    def verdict(self) -> str:
        """``"full"`` or ``"partial"``, from ``dV_r`` (eq. 8, 11)."""
    @property
    def recoverable(self) -> List[bool]:
        """Per twist component: whether it is fully recovered (``dV_r[k]`` zero)."""
    @property
    def dq_corr(self) -> FloatArray:
        """Correctional velocities of the healthy joints ``J_f^# J (q_dot - q_dot_f)``
        (eq. 9, 13, 29); zero at the failed joints."""
    @property
    def q_dot_r(self) -> FloatArray:
        """Recovered joint velocities ``q_dot_f + dq_corr`` (eq. 30)."""
    @property
    def v_r(self) -> FloatArray:
        """Recovered twist ``V_r = J q_dot_r`` (eq. 6, 31)."""
    @property
    def dv_r(self) -> FloatArray:
        """Remaining error ``dV_r = V - V_r`` (eq. 8, 11)."""
    @property
    def dv_f_held(self) -> FloatArray:
        """Eq. 16 (and 32) as printed, ``J_f J_f^# J (q_dot - q_dot_f)``: the part of the
        lost twist the healthy joints give back."""
    @property
    def rank_f(self) -> int:
        """Rank of the reduced Jacobian ``J_f`` (eq. 7)."""
    @property
    def joint_parameter_singularity(self) -> Optional[Dict[str, Any]]:
        """Spatial legs with U/S joints: ``{"groups": [{"joints", "measure",
        "singular"}], "leg_sigma_min"}``; None for other legs."""
    @property
    def limited(self) -> Optional[Dict[str, Any]]:
        """With ``limits``: ``{"paper": {...}, "optimal": {...}, "differ"}``, the
        recoveries within the joint velocity limits (sec. 3.1.3), each with ``q_dot``,
        ``dq_corr``, ``v``, ``dv`` (m/s, rad/s), ``saturated`` (joints from 1),
        ``scale``, ``method``, ``verdict``; None without limits."""
    def to_dict(self) -> Dict[str, Any]:
        """The leg's object of ``parafault recover --json`` (lists, not arrays)."""

class Recovery:
    """The result of :meth:`Robot.recover`: one :class:`LegRecovery` per failed leg and
    the platform verdict. With one failed leg, its attributes (``q_dot``, ``v_f``,
    ``dv_f``, ``v_perp``, ``dq_corr``, ``q_dot_r``, ``v_r``, ``dv_r``, ...) are also
    attributes of the Recovery."""

    @property
    def verdict(self) -> str:
        """``"full"`` when every failed leg recovers the twist, else ``"partial"``."""
    @property
    def legs(self) -> List[LegRecovery]:
        """The failed legs, in order of first mention in ``fail``."""
    @property
    def platform(self) -> Dict[str, Any]:
        """The platform-level analysis after every failure (sec. 2, note 4), the
        ``platform`` object of ``parafault recover --json``: ``verdict`` (``"full"``,
        ``"partial"``, ``"uncontrolled"``, ``"inconsistent"``), ``controlled``,
        ``controlled_before_failure``, ``constraint_rank``, ``constraint_rows``,
        ``uncontrolled_directions`` (orthonormal twists), ``consistent``,
        ``binding_residual``, ``v`` (the achievable twist V* closest to V), ``dv``,
        ``recoverable``, ``legs`` (``[{"leg", "q_dot"}]`` for V*), ``lost_legs``,
        ``redundancy``."""
    # forwarded to the single failed leg
    leg: int
    q: FloatArray
    jacobian: FloatArray
    q_dot: FloatArray
    q_dot_f: FloatArray
    v_f: FloatArray
    dv_f: FloatArray
    v_perp: FloatArray
    recoverable: List[bool]
    dq_corr: FloatArray
    q_dot_r: FloatArray
    v_r: FloatArray
    dv_r: FloatArray
    dv_f_held: FloatArray
    rank_f: int
    joint_parameter_singularity: Optional[Dict[str, Any]]
    limited: Optional[Dict[str, Any]]
    def to_dict(self) -> Dict[str, Any]:
        """The object of ``parafault recover --json``: the leg's object with one failed
        leg, ``{"verdict", "legs": [...]}`` with several."""
    def __str__(self) -> str:
        """The table ``parafault recover`` prints for the same inputs (its standard
        output without the last newline, so ``print(r)`` writes exactly the CLI's
        stdout): per failed leg the joint velocities, the leg Jacobian and the twists
        of sec. 3.1 laid out like the paper's Table 1 (three decimals, angles in
        degrees), the sec. 3.1.3 comparison with ``limits``, then the platform
        section. Rendered on each call by ``parafault_io::report::recover``."""
    def __repr__(self) -> str:
        """One line, ``Recovery(verdict='full', legs=[LegRecovery(...)])``: what a
        notebook shows for a cell ending in a Recovery; ``print(r)`` shows the table."""

class Inspection:
    """The result of :meth:`Robot.inspect`: the object of ``parafault inspect --json``,
    its keys also attributes."""

    legs: List[Dict[str, Any]]
    """Per leg: ``leg``, ``q``, ``jacobian`` (rows), ``singular_values``, ``rank``,
    ``condition`` (None when singular), ``singular``, ``v_perp`` (None without twist),
    ``failures`` (as :func:`failure_measures`), and for U/S legs
    ``joint_parameter_singularity``."""
    manipulator: Dict[str, Any]
    """Note 4: ``constraints`` (stacked N_i^T, rows), ``singular_values``, ``rank``,
    ``controlled``, ``jacobian`` of eq. 1 or None, ``allows_twist`` or None."""
    worst_single_failure_sigma_min: Optional[float]
    """Worst ``sigma_min`` over every single failure (Maciejewski and Roberts)."""
    min_single_failure_relative_manipulability: Optional[float]
    """Smallest relative manipulability over every single failure."""
    def to_dict(self) -> Dict[str, Any]:
        """A deep copy of the object of ``parafault inspect --json``."""
    def __str__(self) -> str:
        """The table ``parafault inspect`` prints for the same inputs (its standard
        output without the last newline, so ``print(i)`` writes exactly the CLI's
        stdout): per leg rank, condition, singular values, V_perp and the measures of
        every failure set, the stacked constraints and the eq. 1 Jacobian, the
        platform-level survey and, with ``wrench``, the statics survey."""
    def __repr__(self) -> str:
        """One line, ``Inspection(legs=3, worst_single_failure_sigma_min=...)``: what a
        notebook shows; ``print(i)`` shows the table."""

class MapResult:
    """The result of :meth:`Robot.map`: one row per pose of the grid (x fastest: row =
    iy * nx + ix), the columns of ``parafault map``'s map.parquet."""

    def __len__(self) -> int:
        """Number of rows (poses of the shard)."""
    @property
    def table(self) -> Any:
        """The rows as a ``pyarrow.Table`` with the columns and types of map.parquet:
        ``x``, ``y`` (m), ``phi`` (rad), ``reachable``, ``worst_sigma_min`` (smallest
        sigma_min over the single failures of every leg), ``min_relative_manipulability``,
        ``n_full`` (int32: failure sets fully recovered), ``single_fault_tolerant``; with
        ``limits=True`` also ``n_full_limited``, ``min_scale``,
        ``single_fault_tolerant_limited``. Measures are null at unreachable poses.
        Needs pyarrow."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The object of summary.json: model, grid, fixed coordinates, twist, verdict
        rule, tolerances, shard, counts (``poses``, ``reachable``,
        ``single_fault_tolerant``, fractions) and ``distributions`` (histograms)."""
    def columns(self) -> Dict[str, Tuple[npt.NDArray[Any], npt.NDArray[np.bool_]]]:
        """The columns as numpy arrays, ``{name: (values, valid)}``; ``valid`` False
        where the table has a null."""
    def write(self, dir: Union[str, "os.PathLike[str]"]) -> None:
        """Write the files of ``parafault map --out DIR`` into ``dir`` (same bytes):
        map.csv, map.parquet, summary.json, for a map made with ``per_set=True``
        sets.csv (``--per-set``), and the CLI's PNG plots, byte for byte:
        ``sigma_min.png`` (log10 of the worst sigma_min of J_f over single joint
        failures) and ``recoverable.png`` (failure sets fully recovered per pose) over
        the x-y plane (m) with the base points A_i; ``recoverable_<mode>.png`` per
        ``modes`` mode; with ``wrench`` (x-y maps) ``wrench_feasible.png`` and
        ``tolerant_wrench_<mode>.png``; with more than two varying ``grid`` axes
        ``fault_tolerant_by_axis.png`` and the small multiples
        ``heatmaps_by_<axis>.png``. Whole or not at all (staged beside ``dir``, which
        it then replaces). The GIL is released."""
    def write_part(self, dir: Union[str, "os.PathLike[str]"]) -> None:
        """Write the rows as part i of n (the ``shard=(i, n)`` of the map) of the
        ``--format dataset`` directory ``dir`` (created if needed):
        ``part-IIIII-of-NNNNN.parquet`` and ``_stats/part-IIIII-of-NNNNN.json``, each
        atomically (temporary file, then rename); written again, a part has the same
        bytes. Finish the dataset with :func:`finish_dataset`."""

class Simulation:
    """The result of :meth:`Robot.simulate`: one run per controller."""

    def __str__(self) -> str:
        """The table ``parafault simulate`` prints for the same run (its standard output
        without the closing ``wrote DIR`` line and the last newline): per controller the
        position errors (m), the largest orientation error (deg), the saturated time (s),
        the largest binding residual and the verdict spans."""

    @property
    def controllers(self) -> List[str]:
        """The controllers run, in the order given."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The object of simulate's summary.json: model, path, duration, dt, gain,
        failures, units, and per controller (key = its name; with one controller its
        keys at the top level, as the CLI without ``--compare``) ``max_position_error``
        (m), ``rms_position_error``, ``max_orientation_error`` (rad),
        ``final_position_error``, ``saturated_time`` (s), ``verdicts`` (spans), ..."""
    def series(self, controller: str) -> Dict[str, Any]:
        """The time series of one controller: the columns of timeseries.csv as numpy
        arrays, shape (steps + 1,): ``t`` (s), ``desired_<c>`` and ``<c>`` for the task
        coordinates (``px, py, phi`` or ``px, py, pz, roll, pitch, yaw``; m, rad),
        ``position_error`` (m), ``orientation_error`` (rad), ``actual_<v>`` (the twist
        at P, base frame), ``q_<leg>.<joint>``, ``qdot_<leg>.<joint>``,
        ``binding_residual``, ``uncontrolled`` (int64), ``sigma_min``, ``task_scale``
        (NaN where none), ``closure_error``; ``verdict`` and ``saturated`` as lists of
        str."""
    def to_arrow(self) -> Any:
        """Every controller's rows as one ``pyarrow.Table`` with the columns of
        timeseries.csv (``controller`` first; ``task_scale`` null where the CSV is
        empty). Needs pyarrow."""
    def write(self, dir: Union[str, "os.PathLike[str]"]) -> None:
        """Write the files of ``parafault simulate --out DIR`` into ``dir`` (same bytes
        for the same run): timeseries.csv, summary.json and the CLI's plots:
        ``path.svg`` and ``path.png`` (desired and actual paths of P in the base X-Y
        plane, m, the manipulator at the failure and at the end), ``errors.png``
        (position error in mm and orientation error in deg over time, log scales) and
        ``joints.png`` (joint velocities, m/s or rad/s, against their limits). Whole or
        not at all (staged beside ``dir``, which it then replaces). The GIL is
        released."""

class Robot:
    """A validated manipulator model, planar (dimension 3) or spatial (6). Get one with
    :func:`load`."""

    @property
    def name(self) -> str:
        """Model name."""
    @property
    def description(self) -> str:
        """One-line description."""
    @property
    def dimension(self) -> int:
        """Task dimension m: 3 (planar) or 6 (spatial); the length of poses and twists."""
    @property
    def legs(self) -> List[Dict[str, Any]]:
        """The legs in model order: ``[{"name", "layout", "joints": [{"name", "kind"
        ("R"/"P"), "actuation" ("active"/"passive"), "redundant", "home", "range" ((min,
        max) in rad or m, None for an open end), "velocity_limit" ((min, max) in rad/s
        or m/s, or None)}]}]``."""
    @property
    def home_pose(self) -> Optional[FloatArray]:
        """The model's home pose as task coordinates (m, rad), or None."""
    def inverse_kinematics(
        self,
        pose: ArrayLike,
        joints: Optional[Mapping[str, float]] = None,
        *,
        degrees: bool = False,
    ) -> Configuration:
        """Joint values of every leg at ``pose``. ``joints={"1.d": 0.2}`` holds
        redundant joints (the 3-PRPR's rails) at values other than their home values
        (rad or m), as the CLI's ``--joint``. Raises :class:`KinematicsError` for a pose
        out of reach."""
    def leg_jacobian(
        self,
        pose: ArrayLike,
        leg: LegRef,
        joints: Optional[Mapping[str, float]] = None,
        *,
        degrees: bool = False,
    ) -> FloatArray:
        """The leg Jacobian ``J`` of eq. 3 of leg ``leg`` (from 1, or its name) at
        ``pose``, shape (m, l): column k is joint k's unit twist at P, base frame."""
    def statics(
        self,
        pose: ArrayLike,
        wrench: ArrayLike,
        fail: Optional[Mapping[str, str]] = None,
        *,
        effort_limits: Optional[Mapping[str, Union[float, Tuple[float, float]]]] = None,
        weights: Optional[ArrayLike] = None,
        joints: Optional[Mapping[str, float]] = None,
        degrees: bool = False,
        wrench_box: Optional[ArrayLike] = None,
    ) -> Dict[str, Any]:
        """Statics at ``pose`` (the dict of ``parafault statics --json``; with
        ``wrench_box``, half-widths >= 0 per wrench component, also ``wrench_set``: the
        verdict for the whole set ``wrench + [-B, B]``, as ``--wrench-box``): actuator
        efforts for the platform wrench ``wrench`` (at P, base frame, N and N m; a
        payload L is held by W = -L), static failures ``fail``
        (``{"LEG.JOINT": "free" | "effort:T" | "jam" | "broken"}``), effort limits
        ``effort_limits`` (``{"LEG.JOINT": MAX or (MIN, MAX)}``, N or N m; a cable's
        tension bounds) and actuator ``weights`` (one per actuator, > 0).

        The result is a ``dict`` (a subclass: ``repr``, ``==``, ``json.dumps`` as a
        dict; it pickles and copies as a plain dict) whose ``str()`` is the table
        ``parafault statics`` prints for the same inputs (its standard output without
        the last newline), so ``print(robot.statics(...))`` shows the table."""
    def recover(
        self,
        pose: ArrayLike,
        twist: ArrayLike,
        fail: Mapping[str, FailureValue],
        *,
        leg: Optional[LegRef] = None,
        weights: Optional[ArrayLike] = None,
        lambda_: Optional[ArrayLike] = None,
        limits: Union[bool, Mapping[str, Union[float, Tuple[float, float]]], None] = None,
        joints: Optional[Mapping[str, float]] = None,
        degrees: bool = False,
        weights_task: Optional[ArrayLike] = None,
    ) -> Recovery:
        """Sec. 3.1 (eq. 4-16): what the failures take from the required twist ``twist``
        at ``pose``, and how the healthy joints recover it; ``.platform`` holds the
        platform-level analysis of every failure together (sec. 2).

        ``fail``: ``{"LEG.JOINT": actual velocity (m/s or rad/s) or "jam"}``, or a mode
        ``"vel:V"``, ``"free"`` (an active joint reduced to passive) or ``"broken"`` (the
        leg is lost; free and broken joints have no leg of sec. 3.1 and appear only in
        ``.platform``). ``weights_task``: one positive weight per twist component for the
        achievable twist of ``.platform``. Joints by
        name or number from 1, e.g. ``{"1.d": 5.0, "1.beta": "jam"}``; with ``leg=1``
        the keys may be joints alone (``{"d": 5.0}``). Failures on several legs are each
        analysed; the platform verdict is the worst. ``weights``: diagonal of W in
        eq. 12 (one per joint of the failed leg, > 0). ``lambda_``: the arbitrary vector
        of eq. 24 (default zero). ``limits``: ``True`` for the model's joint velocity
        limits, or ``{"LEG.JOINT": MAX or (MIN, MAX)}`` (m/s, rad/s) overriding them, as
        the CLI's ``--limits`` / ``--limit``: each leg then also gets ``limited``, the
        recoveries within the limits (sec. 3.1.3). ``joints``: held redundant joints, as
        in :meth:`inverse_kinematics`.

        Example (Table 1, case 1)::

            r = parafault.load("paper-3prpr").recover(
                [1, 0.5, -30], [1, 2, 0.873], {"1.d": 5.0}, degrees=True)
            r.v_f      # [5.086, 2.0, 0.873]
            r.dq_corr  # [0, 0.707, -3.305, -0.707]
            r.verdict  # "full"
        """
    def inspect(
        self,
        pose: ArrayLike,
        twist: Optional[ArrayLike] = None,
        failures: int = 2,
        *,
        modes: Union[str, Sequence[str], None] = None,
        wrench: Optional[ArrayLike] = None,
        joints: Optional[Mapping[str, float]] = None,
        degrees: bool = False,
        wrench_box: Optional[ArrayLike] = None,
    ) -> Inspection:
        """(``wrench_box`` with ``wrench``: the statics survey asks whether the whole
        set ``wrench + [-B, B]`` is held, as ``inspect --wrench-box``.)
        Sec. 3.2-3.3 at ``pose``: every leg's singular values, rank, condition number
        and (with ``twist``) ``V_perp``; the measures of every failure set of 1 up to
        ``failures`` joints of each leg; the stacked constraints of note 4 and the
        eq. 1 Jacobian (the object of ``parafault inspect --json``). ``modes``: the
        failure modes of the platform-level survey (``"jam"``, ``"free"``,
        ``"broken"``; a sequence or ``"jam,free"``; default ``("jam",)``), as
        ``inspect --modes``: each failure entry gets ``mode`` and ``platform_verdict``,
        the result ``tolerant = {mode: bool}``. ``wrench`` (N, N m at P, base frame;
        a payload L is held by W = -L) adds ``wrench_survey``, as ``inspect --wrench``:
        every actuator free and jammed and every leg broken, whether W is still held
        within the model's effort or tension bounds (``feasible``) and at what
        ``scale``, and ``tolerant`` per mode."""
    def map(
        self,
        x: Optional[Tuple[float, float, int]] = None,
        y: Optional[Tuple[float, float, int]] = None,
        phi: float = 0.0,
        twist: Optional[ArrayLike] = None,
        failures: int = 2,
        threads: Optional[int] = None,
        shard: Optional[Tuple[int, int]] = None,
        *,
        limits: bool = False,
        fix: Optional[Mapping[str, float]] = None,
        degrees: bool = False,
        grid: Union[str, Mapping[str, Union[float, Tuple[float, float, int]]], None] = None,
        modes: Union[str, Sequence[str], None] = None,
        per_set: bool = False,
        force: bool = False,
        wrench: Optional[ArrayLike] = None,
        wrench_fail: Optional[Mapping[str, str]] = None,
        wrench_box: Optional[ArrayLike] = None,
    ) -> MapResult:
        """(``wrench_box`` with ``wrench``: ``wrench_feasible`` means the whole set
        ``wrench + [-B, B]`` is held and ``wrench_scale`` is the box scale, as
        ``map --wrench-box``.) The fault-tolerance map of a workspace slice (``parafault map``): at every
        pose of the grid ``x`` x ``y`` (each ``(min, max, n)``, m, spaced as
        ``numpy.linspace``) at orientation ``phi`` (rad; spatial: the yaw, with
        ``fix={"z": m, "roll": rad, "pitch": rad}``), for every leg and every set of 1
        to ``failures`` jammed joints: rank of J_f (eq. 7), sigma_min, relative
        manipulability and the verdict for ``twist`` (full when ``V_perp`` of eq. 14 is
        zero; without a twist, when J_f keeps rank m). ``limits=True``: also within the
        joint velocity limits (needs a twist). ``threads``: Rust threads (default: all
        cores); ``shard=(i, n)``: part i of n (from 1). The GIL is released while it
        runs and Ctrl-C interrupts it (``KeyboardInterrupt``).

        ``grid``: instead of x, y, phi and fix, an N-D grid over any pose coordinates
        (planar x, y, phi; spatial x, y, z, roll, pitch, yaw), the text of
        ``parafault map --grid`` (``"x=-0.1:0.1:5,z=0.9:1.1:3,yaw=-10:10:3"``) or a dict
        ``{"x": (-0.1, 0.1, 5), "z": 1.0}``; m and degrees as on the CLI; the first axis
        runs fastest in the rows, which carry z, roll and pitch (rad) for spatial N-D
        grids. ``modes``: platform-level failure modes (``("jam", "free", "broken")``,
        as ``--modes``): columns ``n_full_<mode>``, ``tolerant_<mode>`` and the summary's
        ``fraction_tolerant_<mode>``. ``per_set=True``: also the rows of ``sets.csv``
        (``--per-set``; one per pose, leg and failure set, written by
        :meth:`MapResult.write`). A map of more than :data:`MAX_POSES_UNFORCED` poses
        (10^8, in the shard), or whose files would take more than 8 GB, raises
        :class:`InputError` naming ``force=True`` before anything is allocated, as
        ``parafault map`` refuses it without ``--force``.

        ``wrench``: the wrench-feasible workspace (``--wrench``): W the legs exert on the
        platform at P in the base frame (N, N m; a payload L is held by W = -L), columns
        ``wrench_feasible`` (W held within the model's effort and tension bounds),
        ``wrench_scale`` (largest scale of W held; null when no finite one exists) and
        with ``modes`` ``n_full_wrench_<mode>`` and ``tolerant_wrench_<mode>`` (the single
        actuator failures of ``inspect(wrench=)``); ``wrench_fail``: static failures in
        force for it, ``{"LEG.JOINT": "MODE"}`` as ``statics(fail=)`` (not with
        ``modes``)."""
    def simulate(
        self,
        path: Union[str, Tuple[Any, ...]],
        duration: Optional[float] = None,
        dt: float = 0.01,
        fail: Optional[Mapping[str, str]] = None,
        controllers: Union[str, Sequence[str], None] = None,
        *,
        fail_at: Optional[float] = None,
        gain: float = 0.0,
        joints: Optional[Mapping[str, float]] = None,
        degrees: bool = False,
        weights_task: Optional[ArrayLike] = None,
    ) -> Simulation:
        """Follows a task path over time with joint failures (``parafault simulate``),
        once per controller (default ``("none", "paper")``; also ``"optimal"``).

        ``path``: the CLI's spec string (``"line:X0,Y0,PHI0,X1,Y1,PHI1"``,
        ``"circle:CX,CY,R,PHI"``, spatial with six-number poses; angles in degrees, as
        on the command line) or a tuple ``("line", start, end)``, ``("circle", center,
        radius)``, ``("waypoints", times, poses)`` with poses as task coordinates (rad,
        or degrees with ``degrees=True``). ``duration`` (s) is needed for a line or a
        circle. ``fail``: ``{"LEG.JOINT": "MODE@T"}`` with MODE ``jam``, ``vel:V``,
        ``scale:K`` or ``free`` and T in s (or MODE alone and ``fail_at=T``). ``dt``:
        the Runge-Kutta step (s); ``gain``: closed-loop gain (1/s); ``joints``: start
        values of redundant joints; ``weights_task``: one positive weight per twist
        component for the platform-level re-plan after a failure (the controllers drive
        every leg for the achievable twist V* minimising sum W_k (V*_k - V_c,k)^2, as
        ``simulate --weights-task``; default all 1). The GIL is released while it runs."""
