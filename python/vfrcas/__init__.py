"""vfrcas from Python: the collision avoidance system's decision-making system (DMS), a batch
of DMSs over numpy arrays, the shipped scenarios flown closed loop (the paper's manoeuvres and
its Section 7 planner), and the Monte Carlo evaluation.

Frames and units are those of ``vfrcas advise`` (interface.md): positions in metres in a local
frame with x north, y east and z up; velocities in m/s in the same frame; headings in radians
from north, positive to the right (clockwise seen from above); times in seconds.

>>> import vfrcas
>>> dms = vfrcas.Dms()
>>> out = dms.step(12.0, {"pos_m": [0, 0, 1000], "vel_m_s": [50, 0, 0]},
...                [{"id": "N123", "pos_m": [3000, 0, 1000], "vel_m_s": [-50, 0, 0]}])
>>> out["advisory"]["ra"], out["advisory"]["alert_level"]
('right_right', 'resolution')
"""

from __future__ import annotations

import csv
import io
import json
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _vfrcas

__all__ = [
    "Dms",
    "Batch",
    "BatchOutput",
    "eval",
    "merge_reports",
    "report_table",
    "Planner",
    "judge",
    "scenarios",
    "simulate",
    "Simulation",
    "default_config",
    "CATEGORIES",
    "CODES",
    "CONTRACT_VERSION",
]

#: Version of the ``advise`` contract that :meth:`Dms.step` speaks.
CONTRACT_VERSION: str = _vfrcas.CONTRACT_VERSION

#: Intruder categories, in the order of the batch's ``categories`` codes.
CATEGORIES: Tuple[str, ...] = ("powered", "glider", "balloon", "airship", "towing")

#: The names behind the batch's output codes: ``CODES["ra"][k]`` is the advisory of code k,
#: and so on for ``alert_level``, ``rule``, ``encounter`` and ``phase``.
CODES: Dict[str, Tuple[str, ...]] = {k: tuple(v) for k, v in _vfrcas.codes()}

Config = Union[None, str, Mapping[str, Any]]


def _config(config: Config) -> Tuple[Optional[str], str]:
    """A configuration as (text, format): TOML text as it is, a mapping as JSON."""
    if config is None:
        return None, "toml"
    if isinstance(config, str):
        return config, "toml"
    if isinstance(config, Mapping):
        return json.dumps(config, allow_nan=False), "json"
    raise TypeError(
        f"config: expected None, TOML text or a dict, got {type(config).__name__}"
    )


def default_config() -> str:
    """The default DMS configuration as TOML text (``vfrcas show config``)."""
    return _vfrcas.default_config_toml()


def _jsonable(x: Any) -> Any:
    """numpy scalars and arrays in an input as plain Python numbers and lists."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Mapping):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x


class Dms:
    """One ownship's decision-making system: the same code as ``vfrcas advise``.

    ``config`` is ``None`` (the defaults), TOML text, or a dict with the keys of
    ``vfrcas show config`` (for example ``{"ownship": {"response_delay_s": 5}}``). A bad
    configuration raises ``ValueError`` naming the key.

    State is kept between :meth:`step` calls: the encounter memory, the manoeuvre in progress,
    the dead reckoning of intruders that drop out. A bad input raises ``ValueError`` with the
    CLI's message and changes no state.
    """

    def __init__(self, config: Config = None) -> None:
        text, fmt = _config(config)
        self._session = _vfrcas.Session(text, fmt)

    def step(
        self,
        t_s: float,
        ownship: Mapping[str, Any],
        intruders: Iterable[Mapping[str, Any]] = (),
    ) -> Dict[str, Any]:
        """One decision cycle.

        ``t_s``: cycle time, s (non-decreasing from call to call).
        ``ownship``: ``{"pos_m": [x north, y east, z up], "vel_m_s": [vx, vy, vz]}``, and
        optionally ``airspeed_m_s``, ``heading_rad``, ``formation_with``.
        ``intruders``: ``{"id": str, "pos_m": [...], "vel_m_s": [...]}`` each, and optionally
        ``category`` (one of :data:`CATEGORIES`).

        Returns the ``advise`` output line as Python objects: ``intruders`` (in priority order,
        with flags, encounter, range, closure rate, time to collision), ``advisory`` (``ra``,
        ``rule``, ``encounter``, ``alert_level``, the served ``intruder``) and ``manoeuvre``
        (``commanded_heading_rad``, ``commanded_heading_rate_rad_s`` for a rate follower,
        ``plan_heading_rate_rad_s``, ``cross_track_m``, ``commanded_vertical_speed_m_s`` of a
        vertical escape or ``None``; ``None`` when none is flown). ``advisory["vertical"]`` is
        ``"climb"``, ``"descend"`` or ``None``, and ``advisory["vertical_reason"]`` why
        (``"no_turn_keeps"``, ``"late_turn"``, ``"cannot_turn"`` or ``None``).
        """
        line = {
            "t_s": _jsonable(t_s),
            "ownship": _jsonable(ownship),
            "intruders": _jsonable(list(intruders)),
        }
        try:
            text = json.dumps(line, allow_nan=False)
        except ValueError as e:
            raise ValueError(f"input: {e}") from None
        reply = json.loads(self._session.answer(text))
        if "error" in reply:
            raise ValueError(reply["error"])
        return reply

    def answer(self, line: str) -> Optional[Dict[str, Any]]:
        """Answers one ``advise`` JSON line as ``vfrcas advise`` would, an error object
        included (no exception); ``None`` for a blank line."""
        reply = self._session.answer(line)
        return None if reply is None else json.loads(reply)

    @property
    def config(self) -> str:
        """The configuration in force, as TOML text."""
        return self._session.config_toml()


class BatchOutput:
    """The output of one :meth:`Batch.step`: numpy arrays of length ``n``.

    Codes index :data:`CODES`; ``intruder`` is the served intruder's slot (-1: none); the
    command columns are NaN where no manoeuvre is flown, and every column is NaN for an element
    that did not step (its message is in ``errors``).
    """

    __slots__ = (
        "ra",
        "alert_level",
        "rule",
        "encounter",
        "intruder",
        "phase",
        "commanded_heading_rad",
        "commanded_heading_rate_rad_s",
        "plan_heading_rate_rad_s",
        "cross_track_m",
        "commanded_vertical_speed_m_s",
        "errors",
    )

    def __init__(self, rows: np.ndarray, errors: List[str]) -> None:
        def codes(k: int) -> np.ndarray:
            c = rows[:, k]
            return np.where(np.isnan(c), -1, c).astype(np.int16)

        self.ra = codes(0)
        self.alert_level = codes(1)
        self.rule = codes(2)
        self.encounter = codes(3)
        self.intruder = codes(4)
        self.phase = codes(5)
        self.commanded_heading_rad = rows[:, 6].copy()
        self.commanded_heading_rate_rad_s = rows[:, 7].copy()
        self.plan_heading_rate_rad_s = rows[:, 8].copy()
        self.cross_track_m = rows[:, 9].copy()
        #: a vertical escape's climb (+) or descent (-), m/s; NaN without one
        self.commanded_vertical_speed_m_s = rows[:, 10].copy()
        self.errors = errors

    def names(self, column: str) -> List[Optional[str]]:
        """The names of a code column (``"ra"``, ``"alert_level"``, ``"rule"``,
        ``"encounter"``, ``"phase"``); ``None`` for an element that did not step."""
        table = CODES[column]
        return [table[c] if c >= 0 else None for c in getattr(self, column)]


class Batch:
    """``n`` independent DMSs, one ownship each with up to ``slots`` intruders, stepped
    together from numpy arrays: many aircraft of one simulation (each its own ownship), or many
    independent encounters. The cycles run without the GIL, on ``threads`` threads.

    An intruder is known by its id: by default slot ``j`` is id ``str(j)`` in every element;
    with ``intruder_ids`` a step names its slots (the same aircraft in slot ``j`` of every
    element), and the slots may change from one step to the next. A NaN position leaves a slot
    empty this cycle (a track that drops out is dead-reckoned, as in ``vfrcas advise``). When
    ownships come and go, :meth:`rearrange` keeps each one's DMS with its state.
    """

    def __init__(self, n: int, slots: int = 1, config: Config = None) -> None:
        if n < 0 or slots < 0:
            raise ValueError(f"Batch: n = {n} and slots = {slots} must not be negative")
        text, fmt = _config(config)
        self._batch = _vfrcas.Batch(n, slots, text, fmt)
        self.n = n
        self.slots = slots

    def __len__(self) -> int:
        return self.n

    def rearrange(self, order: Sequence[int]) -> None:
        """Element ``k`` becomes the old element ``order[k]``, its DMS and its state, or a new
        DMS where ``order[k]`` is negative; the old elements left out are dropped. For a
        traffic set that changes: ``order = [old_ids.index(a) if a in old_ids else -1 for a in
        new_ids]``."""
        order = [int(o) for o in order]
        self._batch.rearrange(order)
        self.n = len(order)

    def step(
        self,
        t_s: Union[float, np.ndarray],
        own_pos_m: np.ndarray,
        own_vel_m_s: np.ndarray,
        intruder_pos_m: np.ndarray,
        intruder_vel_m_s: np.ndarray,
        categories: Optional[np.ndarray] = None,
        threads: Optional[int] = None,
        intruder_ids: Optional[Sequence[str]] = None,
    ) -> BatchOutput:
        """One cycle of every element.

        ``t_s``: a time for all, s, or one per element (shape ``(n,)``).
        ``own_pos_m``, ``own_vel_m_s``: shape ``(n, 3)``, m and m/s (x north, y east, z up).
        ``intruder_pos_m``, ``intruder_vel_m_s``: shape ``(n, slots, 3)`` (or ``(n, 3)`` with
        one slot); a slot whose position is NaN is empty this cycle.
        ``categories``: codes into :data:`CATEGORIES`, shape ``(n, slots)``; default powered.
        ``threads``: worker threads, default 1 (the elements are split between them).
        ``intruder_ids``: the ids of this step's slots (``slots`` is then their number); the
        output's ``intruder`` indexes them.
        """
        n = self.n
        ids = None if intruder_ids is None else [str(i) for i in intruder_ids]
        k = self.slots if ids is None else len(ids)
        f64 = np.float64
        t = np.broadcast_to(np.asarray(t_s, dtype=f64), (n,))
        own = np.concatenate(
            [_shaped(own_pos_m, (n, 3), "own_pos_m"), _shaped(own_vel_m_s, (n, 3), "own_vel_m_s")],
            axis=1,
        )
        ip = _shaped(intruder_pos_m, (n, k, 3), "intruder_pos_m")
        iv = _shaped(intruder_vel_m_s, (n, k, 3), "intruder_vel_m_s")
        intr = np.concatenate([ip, iv], axis=2)
        if categories is None:
            cat = np.zeros((n, k), dtype=np.uint8)
        else:
            c = np.asarray(categories)
            if c.shape != (n, k):
                raise ValueError(f"categories: expected shape {(n, k)}, got {c.shape}")
            if c.size and (c.min() < 0 or c.max() >= len(CATEGORIES)):
                raise ValueError(
                    f"categories: codes must be 0..{len(CATEGORIES) - 1} ({', '.join(CATEGORIES)})"
                )
            cat = c.astype(np.uint8)
        rows, errors = self._batch.step(
            np.ascontiguousarray(t, dtype=f64).tobytes(),
            np.ascontiguousarray(own, dtype=f64).tobytes(),
            np.ascontiguousarray(intr, dtype=f64).tobytes(),
            np.ascontiguousarray(cat).tobytes(),
            1 if threads is None else int(threads),
            ids,
        )
        out = np.frombuffer(rows, dtype=f64).reshape(n, _vfrcas.OUTPUT_COLUMNS)
        return BatchOutput(out, list(errors))


def _shaped(x: np.ndarray, shape: Tuple[int, ...], name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != shape and len(shape) == 3 and shape[1] == 1 and a.shape == (shape[0], 3):
        a = a.reshape(shape)
    if a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
    return a


def eval(
    config: Config = None,
    encounters: Optional[int] = None,
    seed: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    threads: Optional[int] = None,
) -> Dict[str, Any]:
    """``vfrcas eval`` on generated encounters: the ``report.json`` as a dict.

    ``config``: an evaluation configuration (the keys of ``eval/example.toml``: ``seed``,
    ``encounters``, ``[model]``, ``[[configuration]]``, ``[dms]``), TOML text or a dict.
    ``shard``: ``(k, n)``, the k-th of n shards (1-based), whose reports
    :func:`merge_reports` joins exactly. ``threads``: default all cores.
    """
    text, fmt = _config(config)
    if shard is not None:
        shard = (int(shard[0]), int(shard[1]))
    return json.loads(_vfrcas.eval(text, fmt, encounters, seed, shard, threads))


def merge_reports(reports: Sequence[Mapping[str, Any]]) -> Dict[str, Any]:
    """``vfrcas eval merge``: the shard reports of one run merged exactly."""
    return json.loads(_vfrcas.merge_reports([json.dumps(r) for r in reports]))


def report_table(report: Mapping[str, Any]) -> str:
    """A report's table as ``vfrcas eval`` prints it."""
    return _vfrcas.report_table(json.dumps(report))


def scenarios() -> Dict[str, str]:
    """The shipped scenarios (``vfrcas show NAME``): name (without ``.toml``) to TOML text, the
    DMS scenarios then the planner scenarios (``kind = "planner"``)."""
    return {n[: -len(".toml")] if n.endswith(".toml") else n: t
            for n, t in _vfrcas.shipped_scenarios()}


class Simulation:
    """A scenario flown closed loop (``vfrcas simulate``).

    ``summary``: ``summary.json`` as a dict (interface.md: the pairs' closest approaches, the
    advisories, the manoeuvres, the checks of the scenario's expectations and
    ``checks_passed``). ``table``: the terminal table. ``history_csv``: ``history.csv``, one
    row per aircraft every 0.1 s; :meth:`history` gives it as numpy arrays.
    """

    def __init__(self, summary: Dict[str, Any], history_csv: str, table: str) -> None:
        self.summary = summary
        self.history_csv = history_csv
        self.table = table

    @property
    def name(self) -> str:
        return self.summary["scenario"]

    @property
    def checks_passed(self) -> bool:
        return bool(self.summary["checks_passed"])

    def history(self) -> Dict[str, Dict[str, Any]]:
        """The history per aircraft id: column name to a float64 array (``t_s``, ``x_m``
        north, ``y_m`` east, ``z_m`` up, ``heading_rad``, ...), the text columns (``ra``,
        ``manoeuvre``) as lists of str. A planner scenario's only aircraft is ``uav``."""
        rows = list(csv.reader(io.StringIO(self.history_csv)))
        head, body = rows[0], rows[1:]
        by_aircraft: Dict[str, List[List[str]]] = {}
        if "aircraft" in head:
            k = head.index("aircraft")
            for r in body:
                by_aircraft.setdefault(r[k], []).append(r)
        else:
            by_aircraft["uav"] = body
        text = {"aircraft", "ra", "manoeuvre"}
        out: Dict[str, Dict[str, Any]] = {}
        for ident, rs in by_aircraft.items():
            cols: Dict[str, Any] = {}
            for j, name in enumerate(head):
                if name == "aircraft":
                    continue
                column = [r[j] for r in rs]
                cols[name] = column if name in text else np.array(column, dtype=np.float64)
            out[ident] = cols
        return out

    def __repr__(self) -> str:
        return f"<vfrcas.Simulation {self.name!r} checks_passed={self.checks_passed}>"


def simulate(scenario: Union[str, "os.PathLike[str]"],
             out: Optional[Union[str, "os.PathLike[str]"]] = None) -> Simulation:
    """``vfrcas simulate``: flies a scenario closed loop and returns the :class:`Simulation`.

    ``scenario``: the name of a shipped scenario (:func:`scenarios`, e.g. ``"paper-6-1-rsl"``),
    a path to a scenario file (a ``PathLike``, or a str naming a file that exists), or a
    scenario's TOML text. ``out``: a folder to write every output into (``history.csv``,
    ``summary.json``, the SVG plots), as ``vfrcas simulate --out`` does.

    A scenario that cannot be read or run raises ``ValueError`` with the CLI's message (what
    and where); a folder that cannot be written raises ``OSError``.
    """
    shipped = scenarios()
    if isinstance(scenario, os.PathLike) or (
        isinstance(scenario, str) and scenario not in shipped
        and "\n" not in scenario and os.path.isfile(scenario)
    ):
        origin = os.fspath(scenario)
        with open(origin, encoding="utf-8") as f:
            text = f.read()
    elif isinstance(scenario, str):
        name = scenario[: -len(".toml")] if scenario.endswith(".toml") else scenario
        if name in shipped:
            origin, text = name, shipped[name]
        elif "=" in scenario:
            origin, text = "<scenario text>", scenario
        else:
            raise ValueError(f"no shipped scenario {scenario!r} and no such file; one of: "
                             + ", ".join(shipped))
    else:
        raise TypeError(f"scenario: expected a name, a path or TOML text, got "
                        f"{type(scenario).__name__}")
    summary, history, table = _vfrcas.simulate(
        text, origin, None if out is None else os.fspath(out))
    return Simulation(json.loads(summary), history, table)


class Planner:
    """The local trajectory planner of Section 7 for a loop of one's own: every
    ``replan_period_s`` it solves the finite-horizon problem (eq. 39-42) from the aircraft's
    actual state, and between re-plans :meth:`command` gives the flatness inverse's inputs
    (eq. 32-38). With ``dms``, the DMS runs too (:meth:`dms_cycle`, every 0.2 s), and while it
    flies a manoeuvre the planner tracks the manoeuvre's profile instead of the mission.

    ``initial``: the state it starts in, a dict ``pos_m`` ([x north, y east, z up] m),
    ``speed_m_s`` (airspeed), ``heading_rad`` (from north, clockwise) and ``flight_path_rad``
    (climbing positive, default 0). ``config``: the ``[planner]`` keys of a planner scenario
    (``horizon_s``, ``replan_period_s``, ``weights``, ...), a dict; None for the paper's.
    ``aircraft``: ``"aerosonde"`` (Section 8's UAV) or a dict of the point-mass parameters
    (``mass_kg``, ``wing_area_m2``, ``bank_max_rad``, ...). ``dms``: None (no DMS), True (the
    default DMS), or a DMS configuration (dict or TOML text, the keys of ``vfrcas show
    config``); the DMS plans with the aircraft's own bank and stall limits.

    Bad input raises ``ValueError`` naming the field.
    """

    def __init__(self, initial: Mapping[str, Any], config: Optional[Mapping[str, Any]] = None,
                 aircraft: Union[str, Mapping[str, Any]] = "aerosonde",
                 dms: Union[None, bool, Config] = None) -> None:
        if isinstance(aircraft, Mapping):
            aircraft = json.dumps(_jsonable(aircraft), allow_nan=False)
        elif not isinstance(aircraft, str):
            raise TypeError(f"aircraft: expected a name or a dict, got {type(aircraft).__name__}")
        if dms is True:
            dms_text, dms_format = "", "toml"
        elif dms is None or dms is False:
            dms_text, dms_format = None, "toml"
        else:
            dms_text, dms_format = _config(dms)
        self._p = _vfrcas.PlannerSession(
            _json(initial), None if config is None else _json(config), aircraft,
            dms_text, dms_format)

    def dms_cycle(self, t_s: float, state: Mapping[str, Any],
                  intruders: Iterable[Mapping[str, Any]] = ()) -> None:
        """One DMS cycle (nothing without a DMS): ``intruders`` as in :meth:`Dms.step` (``id``,
        ``pos_m``, ``vel_m_s``, optional ``category``)."""
        self._p.dms_cycle(float(t_s), _json(state), _json(list(intruders)))

    def replan(self, t_s: float, state: Mapping[str, Any], mission: Mapping[str, Any],
               obstacles: Iterable[Mapping[str, Any]] = ()) -> Dict[str, Any]:
        """One re-planning cycle from ``state``: tracks ``mission`` (a straight line,
        ``start_m`` where it is at t = 0 and ``vel_m_s``), or the DMS's manoeuvre while one is
        flown, around ``obstacles`` (spheres: ``center_m`` now, ``radius_m``, ``vel_m_s``
        default at rest). Returns the report: ``solver`` (outcome, iterations, cost),
        ``start`` (``warm`` or ``candidate N``), ``feasible``, ``kept``, ``solve_time_s`` and
        ``min_obstacle_distance_m`` (surface distance along the plan)."""
        return json.loads(self._p.replan(float(t_s), _json(state), _json(mission),
                                         _json(list(obstacles))))

    def command(self, t_s: float, dt_s: float) -> Dict[str, float]:
        """The inputs to fly for the next ``dt_s`` s: ``bank_rad`` (right wing down positive),
        ``thrust_n`` and ``load_factor``, the bank moved towards the plan's within the
        aircraft's bank-rate limit. Before the first :meth:`replan`, the trim inputs."""
        bank, thrust, n = self._p.command(float(t_s), float(dt_s))
        return {"bank_rad": bank, "thrust_n": thrust, "load_factor": n}

    @property
    def aircraft(self) -> Dict[str, Any]:
        """The aircraft's point-mass parameters (``bank_max_rad``, ``speed_min_m_s``, ...)."""
        return json.loads(self._p.aircraft_json())

    @property
    def config(self) -> Dict[str, Any]:
        """The planner's settings in force (every key, defaults included)."""
        return json.loads(self._p.config_json())

    @property
    def ra(self) -> str:
        """The DMS's latest advisory (``none`` without a DMS)."""
        return self._p.status()[0]

    @property
    def following_manoeuvre(self) -> bool:
        """True while a DMS manoeuvre is the planner's reference."""
        return self._p.status()[1]

    @property
    def advisories(self) -> List[Tuple[float, str, str, str]]:
        """The DMS's advisory changes so far: (t_s, intruder, encounter, advisory)."""
        return self._p.advisories()

    @property
    def manoeuvres(self) -> List[Tuple[float, str, str]]:
        """The DMS manoeuvres handed to the planner so far: (t_s, kind, intruder)."""
        return self._p.manoeuvres()


def _json(x: Any) -> str:
    return json.dumps(_jsonable(x), allow_nan=False)


def judge(own: Mapping[str, Any], intruder: Mapping[str, Any], own_category: str = "powered",
          intruder_category: str = "powered") -> str:
    """The encounter by the rules of the air (SERA.3210) from the ownship's side, by the
    evaluation's independent judge (the one ``vfrcas eval`` scores the DMS with, written from
    the rules and not from the DMS's assessment): ``head_on`` (both turn right),
    ``give_way`` (traffic converging from the right, or with the right of way by category),
    ``overtaking`` (the ownship overtakes: it keeps right), ``stand_on``, ``overtaken`` (the
    ownship holds) or ``no_duty`` (the tracks do not cross ahead and neither overtakes).

    ``own`` and ``intruder``: dicts with ``pos_m`` and ``vel_m_s`` (x north, y east, z up, m and
    m/s); the categories as in :data:`CATEGORIES`."""
    o, i = _jsonable(own), _jsonable(intruder)
    return _vfrcas.judge(o["pos_m"], o["vel_m_s"], i["pos_m"], i["vel_m_s"],
                         own_category, intruder_category)
