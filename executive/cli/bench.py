"""`wireclear bench [--json] [--only NAME] [--quick]`: run the benchmark modules in bench/.

Each module `bench/<name>.py` defines `NAME: str` and `run(quick: bool) -> dict` (medians, p95,
ratios measured in the same run; docs/contracts.md "Benchmarks"). Modules are found on disk and
imported one by one, so a benchmark that fails to import is reported, not fatal to the others.
"""

from __future__ import annotations

import importlib
import json
import pkgutil
import sys
from types import ModuleType
from typing import Any

import click

import bench as bench_pkg
from models.errors import InputError


def discover() -> dict[str, ModuleType | str]:
    """name -> module (or the import error as text), for every bench/<name>.py."""
    found: dict[str, ModuleType | str] = {}
    for info in sorted(pkgutil.iter_modules(bench_pkg.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        try:
            module = importlib.import_module(f"bench.{info.name}")
        except Exception as exc:  # noqa: BLE001 (report the broken benchmark, run the rest)
            found[info.name] = f"import failed: {type(exc).__name__}: {exc}"
            continue
        name = getattr(module, "NAME", None)
        if isinstance(name, str) and callable(getattr(module, "run", None)):
            found[name] = module
    return found


def _lines(prefix: str, value: Any) -> list[str]:
    if isinstance(value, dict):
        if set(value) >= {"median_ms", "p95_ms"}:
            extra = f", cpu {value['cpu_median_ms']:.2f} ms" if "cpu_median_ms" in value else ""
            extra += f" (n={value['n']})" if "n" in value else ""
            return [f"{prefix}: median {value['median_ms']:.2f} ms, p95 {value['p95_ms']:.2f} ms"
                    f"{extra}"]
        out: list[str] = []
        for key, sub in value.items():
            out += _lines(f"{prefix}.{key}" if prefix else str(key), sub)
        return out
    return [f"{prefix}: {value}"]


@click.command()
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--only", "only", default=None, metavar="NAME", help="Run one benchmark.")
@click.option("--quick", is_flag=True, help="Fewer repetitions (a smoke run).")
def bench(as_json: bool, only: str | None, quick: bool) -> None:
    """Run the benchmarks in bench/ and report medians, p95 and same-run ratios."""
    modules = discover()
    if only is not None:
        if only not in modules:
            raise InputError("--only", only, "one of " + ", ".join(sorted(modules)))
        modules = {only: modules[only]}
    results: dict[str, Any] = {}
    failed = False
    for name, module in modules.items():
        if isinstance(module, str):
            results[name] = {"error": module}
            failed = True
            continue
        if not as_json:
            click.echo(f"running {name}{' (quick)' if quick else ''} ...", err=True)
        try:
            results[name] = module.run(quick)
        except Exception as exc:  # noqa: BLE001 (one broken benchmark must not hide the rest)
            results[name] = {"error": f"{type(exc).__name__}: {exc}"}
            failed = True
    if as_json:
        click.echo(json.dumps(results, indent=1))
    else:
        for name, result in results.items():
            click.echo(f"== {name}")
            for line in _lines("", result):
                click.echo(f"  {line}")
    if failed:
        sys.exit(1)  # not click Exit: the root runs click with standalone_mode=False
