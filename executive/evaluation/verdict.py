"""The sim's verdict on a mission, read by the evaluation side only: after the mission has
ended, from the simulated rig's ground truth (`SimControl`, the `sim/*` keys). The mission
runtime never reads it, so a mission runs the same on a real rig, which has no verdict."""

from __future__ import annotations

import dataclasses
import json
import logging

from devices.client.interfaces import SimControl
from executive.runtime.mission import MissionResult
from executive.runtime.record import write_json_atomic

log = logging.getLogger("wireclear.evaluation")

def sim_verdict(sim: SimControl | None, required: bool) -> dict[str, object] | None:
    """The rig's verdict, or None with no sim control. A sim that does not answer is recorded
    as an error when a verdict is `required` (the embedded sim), as no verdict when not (a rig
    given with --rig may be hardware)."""
    if sim is None:
        return None
    try:
        verdict = sim.ground_truth().get("verdict")
    except Exception as exc:  # noqa: BLE001 - the rig may be the thing that died
        return {"error": f"ground truth unavailable: {exc}"} if required else None
    return dict(verdict) if isinstance(verdict, dict) else None


def with_verdict(result: MissionResult, verdict: dict[str, object] | None) -> MissionResult:
    """`result` with the sim's verdict, also added to its record's result.json. A maintenance
    mission's parts (`parts`) each get the sim's verdict on that part (`verdict.targets`, by
    the part's index: the sim's parts are the world model's, in order)."""
    if verdict is None:
        return result
    path = result.record / "result.json"
    extra = dict(result.extra)
    parts = part_verdicts(extra.get("parts"), verdict)
    update: dict[str, object] = {"verdict": verdict}
    if parts is not None:
        extra["parts"] = parts
        update["parts"] = parts
    if path.exists():  # a record whose result.json a full disk refused gets none made here
        try:
            write_json_atomic(path, {**json.loads(path.read_text()), **update})
        except OSError as exc:  # the verdict is still in the returned result (--json)
            log.warning("verdict not added to %s: %s", path, exc)
    return dataclasses.replace(result, verdict=verdict, extra=extra)


def part_verdicts(parts: object, verdict: dict[str, object]) -> list[dict[str, object]] | None:
    """Each part's entry with the sim's verdict on it (`verdict`: extracted, the wire on it
    during its extraction, ...; None when the sim judged no such part)."""
    if not isinstance(parts, list):
        return None
    targets = verdict.get("targets")
    judged = {t.get("index"): t for t in targets if isinstance(t, dict)} \
        if isinstance(targets, list) else {}
    return [{**p, "verdict": judged.get(p.get("index"))} if isinstance(p, dict) else p
            for p in parts]
