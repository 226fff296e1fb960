"""Fuzzing the real sim device process over Zenoh (devices/fuzz/driver.py): throughput and the
reply time of fuzzed queries (send to end of the query, up to 16 in flight), with the counts.
Quick: 1,000 messages; full: 10,000. Nothing here asserts;
tests/devices/test_fuzz_sim_endpoints.py does.
"""

from __future__ import annotations

from typing import Any

from devices.fuzz import cases as F
from devices.fuzz import driver as D
from executive.runtime.launch import start_sim

NAME = "fuzz"
SCENARIO = "seed=0,thickness=0.375in,layout=horizontal"


def run(quick: bool) -> dict[str, Any]:
    n = 1000 if quick else 10_000
    with start_sim(SCENARIO) as sim:
        report = D.run(sim.endpoint, F.iter_cases(n, seed=1, max_bytes=4 * 1024 * 1024),
                       sim.running)
    out = report.as_dict()
    return {"messages": out["sent"], "wall_s": out["wall_s"],
            "messages_per_s": round(out["sent"] / max(out["wall_s"], 1e-9), 1),
            "reply_median_ms": out["reply_ms"].get("median"),
            "reply_p95_ms": out["reply_ms"].get("p95"), "outcomes": out["outcomes"],
            "internal_kinds": out["internal_kinds"], "healthy_after": out["healthy_after"]}
