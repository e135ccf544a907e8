"""Types of the `vfrcas._vfrcas` extension module (the Rust side of `vfrcas`).

Use the `vfrcas` package's classes (`vfrcas.Dms`, `vfrcas.Batch`, `vfrcas.eval`): these are
their building blocks, with configurations and reports passed as text.
"""

from typing import List, Optional, Sequence, Tuple

#: Version of the `advise` contract.
CONTRACT_VERSION: str
#: Columns of a batch output row: ra, alert_level, rule, encounter (codes), served intruder
#: slot (-1: none), phase (code), commanded heading (rad), commanded heading rate (rad/s, for a
#: rate follower), the plan's heading rate (rad/s), cross-track distance (m, right positive).
OUTPUT_COLUMNS: int

def default_config_toml() -> str:
    """The default DMS configuration as TOML."""

def codes() -> List[Tuple[str, List[str]]]:
    """The names behind the batch's code columns, in code order."""

class Session:
    """One DMS answering `advise` JSON lines (the CLI's code and messages)."""

    def __init__(self, config: Optional[str] = None, format: str = "toml") -> None:
        """`config`: TOML or JSON text (`format`), the keys of `vfrcas show config`; raises
        ValueError naming a bad key."""
    def answer(self, line: str) -> Optional[str]:
        """The answer to one line as JSON text (an `error` object for a bad line, which
        changes no state); None for a blank line."""
    def config_toml(self) -> str:
        """The configuration in force, as TOML."""

class Batch:
    """`n` independent DMSs with `slots` intruder slots each."""

    def __init__(
        self, n: int, slots: int, config: Optional[str] = None, format: str = "toml"
    ) -> None: ...
    def step(
        self,
        t_s: bytes,
        own: bytes,
        intruders: bytes,
        categories: bytes,
        threads: int = 1,
        ids: Optional[List[str]] = None,
    ) -> Tuple[bytes, List[str]]:
        """One cycle of every element from native-endian float64 bytes: `t_s` (n), `own`
        (n x 6: position m and velocity m/s, x north, y east, z up), `intruders` (n x slots x
        6, a NaN position for an empty slot) and uint8 `categories` (n x slots). Returns the
        output rows (n x OUTPUT_COLUMNS float64 bytes; NaN for an element that did not step)
        and the errors, `element i: ...`. `ids` names the slots (default "0", "1", ... for
        the `slots` of the constructor)."""
    def rearrange(self, order: List[int]) -> None:
        """Element k becomes the old element order[k] (with its state), or a new DMS where
        order[k] is negative."""
    def __len__(self) -> int: ...

def eval(
    config: Optional[str] = None,
    format: str = "toml",
    encounters: Optional[int] = None,
    seed: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    threads: Optional[int] = None,
) -> str:
    """`vfrcas eval` on generated encounters: the report as JSON text."""

def merge_reports(reports: List[str]) -> str:
    """`vfrcas eval merge`: shard reports (JSON texts) merged exactly."""

def report_table(report: str) -> str:
    """A report's table as `vfrcas eval` prints it."""

def shipped_scenarios() -> List[Tuple[str, str]]:
    """The shipped scenarios: (file name, TOML text), DMS scenarios then planner scenarios."""

def simulate(text: str, origin: str, out: Optional[str] = None) -> Tuple[str, str, str]:
    """`vfrcas simulate` on a scenario's TOML text (`origin` names it in errors): its summary
    (JSON text), its history (CSV text) and the terminal table; with `out`, writes every output
    into that folder."""

class PlannerSession:
    """The Section 7 planner (vfrcas-sim's `Pilot`) and optionally its DMS; every argument is
    JSON text (see `vfrcas.Planner`)."""
    def __init__(
        self,
        initial: str,
        config: Optional[str] = None,
        aircraft: str = "aerosonde",
        dms: Optional[str] = None,
        dms_format: str = "toml",
    ) -> None: ...
    def dms_cycle(self, t_s: float, state: str, intruders: str) -> None: ...
    def replan(self, t_s: float, state: str, mission: str, obstacles: str) -> str:
        """The re-plan's report as JSON text."""
    def command(self, t_s: float, dt_s: float) -> Tuple[float, float, float]:
        """(bank rad, thrust N, load factor) for the next dt_s."""
    def status(self) -> Tuple[str, bool]:
        """(the DMS's latest advisory, a DMS manoeuvre is the reference)."""
    def aircraft_json(self) -> str:
        """The aircraft's point-mass parameters as JSON text."""
    def config_json(self) -> str:
        """The planner's settings in force as JSON text."""
    def advisories(self) -> List[Tuple[float, str, str, str]]: ...
    def manoeuvres(self) -> List[Tuple[float, str, str]]: ...

def judge(
    own_pos_m: Sequence[float],
    own_vel_m_s: Sequence[float],
    intruder_pos_m: Sequence[float],
    intruder_vel_m_s: Sequence[float],
    own_category: str = "powered",
    intruder_category: str = "powered",
) -> str:
    """The evaluation's judge of SERA.3210 from the ownship's side: `head_on`, `give_way`,
    `stand_on`, `overtaking`, `overtaken` or `no_duty`."""
