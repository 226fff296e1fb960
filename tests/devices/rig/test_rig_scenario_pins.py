"""Same seeds, same scenarios: the draw is pinned to values computed before the scenario code was
split into `scenario_spec` (parsing, no MuJoCo), `scenario_gen` (drawing) and the `scenario`
facade. Exact float equality: any change to the draw, the settle or the parser's conversions
shows here."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest

from devices.rig import scenario as S
from devices.rig import scenario_gen, scenario_spec, sim, world_model
from devices.rig.scenario_spec import Scenario, SeededSpec
from models.units import INCH_M

pytestmark = pytest.mark.sim  # MuJoCo: the simulated rig

PINNED: dict[str, Scenario] = {
    "seed=0,thickness=0.375in,layout=horizontal": Scenario(
        seed=0, thickness_m=0.009524999999999999, layout="horizontal",
        end_a_m=(0.45162287143341817, 0.2128141442806306, 0.4733288112453731),
        end_b_m=(0.45162287143341817, -0.2128141442806306, 0.4195325165874301),
        slack=0.20961158780604291, bulge_dir=(-0.4738821225174862, 0.0, -0.8805882885652763),
        target_position_m=(0.48260000000000003, -0.1, 0.3649675179076528),
        target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        exit_a_dir=(-0.7808688094430303, -0.6197642619894896, -0.07833365815310554),
        exit_b_dir=(-0.7808688094430303, 0.6197642619894896, 0.07833365815310554), attempts=2,
    ),
    "seed=3,thickness=0.25in,layout=vertical": Scenario(
        seed=3, thickness_m=0.00635, layout="vertical",
        end_a_m=(0.45162287143341817, -0.1367174254271404, 0.6027500739745839),
        end_b_m=(0.45162287143341817, -0.0936462855013534, 0.21724992602541604),
        slack=0.1882039144330235, bulge_dir=(-0.8726171731906592, 0.48840482087377374, 0.0),
        target_position_m=(0.48260000000000003, -0.08260758865348916, 0.3660845360790245),
        target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        exit_a_dir=(-0.7808688094430303, 0.06936429573378818, -0.6208321004236009),
        exit_b_dir=(-0.7808688094430303, -0.06936429573378818, 0.6208321004236009), attempts=1,
    ),
    "seed=4,thickness=0.5in,layout=horizontal": Scenario(
        seed=4, thickness_m=0.0127, layout="horizontal",
        end_a_m=(0.45162287143341817, 0.21403607295280133, 0.5400809510552095),
        end_b_m=(0.45162287143341817, -0.21403607295280133, 0.4144094927962785),
        slack=0.21619899291323266, bulge_dir=(-0.8776684715421489, 0.0, -0.4792682485423671),
        target_position_m=(0.48260000000000003, 0.006424223811079207, 0.4245502026096092),
        target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        exit_a_dir=(-0.7808688094430303, -0.5993987841199779, -0.1759687473232579),
        exit_b_dir=(-0.7808688094430303, 0.5993987841199779, 0.1759687473232579), attempts=1,
    ),
    "seed=7,thickness=0.375in,layout=vertical": Scenario(
        seed=7, thickness_m=0.009524999999999999, layout="vertical",
        end_a_m=(0.45162287143341817, 0.049923180061087744, 0.6032541800235871),
        end_b_m=(0.45162287143341817, 0.1276619709141547, 0.21674581997641285),
        slack=0.18410971043923097, bulge_dir=(-0.7825268498516293, 0.6226168398471773, 0.0),
        target_position_m=(0.48260000000000003, 0.1, 0.49674083910770456),
        target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        exit_a_dir=(-0.7808688094430303, 0.12317869025834953, -0.6124303329402144),
        exit_b_dir=(-0.7808688094430303, -0.12317869025834953, 0.6124303329402144), attempts=1,
    ),
    "seed=11,thickness=0.375in,layout=vertical": Scenario(
        seed=11, thickness_m=0.009524999999999999, layout="vertical",
        end_a_m=(0.45162287143341817, -0.11638118238147795, 0.60385072558838),
        end_b_m=(0.45162287143341817, -0.010150475447355109, 0.2161492744116199),
        slack=0.1562397372197372, bulge_dir=(-0.8512082197755101, 0.5248281305214184, 0.0),
        target_position_m=(0.48260000000000003, -0.03827585048741318, 0.4969447107720187),
        target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        exit_a_dir=(-0.7808688094430303, 0.16508247794990333, -0.6024879068603319),
        exit_b_dir=(-0.7808688094430303, -0.16508247794990333, 0.6024879068603319), attempts=1,
    ),
    "seed=12,thickness=0.25in,layout=horizontal": Scenario(
        seed=12, thickness_m=0.00635, layout="horizontal",
        end_a_m=(0.45162287143341817, 0.21612043368277262, 0.3313131893276662),
        end_b_m=(0.45162287143341817, -0.21612043368277262, 0.5358631270014099),
        slack=0.0902912615263618, bulge_dir=(-0.8380225062455678, 0.0, -0.5456356650970474),
        target_position_m=(0.48260000000000003, -0.04283668996344985, 0.409814069217184),
        target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        exit_a_dir=(-0.7808688094430303, -0.5646594386204563, 0.26721455951324113),
        exit_b_dir=(-0.7808688094430303, 0.5646594386204563, -0.26721455951324113), attempts=1,
    ),
    "seed=2,thickness=0.5in,layout=vertical": Scenario(
        seed=2, thickness_m=0.0127, layout="vertical",
        end_a_m=(0.45162287143341817, -0.08003056253543969, 0.60253221422412),
        end_b_m=(0.45162287143341817, -0.06953432305899082, 0.21746778577588005),
        slack=0.19027611849508486, bulge_dir=(-0.6155992576656794, -0.7880593594149267, 0.0),
        target_position_m=(0.48260000000000003, -0.08132414625837205, 0.28),
        target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        exit_a_dir=(-0.7808688094430303, 0.017021863663212292, -0.6244630962646676),
        exit_b_dir=(-0.7808688094430303, -0.017021863663212292, 0.6244630962646676), attempts=1,
    ),
    "seed=1,thickness=0.25in,layout=horizontal": Scenario(
        seed=1, thickness_m=0.00635, layout="horizontal",
        end_a_m=(0.45162287143341817, 0.21408204782232143, 0.4147328373652902),
        end_b_m=(0.45162287143341817, -0.21408204782232143, 0.5424441717836151),
        slack=0.0830655380351414, bulge_dir=(-0.37963014508577353, 0.0, -0.925138342596476),
        target_position_m=(0.48260000000000003, -0.06541805444176184, 0.45531919234402235),
        target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
        exit_a_dir=(-0.7808688094430303, -0.598632536294643, 0.17855808278671526),
        exit_b_dir=(-0.7808688094430303, 0.598632536294643, -0.17855808278671526), attempts=1,
    ),
}
PINNED_GENERATE_5 = Scenario(  # generate(5, 0.3 * INCH_M, "vertical")
    seed=5, thickness_m=0.007619999999999999, layout="vertical",
    end_a_m=(0.45162287143341817, -0.03895921335170663, 0.6025247479893228),
    end_b_m=(0.45162287143341817, -0.031814477338417635, 0.2174752520106773),
    slack=0.06724403102439122, bulge_dir=(-0.889463462038856, -0.4570062906545736, 0.0),
    target_position_m=(0.48260000000000003, -0.029865026961651386, 0.47467295615060073),
    target_quat_wxyz=(0.0, 0.0, 0.0, 1.0),
    exit_a_dir=(-0.7808688094430303, 0.011589453020286355, -0.6245875335112885),
    exit_b_dir=(-0.7808688094430303, -0.011589453020286355, 0.6245875335112885), attempts=2,
)


@pytest.mark.parametrize("spec", sorted(PINNED))
def test_seeded_specs_draw_the_pinned_scenarios(spec: str) -> None:
    assert S.parse_spec(spec) == PINNED[spec]


def test_generate_draws_the_pinned_scenario() -> None:
    assert S.generate(5, 0.3 * INCH_M, "vertical") == PINNED_GENERATE_5
    assert scenario_gen.generate(5, 0.3 * INCH_M, "vertical") == PINNED_GENERATE_5


def test_parsing_then_drawing_is_parse_spec() -> None:
    spec = "seed=3,thickness=0.25in,layout=vertical"
    parsed = scenario_spec.parse_scenario_spec(spec)
    assert parsed == SeededSpec(3, 0.25 * INCH_M, "vertical")
    assert S.scenario_from_spec(parsed) == PINNED[spec]


def test_an_explicit_scenario_round_trips_without_a_draw(monkeypatch: pytest.MonkeyPatch,
                                                         ) -> None:
    def no_draw(*_args: object) -> Scenario:
        raise AssertionError("an explicit scenario must not be drawn")

    monkeypatch.setattr(S, "generate", no_draw)
    pinned = PINNED["seed=3,thickness=0.25in,layout=vertical"]
    assert scenario_spec.scenario_spec_from_dict(S.scenario_to_dict(pinned)) == pinned
    assert S.scenario_from_dict(S.scenario_to_dict(pinned)) == pinned


def test_old_names_are_the_same_objects() -> None:
    assert S.Scenario is scenario_spec.Scenario
    assert S.generate is scenario_gen.generate
    assert S.scenario_to_dict is scenario_spec.scenario_to_dict
    assert S.ScenarioError is scenario_gen.ScenarioError
    assert sim.world_model_dict is world_model.world_model_dict
