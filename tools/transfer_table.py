"""Tabulate ``swarm2d transfer`` results of several runs against the issue-13 criterion.

Reads ``RUN/transfer/transfer.csv`` (per-trial scores, columns ``trial, backend, <tasks...>, combined``)
of every run given and prints, per run and per task, the median on the reference backend (the first in
the file, numba2d) and on each other backend with the kept fraction ``median(other) / median(ref)``
(and the same for means, since a median of 0 makes the ratio undefined), then the same pooled over all
runs of one config (all trials of all seeds together). Criterion (issue 13 point 5): kept >= 90 % on
pymunk2d and >= 80 % on pybullet3d.

Usage: ``python tools/transfer_table.py /tmp/transfer/qts_1 /tmp/transfer/qts_2 ...``
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict

import numpy as np

TARGET = {"pymunk2d": 0.9, "pybullet3d": 0.8}


def load(run: str):
    with open(f"{run}/transfer/transfer.csv", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    tasks = head[2:]
    data: dict[str, list] = defaultdict(list)
    for r in body:
        data[r[1]].append([float(v) for v in r[2:]])
    return tasks, {b: np.array(v) for b, v in data.items()}


def ratio(a: float, b: float) -> str:
    return f"{a / b * 100:6.0f}%" if b > 0 else "   n/a"


def table(label: str, tasks, data) -> None:
    backends = list(data)
    ref = backends[0]
    print(f"\n{label}  ({len(data[ref])} trials)")
    print(f"{'task':<11}" + "".join(f"{b + ' med':>15}" for b in backends)
          + "".join(f"{'kept ' + b[:7]:>15}" for b in backends[1:])
          + "".join(f"{b + ' mean':>16}" for b in backends)
          + "".join(f"{'mean kept ' + b[:7]:>19}" for b in backends[1:]))
    for k, t in enumerate(tasks):
        med = {b: float(np.median(data[b][:, k])) for b in backends}
        mean = {b: float(np.mean(data[b][:, k])) for b in backends}
        line = f"{t:<11}" + "".join(f"{med[b]:>15.4f}" for b in backends)
        for b in backends[1:]:
            r = ratio(med[b], med[ref])
            ok = "" if med[ref] <= 0 else (" ok" if med[b] >= TARGET.get(b, 0) * med[ref] else " NO")
            line += f"{r + ok:>15}"
        line += "".join(f"{mean[b]:>16.4f}" for b in backends)
        for b in backends[1:]:
            ok = " ok" if mean[b] >= TARGET.get(b, 0) * mean[ref] else " NO"
            line += f"{ratio(mean[b], mean[ref]) + ok:>19}"
        print(line)


def main(runs) -> None:
    pooled: dict[str, tuple] = {}
    for run in runs:
        try:
            tasks, data = load(run)
        except FileNotFoundError:
            print(f"\n{run}: no transfer.csv (not finished)")
            continue
        table(run, tasks, data)
        key = run.rstrip("/").split("/")[-1].rsplit("_", 1)[0]
        if key in pooled:
            pooled[key] = (tasks, {b: np.vstack([pooled[key][1][b], data[b]]) for b in data})
        else:
            pooled[key] = (tasks, data)
    for key, (tasks, data) in pooled.items():
        table(f"{key}: all seeds pooled", tasks, data)


if __name__ == "__main__":
    main(sys.argv[1:])
