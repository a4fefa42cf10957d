#!/usr/bin/env python3
"""Markdown tables for docs/experiment.md from `reward-studio experiment --out DIR` folders.

    python3 scripts/experiment_tables.py docs/experiment/sweep/*_ppo docs/experiment/sweep/*_cem

For each folder (one track, one trainer, a sweep of one knob over two designs): one row per
swept value with each design's completion, lap time and mean |Δsteering| on curves and on
straights (mean ± sample sd over seeds, computed here from runs.csv), and the difference of the
second design from the first on curves with its 95 % Welch interval and the seeds that would
resolve it (from differences.csv, as the CLI computed them).
"""

import csv
import statistics
import sys
from pathlib import Path


def mean_sd(values, scale=1.0, digits=2):
    values = [v * scale for v in values]
    if not values:
        return "-"
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{statistics.fmean(values):.{digits}f} ± {sd:.{digits}f}"


def split_name(name):
    """('paper', '0.01') from 'paper k_per_deg=0.01'."""
    base, _, point = name.rpartition(" ")
    return base, point.split("=", 1)[1]


def table(folder):
    runs = list(csv.DictReader(open(folder / "runs.csv", encoding="utf-8")))
    diffs = list(csv.DictReader(open(folder / "differences.csv", encoding="utf-8")))
    first_line = (folder / "summary.txt").read_text(encoding="utf-8").splitlines()[0]
    by = {}
    for r in runs:
        base, value = split_name(r["design"])
        by.setdefault(value, {}).setdefault(base, []).append(r)
    designs = []
    for r in runs:
        base, _ = split_name(r["design"])
        if base not in designs:
            designs.append(base)
    a, b = designs[:2]
    out = [f"*{first_line}*", ""]
    head = ["k /°"]
    for d in (a, b):
        head += [f"{d}: completion %", "lap s", "\\|Δsteer\\| ° curves", "straights"]
    head += [f"curves: {b} − {a} [95 %]", "seeds to resolve"]
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + "---|" * len(head))
    for value in sorted(by, key=float):
        row = [value]
        for d in (a, b):
            rs = by[value].get(d, [])
            num = lambda key: [float(r[key]) for r in rs if r[key] != ""]
            row += [
                mean_sd(num("completion_rate"), 100.0, 1),
                mean_sd(num("lap_time_secs"), 1.0, 2),
                mean_sd(num("curves_mean_abs_steering_change_deg"), 1.0, 3),
                mean_sd(num("straights_mean_abs_steering_change_deg"), 1.0, 3),
            ]
        diff = next(
            (
                x
                for x in diffs
                if x["metric"] == "curves_mean_abs_steering_change_deg"
                and split_name(x["comparison"].split(" − ")[0])[1] == value
            ),
            None,
        )
        if diff is None:
            row += ["-", "-"]
        else:
            d, lo, hi = (float(diff[k]) for k in ("difference", "low_95", "high_95"))
            resolved = lo > 0 or hi < 0
            cell = f"{d:+.3f} [{lo:+.3f}, {hi:+.3f}]"
            row += [f"**{cell}**" if resolved else cell,
                    "resolved" if resolved else (diff["seeds_to_resolve"] or "> 10000")]
        out.append("| " + " | ".join(row) + " |")
    return "\n".join(out)


def main():
    for folder in sys.argv[1:]:
        print(table(Path(folder)))
        print()


if __name__ == "__main__":
    main()
