"""The SPEC key `targets=N`: parsed and validated without MuJoCo, carried through every name and
file a scenario has; the parts after the first drawn on their own stream, so the wire and the
first part are those of `targets=1` (pinned in test_rig_scenario_pins.py), each in a socket of
its own, apart from the others and the glands; the sim builds, serves and judges every part."""

from __future__ import annotations

import dataclasses
import itertools
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from devices.rig import layout as L
from devices.rig.scenario_spec import (
    MAX_TARGETS,
    Scenario,
    SeededSpec,
    parse_scenario_spec,
    scenario_spec_from_dict,
    scenario_to_dict,
)
from models.errors import InputError
from models.units import INCH_M

EXPLICIT = Scenario(3, 0.009525, "horizontal", (0.44, 0.2, 0.42), (0.44, -0.2, 0.38), 0.12,
                    (-0.5, 0.0, -0.8), (0.48, 0.0, 0.35))
SEED = "seed=3,thickness=0.25in,layout=vertical"


def test_the_key_gives_the_number_of_parts_and_without_it_nothing_changes() -> None:
    assert parse_scenario_spec(SEED) == SeededSpec(3, 0.25 * INCH_M, "vertical")
    assert parse_scenario_spec(SEED + ",targets=2") == \
        SeededSpec(3, 0.25 * INCH_M, "vertical", targets=2)
    assert scenario_spec_from_dict({"seed": 3, "thickness": "0.25in", "layout": "vertical",
                                    "targets": 3}).targets == 3
    assert EXPLICIT.targets == 1 and EXPLICIT.target_positions_m == (EXPLICIT.target_position_m,)
    assert EXPLICIT.name.endswith(",sensing=realistic")  # as it always was
    assert "targets" not in scenario_to_dict(EXPLICIT)


@pytest.mark.parametrize("value", ["0", "4", "-1", "x", "1.5", "", "2 parts", "true"])
def test_a_bad_count_is_one_line_naming_the_field(value: str) -> None:
    with pytest.raises(InputError) as err:
        parse_scenario_spec(f"{SEED},targets={value}")
    assert err.value.field == "scenario.targets"
    text = str(err.value)
    assert "\n" not in text and f"1 .. {MAX_TARGETS}" in text


@pytest.mark.parametrize("value", [0, 4, True, 2.0, None, [2]])
def test_a_bad_count_in_a_json_file_is_refused_too(value: object) -> None:
    with pytest.raises(InputError) as err:
        scenario_spec_from_dict({"seed": 3, "targets": value})
    assert err.value.field == "scenario.targets"


def test_an_explicit_scenario_with_more_parts_round_trips() -> None:
    three = dataclasses.replace(EXPLICIT, extra_targets_m=((0.4826, 0.09, 0.3),
                                                           (0.4826, -0.09, 0.45)))
    assert three.targets == 3 and three.name.endswith(",sensing=realistic,targets=3")
    again = parse_scenario_spec(three.name)
    assert isinstance(again, SeededSpec) and again.targets == 3
    saved = scenario_to_dict(three)
    assert saved["targets"] == 3 and len(saved["extra_targets_m"]) == 2
    assert scenario_spec_from_dict(saved) == three
    wrong = {**saved, "targets": 2}
    with pytest.raises(InputError) as err:
        scenario_spec_from_dict(wrong)
    assert err.value.field == "scenario.targets"
    with pytest.raises(InputError) as err:
        scenario_spec_from_dict({**saved, "extra_targets_m": [[0.48, 0.0]]})
    assert err.value.field == "scenario.extra_targets_m[0]"
    with pytest.raises(InputError) as err:  # the centres belong to an explicit scenario
        scenario_spec_from_dict({"seed": 3, "extra_targets_m": [[0.48, 0.0, 0.4]]})
    assert err.value.field == "scenario.extra_targets_m"


# ---- drawn (MuJoCo) -----------------------------------------------------------------------
SPECS = ("seed=3,thickness=0.25in,layout=vertical", "seed=9,thickness=0.375in,layout=horizontal")


def _drawn() -> dict[tuple[str, int], Scenario]:
    from devices.rig.scenario import parse_spec  # noqa: PLC0415

    return {(s, n): parse_spec(f"{s},targets={n}") for s in SPECS for n in (1, 2, 3)}


@pytest.fixture(scope="module")
def drawn() -> dict[tuple[str, int], Scenario]:
    return _drawn()


def _wire_and_first(s: Scenario) -> tuple[object, ...]:
    return (s.end_a_m, s.end_b_m, s.slack, s.bulge_dir, s.exit_a_dir, s.exit_b_dir,
            s.attempts, s.target_position_m, s.target_quat_wxyz)


@pytest.mark.sim
@pytest.mark.parametrize("spec", SPECS)
def test_more_parts_keep_the_wire_and_the_first_part(drawn, spec: str) -> None:
    from devices.rig.scenario import parse_spec  # noqa: PLC0415

    one, two, three = (drawn[(spec, n)] for n in (1, 2, 3))
    assert one == parse_spec(spec)  # targets=1 is the scenario the seed always drew
    assert one.extra_targets_m == () and two.targets == 2 and three.targets == 3
    assert _wire_and_first(two) == _wire_and_first(one) == _wire_and_first(three)
    # the second part is drawn first on the parts' own stream: the same with a third beside it
    assert two.extra_targets_m[0] == three.extra_targets_m[0]
    assert three.name == one.name + ",targets=3"
    assert parse_spec(three.name) == three  # the name re-draws it


@pytest.mark.sim
@pytest.mark.parametrize("spec", SPECS)
def test_every_part_has_its_own_socket_apart_from_the_others_and_the_glands(drawn,
                                                                            spec: str) -> None:
    from devices.rig.extra_targets import apart, clear_of_glands  # noqa: PLC0415

    s = drawn[(spec, 3)]
    centres = s.target_positions_m
    for c in centres:  # the first part's rules: seated, in the target region
        assert c[0] == pytest.approx(float(L.cube_home_center()[0]))
        assert L.TARGET_Y[0] <= c[1] <= L.TARGET_Y[1] and L.TARGET_Z[0] <= c[2] <= L.TARGET_Z[1]
    for c in centres[1:]:
        assert clear_of_glands(c, s)
    boxes = [[(cw - sz / 2, cw + sz / 2) for _, cw, sz in L.socket_walls(np.array(c), k)]
             for k, c in enumerate(centres)]
    for (i, a), (j, b) in itertools.combinations(enumerate(centres), 2):
        assert apart(a, b)
        for lo1, hi1 in boxes[i]:  # no wall of one socket meets a wall of another
            for lo2, hi2 in boxes[j]:
                assert np.any(hi1 <= lo2) or np.any(hi2 <= lo1)
        # each cube outside the other's gripper footprint (0.12 x 0.06 m) swept out
        dy, dz = abs(a[1] - b[1]), abs(a[2] - b[2])
        assert dy >= L.END_EFFECTOR_WIDTH / 2 + L.CUBE_SIZE / 2 or \
            dz >= L.END_EFFECTOR_HEIGHT / 2 + L.CUBE_SIZE / 2


@pytest.mark.sim
def test_the_sim_builds_serves_and_judges_every_part(drawn) -> None:
    from devices.rig.sim import SimRig  # noqa: PLC0415
    from devices.rig.world_model import world_model_dict  # noqa: PLC0415
    from models.geometry.world import parse_world_model  # noqa: PLC0415

    one, three = drawn[(SPECS[1], 1)], drawn[(SPECS[1], 3)]
    assert "targets" not in world_model_dict(one)  # a one-part world file is unchanged
    rig = SimRig(three, noise=False)
    for k, c in enumerate(three.target_positions_m):
        assert np.allclose(rig.data.body(L.target_body(k)).xpos, c, atol=1e-6)
        assert np.allclose(rig.target_pose(k)["position"], c, atol=1e-6)
    world = parse_world_model(rig.world_model())
    assert world.target_names == ("part_1", "part_2", "part_3")
    assert np.allclose(world.target.position_m, three.target_position_m, atol=0.003)  # CAD
    assert {ob.name for ob in world.scene.obstacles} >= {
        "socket_top", "socket_2_top", "socket_3_left", "part:part_2", "part:part_3"}
    verdict = rig.verdict()
    parts = verdict["targets"]
    assert [p["index"] for p in parts] == [0, 1, 2]
    assert parts[0]["blocked_at_start"] is True  # the first part is always behind the wire
    assert all(isinstance(p["blocked_at_start"], bool) for p in parts)
    assert not any(p["extracted"] for p in parts) and not verdict["success"]
    assert verdict["checks"]["target_extracted"] is False  # the first part's, as always
    truth = rig.ground_truth()
    assert len(truth["target_poses"]) == 3
    # a part's extraction lasts until another part first moves (parts are taken one at a time)
    import mujoco  # noqa: PLC0415

    def slide(k: int, x_m: float) -> None:
        rig.data.qpos[rig.model.jnt_qposadr[rig.model.joint(f"{L.target_body(k)}_slide").id]] \
            = x_m
        mujoco.mj_forward(rig.model, rig.data)
        rig.tracker.update(rig.data, rig.time_s, rig.data.flexvert_xpos)

    slide(0, 0.1)
    assert rig.tracker.parts[0].watched and not rig.tracker.parts[1].extracting
    slide(1, 0.01)
    assert not rig.tracker.parts[0].watched and rig.tracker.parts[1].watched
    assert rig.verdict()["targets"][0]["extraction_m"] == pytest.approx(0.1)
    # ... or once it is out and its extracting arm has let go of it
    from devices.rig.verdict import RELEASED_S  # noqa: PLC0415

    part = rig.tracker.parts[1]
    part.max_extraction_m, part.extracting_arm, part.arm_touch_s = 0.22, "left", 10.0
    rig.tracker._close_let_go(10.0 + RELEASED_S / 2)
    assert part.watched  # still held
    rig.tracker._close_let_go(10.0 + 2 * RELEASED_S)
    assert not part.watched
    rig.close()
