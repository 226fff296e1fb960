"""One evaluation directory's trial files as one small JSON-lines file, for docs/results/: each
trial as recorded, but the estimates' node arrays (the bulk: 20 x 3 floats each) dropped, so
the tables of docs/results.md can be rebuilt without running again
(executive.evaluation.summary.summarize reads these fields).

    python docs/results/compact_trials.py EVAL_DIR docs/results/NAME.jsonl
"""

from __future__ import annotations

import json
import pathlib
import sys


def compact(trial: dict[str, object]) -> dict[str, object]:
    out = dict(trial)
    ests = out.get("estimates")
    if isinstance(ests, list):
        out["estimates"] = [{k: v for k, v in e.items() if k != "nodes_m"}
                            for e in ests if isinstance(e, dict)]
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    src, dst = pathlib.Path(argv[0]), pathlib.Path(argv[1])
    files = sorted((src / "trials").glob("*.json"))
    lines = [json.dumps(compact(json.loads(f.read_text())), sort_keys=True) for f in files]
    dst.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"{len(lines)} trials -> {dst}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
