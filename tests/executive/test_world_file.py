"""A mission from the user's world file: `wireclear sim --export-world` writes it, and with it
the executive never asks the rig for its `world` key (the query is made to fail here)."""

from __future__ import annotations

import json
import pathlib

import pytest
from click.testing import CliRunner

from devices.client.zenoh_clients import ZenohRigInfo
from executive.cli.sim import sim
from executive.evaluation.verdict import sim_verdict, with_verdict
from executive.runtime.assembly import MissionOptions, run_on_devices
from executive.runtime.launch import connect, start_sim
from models.geometry.world import load_world_model

SPEC = "seed=9,thickness=0.375in,layout=horizontal"


@pytest.mark.sim
def test_a_mission_runs_from_the_exported_world_file_alone(
        tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "world.json"
    result = CliRunner().invoke(sim, ["--scenario", SPEC, "--export-world", str(path)])
    assert result.exit_code == 0, result.output
    obj = json.loads(path.read_text())
    assert "wire" not in obj and {"panel", "target", "end_effector", "obstacles"} <= set(obj)
    world = load_world_model(path)

    def refused(*_a: object, **_k: object) -> dict[str, object]:
        raise AssertionError("the executive asked the rig for its world model")

    monkeypatch.setattr(ZenohRigInfo, "world_model", refused)
    with start_sim(SPEC) as proc, connect(proc.endpoint, fetch_world=False) as devices:
        assert devices.world_model == {}
        out = run_on_devices(devices, MissionOptions(tree="clear_wire", scenario=SPEC,
                                                     runs_root=tmp_path, world=world))
        assert out.verdict is None  # the runtime reads no sim truth; the evaluation adds it
        out = with_verdict(out, sim_verdict(devices.sim, required=True))
    assert out.success, out.reason
    assert out.verdict is not None and out.verdict["success"], out.verdict
