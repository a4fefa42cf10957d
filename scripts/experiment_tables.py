#!/usr/bin/env python3
"""Markdown tables for docs/experiment.md from `reward-studio experiment --out DIR` folders.

    python3 scripts/experiment_tables.py docs/experiment/sweep/*_ppo docs/experiment/sweep/*_cem
    python3 scripts/experiment_tables.py --compare BEFORE_DIR AFTER_DIR

For each folder (one track, one trainer, a sweep of one knob over two designs): one row per
swept value with each design's completion, lap time and mean |Δsteering| on curves and on
straights (mean ± sample sd over seeds, computed here from runs.csv), and the difference of the
second design from the first on curves with its 95 % Welch interval and the seeds that would
resolve it (from differences.csv, as the CLI computed them).

With --compare, one row per design of two runs of the same sweep (say before and after a change
of the trainer's numerics): completion, lap time and |Δsteering| on curves, before → after,
with the 95 % Welch interval of after − before where the two differ (bold where it leaves out
0).
"""

import csv
import math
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


def t_quantile(p, df):
    """The p quantile of Student's t with df degrees of freedom (bisection on its CDF, the
    density integrated by Simpson's rule)."""
    c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)

    def cdf(t):
        n = 2000
        h = t / n
        f = lambda x: c * (1 + x * x / df) ** (-(df + 1) / 2)
        total = f(0) + f(t) + sum((4 if i % 2 else 2) * f(i * h) for i in range(1, n))
        return 0.5 + total * h / 3

    lo, hi = 0.0, 50.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if cdf(mid) < p else (lo, mid)
    return (lo + hi) / 2


def welch(before, after):
    """after − before and its 95 % Welch interval, or None where both are constant."""
    (n1, n2) = (len(before), len(after))
    if n1 < 2 or n2 < 2:
        return None
    v1, v2 = statistics.variance(before) / n1, statistics.variance(after) / n2
    d = statistics.fmean(after) - statistics.fmean(before)
    if v1 + v2 == 0:
        return None
    df = (v1 + v2) ** 2 / (v1 * v1 / (n1 - 1) + v2 * v2 / (n2 - 1))
    half = t_quantile(0.975, df) * math.sqrt(v1 + v2)
    return d, d - half, d + half


def compare(before_dir, after_dir):
    load = lambda folder: list(csv.DictReader(open(folder / "runs.csv", encoding="utf-8")))
    before, after = load(before_dir), load(after_dir)
    designs = []
    for r in before:
        if r["design"] not in designs:
            designs.append(r["design"])
    metrics = [
        ("completion_rate", 100.0, 1),
        ("lap_time_secs", 1.0, 2),
        ("curves_mean_abs_steering_change_deg", 1.0, 3),
    ]
    out = [
        "| design | completion % before → after | lap s before → after [95 % of the difference]"
        " | \\|Δsteer\\| ° curves before → after [95 %] |",
        "|---|---|---|---|",
    ]
    for design in designs:
        row = [design]
        for key, scale, digits in metrics:
            values = lambda runs: [
                float(r[key]) * scale for r in runs if r["design"] == design and r[key] != ""
            ]
            b, a = values(before), values(after)
            if not b or not a:
                row.append("-")
                continue
            cell = f"{statistics.fmean(b):.{digits}f} → {statistics.fmean(a):.{digits}f}"
            w = welch(b, a)
            if w is not None:
                d, lo, hi = w
                cell += f" [{lo:+.{digits}f}, {hi:+.{digits}f}]"
                if lo > 0 or hi < 0:
                    cell = f"**{cell}**"
            row.append(cell)
        out.append("| " + " | ".join(row) + " |")
    return "\n".join(out)


def main():
    if sys.argv[1:2] == ["--compare"]:
        print(compare(Path(sys.argv[2]), Path(sys.argv[3])))
        return
    for folder in sys.argv[1:]:
        print(table(Path(folder)))
        print()


if __name__ == "__main__":
    main()
