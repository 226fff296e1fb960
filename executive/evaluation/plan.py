"""Which trials an evaluation runs: one `TrialSpec` per (thickness, trial index), its layout and
its scenario seed derived deterministically from the evaluation's seed.

Layouts alternate within each thickness (trial i takes layouts[i % len(layouts)]), so 30 trials
over horizontal,vertical are 15 of each, and a partial run stays balanced. The scenario seed is
the first 31 bits of SHA-256 over "seed|thickness_in|layout|index|method-independent": the same
configurations are drawn for both methods, so `thesis` and `robust` see identical wires.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from models.errors import InputError
from models.units import INCH_M, parse_length

LAYOUTS = ("horizontal", "vertical")
METHODS = ("thesis", "robust")
GATES = ("auto", "mission", "none")  # auto: none for thesis (as the thesis ran), else mission
THESIS_THICKNESSES_IN = (0.25, 0.375, 0.5)


@dataclass(frozen=True)
class TrialSpec:
    method: str
    thickness_in: float
    layout: str
    index: int  # 0.. trials-1 within its thickness
    seed: int  # scenario seed (derived)
    eval_seed: int
    gate: str = "mission"  # "mission": the mission's estimate-quality gate; "none": act on any
    sensing: str = "realistic"  # the sim's sensing profile (devices.rig.sensing)
    # the SPEC's `slack=LO-HI`, canonical (devices.rig.scenario_spec.slack_range_name); None:
    # the default range, and a scenario SPEC exactly as before the key existed
    slack_range: str | None = None
    # "lockstep": the sim advances with the ticks, one mission per seed (docs/lockstep.md);
    # "free": the sim runs on its own while the executive thinks (trials from before lockstep)
    clock: str = "lockstep"

    @property
    def trial_id(self) -> str:
        return f"{self.method}-t{self.thickness_in:.4g}in-{self.index:03d}"

    @property
    def scenario_spec(self) -> str:
        return (f"seed={self.seed},thickness={self.thickness_in:.4g}in,layout={self.layout},"
                f"sensing={self.sensing}"
                + ("" if self.slack_range is None else f",slack={self.slack_range}"))

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "trial_id": self.trial_id, "scenario": self.scenario_spec}

    def same_trial(self, obj: dict[str, Any]) -> bool:
        """`obj` (a trial file's spec) ran this very configuration, method and gate."""
        return (obj.get("scenario") == self.scenario_spec and obj.get("method") == self.method
                and obj.get("gate", "mission") == self.gate
                and obj.get("clock", "free") == self.clock)

    @staticmethod
    def from_dict(obj: dict[str, Any]) -> TrialSpec:
        return TrialSpec(method=str(obj["method"]), thickness_in=float(obj["thickness_in"]),
                         layout=str(obj["layout"]), index=int(obj["index"]),
                         seed=int(obj["seed"]), eval_seed=int(obj["eval_seed"]),
                         gate=str(obj.get("gate", "mission")),
                         sensing=str(obj.get("sensing", "realistic")),
                         slack_range=(None if obj.get("slack_range") is None
                                      else str(obj["slack_range"])),
                         clock=str(obj.get("clock", "free")))


CLOCKS = ("lockstep", "free")


def trial_seed(eval_seed: int, thickness_in: float, layout: str, index: int) -> int:
    text = f"{eval_seed}|{thickness_in:.4g}|{layout}|{index}".encode()
    return int.from_bytes(hashlib.sha256(text).digest()[:4], "big") & 0x7FFFFFFF


def parse_thicknesses(text: str) -> tuple[float, ...]:
    """'0.25in,0.375in,0.5in' -> inches (each a length with a unit, 0.1 .. 0.75 in)."""
    out: list[float] = []
    for item in filter(None, (s.strip() for s in text.split(","))):
        t_in = parse_length(item, "thickness") / INCH_M
        if not 0.1 - 1e-9 <= t_in <= 0.75 + 1e-9:
            raise InputError("thickness", item, "0.1in .. 0.75in (the rig's wires: 0.25in, "
                             "0.375in, 0.5in)")
        t_in = round(t_in, 4)
        if t_in not in out:
            out.append(t_in)
    if not out:
        raise InputError("thickness", text, "a comma-separated list like 0.25in,0.375in,0.5in")
    return tuple(out)


def parse_layouts(text: str) -> tuple[str, ...]:
    out: list[str] = []
    for item in filter(None, (s.strip() for s in text.split(","))):
        if item not in LAYOUTS:
            raise InputError("layout", item, " | ".join(LAYOUTS))
        if item not in out:
            out.append(item)
    if not out:
        raise InputError("layout", text, "a comma-separated list of " + ", ".join(LAYOUTS))
    return tuple(out)


def resolve_gate(gate: str, method: str) -> str:
    """The thesis acted on every estimate it made (no quality gate): `auto` runs the thesis
    method that way and the robust one with the mission's gate."""
    if gate not in GATES:
        raise InputError("gate", gate, " | ".join(GATES))
    if gate == "auto":
        return "none" if method == "thesis" else "mission"
    return gate


def plan_trials(trials: int, thicknesses_in: Sequence[float], layouts: Sequence[str],
                eval_seed: int, method: str, gate: str = "mission",
                sensing: str = "realistic", slack_range: str | None = None,
                clock: str = "lockstep") -> list[TrialSpec]:
    """Trials ordered index-major, so an interrupted run has covered every thickness evenly.
    `slack_range`: canonical `LO-HI` or None; it leaves every trial's seed as it is, so a looser
    family meets the same seeds (its own wires: the slack is drawn from the other range)."""
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise InputError("trials", trials, "an integer >= 1")
    if method not in METHODS:
        raise InputError("method", method, " | ".join(METHODS))
    if not layouts:
        raise InputError("layout", layouts, "at least one of " + ", ".join(LAYOUTS))
    if clock not in CLOCKS:
        raise InputError("clock", clock, " | ".join(CLOCKS))
    specs = []
    for i in range(trials):
        layout = layouts[i % len(layouts)]
        for t_in in thicknesses_in:
            specs.append(TrialSpec(method=method, thickness_in=float(t_in), layout=layout,
                                   index=i, seed=trial_seed(eval_seed, t_in, layout, i),
                                   eval_seed=eval_seed, gate=resolve_gate(gate, method),
                                   sensing=sensing, slack_range=slack_range, clock=clock))
    return specs
