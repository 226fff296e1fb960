"""`wireclear fuzz`: fuzz the device protocol over real Zenoh against a real sim process, and the
file parsers in-process; print the counts per key and per mutation class (docs/fuzzing.md)."""

from __future__ import annotations

import json
import sys
from collections import Counter
from typing import Any

import click

from devices.fuzz import cases as F
from devices.fuzz import driver as D
from devices.fuzz.files import run_files
from devices.server.process import DEFAULT_SCENARIO
from models.errors import InputError


@click.command("fuzz")
@click.option("--messages", "n_messages", type=int, default=10_000, show_default=True,
              help="Fuzzed protocol messages to send.")
@click.option("--files", "n_files", type=int, default=2_000, show_default=True,
              help="Fuzzed scene / scenario inputs to parse.")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--max-bytes", type=int, default=F.DEFAULT_MAX_BYTES, show_default=True,
              help="Cap of one oversized message [bytes].")
@click.option("--scenario", "scenario_spec", default=DEFAULT_SCENARIO, show_default=True)
@click.option("--backend", type=click.Choice(["sim", "fake"]), default="sim", hidden=True)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def fuzz(n_messages: int, n_files: int, seed: int, max_bytes: int, scenario_spec: str,
         backend: str, as_json: bool) -> None:
    """Fuzz the device protocol and file parsers. Exit 1 on any crash, hang or unnamed error."""
    if not 0 <= n_messages <= 1_000_000:
        raise InputError("--messages", n_messages, "0 .. 1000000")
    if not 0 <= n_files <= 1_000_000:
        raise InputError("--files", n_files, "0 .. 1000000")
    if not 1024 <= max_bytes <= 64 * 1024 * 1024:
        raise InputError("--max-bytes", max_bytes, "1024 .. 67108864 (64 MB)")
    from executive.runtime.launch import start_sim

    out: dict[str, Any] = {"seed": seed, "messages": n_messages}
    if n_messages:
        cases = F.iter_cases(n_messages, seed, max_bytes=max_bytes)
        with start_sim(scenario_spec, backend=backend) as sim:
            report = D.run(sim.endpoint, cases, sim.running, budget_s=max(600.0, n_messages * 0.2))
            alive_at_end = sim.running()
        out["protocol"] = report.as_dict()
        out["protocol"]["process_alive_at_end"] = alive_at_end
    files = run_files(n_files, seed) if n_files else {}
    out["files"] = {k: dict(v) for k, v in files.items()}
    failed = _failed(out)
    out["ok"] = not failed
    if as_json:
        click.echo(json.dumps(out, indent=1, default=str))
    else:
        _print(out)
    if failed:
        sys.exit(1)


def _failed(out: dict[str, Any]) -> bool:
    proto = out.get("protocol")
    bad_files = any(k not in ("accepted", "input_error") for c in out["files"].values() for k in c)
    if proto is None:
        return bad_files
    return bool(proto["failures"] or proto["health"] or not proto["healthy_after"]
                or not proto["process_alive_at_end"] or bad_files)


def _table(title: str, rows: dict[str, dict[str, int]], cols: tuple[str, ...]) -> None:
    click.echo(f"\n{title}")
    click.echo(f"{'':34s}" + "".join(f"{c[:14]:>15s}" for c in cols))
    for name, counts in rows.items():
        click.echo(f"{name[:34]:34s}" + "".join(f"{counts.get(c, 0):15d}" for c in cols))


def _print(out: dict[str, Any]) -> None:
    proto = out.get("protocol")
    if proto is not None:
        cols = tuple(o for o in D.OUTCOMES if any(c.get(o) for c in proto["by_key"].values()))
        click.echo(f"protocol: {proto['sent']} messages sent in {proto['wall_s']} s; outcomes "
                   f"{proto['outcomes']}")
        _table("per key (mode:key)", proto["by_key"], cols)
        _table("per mutation class", proto["by_mutation"], cols)
        click.echo(f"\nbad puts counted by the server: {proto['put_errors_counted']} "
                   f"(expected {proto['puts_invalid']}); internal errors by exception: "
                   f"{proto['internal_kinds'] or 'none'}")
        click.echo(f"process alive at the end: {proto['process_alive_at_end']}; valid commands "
                   f"work afterwards: {proto['healthy_after']}; health problems: "
                   f"{proto['health'] or 'none'}")
        for ex in proto["examples"][:5]:
            click.echo(f"  example {ex['outcome']}: {ex['mode']} {ex['key']} ({ex['mutation']}, "
                       f"{ex['payload_len']} B {ex['payload_hex'][:40]}...): {ex['detail'][:120]}")
    if out["files"]:
        cols = tuple(sorted({k for c in out["files"].values() for k in c}))
        _table("file parsers", out["files"], cols)
    total = Counter(out.get("protocol", {}).get("outcomes", {}))
    click.echo(f"\n{'OK' if out['ok'] else 'FAILED'}: crashed {total['crashed']}, hung "
               f"{total['hung']}, internal {total['internal']}, unnamed {total['unnamed']}")
