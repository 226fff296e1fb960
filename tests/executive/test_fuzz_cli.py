"""`wireclear fuzz` invoked through its click command: counts per key and mutation class, exit
code 1 exactly when something crashed, hung or raised an unnamed error, bad options refused."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from devices.fuzz import cases as F
from executive.cli.fuzz import fuzz
from models.errors import InputError


def test_fuzz_json_counts_against_the_fake_backend() -> None:
    result = CliRunner().invoke(fuzz, ["--messages", "200", "--files", "120", "--seed", "3",
                                       "--backend", "fake", "--max-bytes", "65536", "--json"])
    out = json.loads(result.output)
    proto = out["protocol"]
    assert proto["sent"] == 200 and proto["process_alive_at_end"]
    assert proto["outcomes"].get("crashed", 0) == 0 and proto["outcomes"].get("hung", 0) == 0
    assert sum(sum(c.values()) for c in proto["by_key"].values()) == 200
    assert sum(sum(c.values()) for c in proto["by_mutation"].values()) == 200
    assert set(proto["by_mutation"]) <= set(F.MUTATIONS)
    assert sum(sum(c.values()) for c in out["files"].values()) == 120
    bad_files = any(k not in ("accepted", "input_error") for c in out["files"].values()
                    for k in c)
    assert out["ok"] == (proto["failures"] == 0 and not bad_files and proto["healthy_after"])
    assert result.exit_code == (0 if out["ok"] else 1)


def test_fuzz_table_output_files_only() -> None:
    result = CliRunner().invoke(fuzz, ["--messages", "0", "--files", "40"])
    assert "file parsers" in result.output and "scene_dict" in result.output
    assert result.exit_code in (0, 1)


@pytest.mark.parametrize("args", [["--messages", "-1"], ["--files", "-5"],
                                  ["--max-bytes", "10"]])
def test_fuzz_refuses_bad_options(args: list[str]) -> None:
    result = CliRunner().invoke(fuzz, args)
    assert isinstance(result.exception, InputError)
    assert args[0] in str(result.exception)
