"""The sim's verdict on a mission, read by the evaluation side only: after the mission has
ended, from the simulated rig's ground truth (`SimControl`, the `sim/*` keys). The mission
runtime never reads it, so a mission runs the same on a real rig, which has no verdict."""

from __future__ import annotations

import dataclasses
import json

from devices.client.interfaces import SimControl
from executive.runtime.mission import MissionResult
from executive.runtime.record import write_json_atomic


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
    """`result` with the sim's verdict, also added to its record's result.json."""
    if verdict is None:
        return result
    path = result.record / "result.json"
    saved = json.loads(path.read_text()) if path.exists() else {}
    write_json_atomic(path, {**saved, "verdict": verdict})
    return dataclasses.replace(result, verdict=verdict)
