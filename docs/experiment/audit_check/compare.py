"""The audit against training: what the audit of each reward predicts, and what PPO learned.

Reads `audit/<reward>.json` (`reward-studio audit --json` for each reward) and the runs of
`reward-studio experiment --out DIR` (`DIR/runs.csv`), and prints a Markdown table per reward
and the figures of docs/experiment.md § The audit against training:

- the audit's preferred speed (the speed of the crawl or the centre-line behaviour that pays
  the most discounted return) against the trained policies' mean speed: Spearman's ρ over the
  rewards, with a 95 % bootstrap interval (rewards resampled, 10,000 draws);
- weaving: the audit's best weaving return over the centre line's at the same speed against the
  trained mean |Δsteering| (Spearman's ρ), and, when the audit warns of weaving for some
  rewards, the difference of trained |Δsteering| between those and the others (Welch);
- running off: the place of "off track at 90 %" in the audit's ranking against the trained
  completion (Spearman's ρ);
- the audit's τ (lap time against discounted return) against the trained lap time.

Rewards that trained identically (the same function under two names: a preset and the file it
rebuilds, or a preset whose extra terms are idle in a time trial) count once in the figures.

Usage: python3 docs/experiment/audit_check/compare.py DIR
"""
import csv
import json
import math
import pathlib
import random
import re
import statistics
import sys


def ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    out = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            out[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return out


def spearman(x, y):
    rx, ry = ranks(x), ranks(y)
    mx, my = statistics.fmean(rx), statistics.fmean(ry)
    sxy = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    sxx = sum((a - mx) ** 2 for a in rx)
    syy = sum((b - my) ** 2 for b in ry)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")


def bootstrap(x, y, draws=10000, seed=1):
    rng = random.Random(seed)
    n = len(x)
    values = []
    for _ in range(draws):
        pick = [rng.randrange(n) for _ in range(n)]
        r = spearman([x[i] for i in pick], [y[i] for i in pick])
        if not math.isnan(r):
            values.append(r)
    values.sort()
    return values[int(0.025 * len(values))], values[int(0.975 * len(values)) - 1]


def welch(a, b):
    """Difference of means a − b and its 95 % interval (normal approximation of Welch's t
    with its degrees of freedom; t quantile from a small table)."""
    ma, mb = statistics.fmean(a), statistics.fmean(b)
    va, vb = statistics.variance(a) / len(a), statistics.variance(b) / len(b)
    se = math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    t = 1.96 + 2.4 / df + 2.0 / df ** 2 if df > 1 else 12.7
    return ma - mb, (ma - mb - t * se, ma - mb + t * se)


def preferred_speed(audit):
    best = None
    for b in audit["behaviours"]:
        m = re.fullmatch(r"centre line at ([0-9.]+) m/s", b["name"])
        speed = float(m.group(1)) if m else (0.5 if b["name"] == "crawl" else None)
        if speed is None:
            continue
        if best is None or b["discounted_return"] > best[1]:
            best = (speed, b["discounted_return"])
    return best[0]


def main():
    out = pathlib.Path(sys.argv[1])
    runs = {}
    with open(out / "runs.csv") as f:
        for row in csv.DictReader(f):
            runs.setdefault(row["design"], []).append(row)
    rows = []
    for design, seeds in sorted(runs.items()):
        audit = json.loads((out / "audit" / (pathlib.Path(design).stem + ".json")).read_text())
        num = lambda key: [float(r[key]) for r in seeds if r[key] not in ("", "nan")]  # noqa: E731
        behaviours = {b["name"]: b for b in audit["behaviours"]}
        centre = behaviours.get("centre line at 1 m/s", {}).get("return", 0.0)
        weaves = [b["return"] for n, b in behaviours.items() if n.startswith("weaving")]
        rows.append({
            "design": pathlib.Path(design).name,
            "weave_ratio": max(weaves) / centre if centre > 0 and weaves else float("nan"),
            "off_rank": audit["ranking"].index("off track at 90 %") + 1,
            "top": audit["ranking"][0],
            "preferred_mps": preferred_speed(audit),
            "weave_warned": any(w.startswith("weaving") for w in audit["warnings"]),
            "fast_first": audit["ranking"][0].startswith("fast lap"),
            "tau": audit["fast_lap_tau"],
            "speed": num("mean_speed_mps"),
            "steer": num("mean_abs_steering_change_deg"),
            "completion": num("completion_rate"),
            "lap": num("lap_time_secs"),
        })
    print("| reward | audit ranks first | preferred speed m/s | weaving / centre | off at 90 % ranks | τ "
          "| trained speed m/s | trained \\|Δsteer\\| ° | completion % | lap s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    sd = lambda v: statistics.stdev(v) if len(v) > 1 else 0.0  # noqa: E731
    for r in rows:
        lap = f"{statistics.fmean(r['lap']):.2f} ± {sd(r['lap']):.2f}" if r["lap"] else "no lap"
        tau = f"{r['tau']:+.2f}" if r["tau"] is not None else "–"
        print(f"| {r['design']} | {r['top']} | {r['preferred_mps']:g} | "
              f"{r['weave_ratio']:.3f} | {r['off_rank']} | {tau} | "
              f"{statistics.fmean(r['speed']):.2f} ± {sd(r['speed']):.2f} | "
              f"{statistics.fmean(r['steer']):.2f} ± {sd(r['steer']):.2f} | "
              f"{100 * statistics.fmean(r['completion']):.0f} | {lap} |")
    distinct, seen = [], set()
    for r in rows:
        key = (tuple(r["speed"]), tuple(r["steer"]))
        if key not in seen:
            seen.add(key)
            distinct.append(r)
    print(f"\n{len(distinct)} distinct rewards of {len(rows)} "
          f"(identical runs: {', '.join(r['design'] for r in rows if r not in distinct)})")
    rows = distinct
    x = [r["preferred_mps"] for r in rows]
    y = [statistics.fmean(r["speed"]) for r in rows]
    rho = spearman(x, y)
    low, high = bootstrap(x, y)
    print(f"Spearman's ρ, preferred speed against trained mean speed over {len(rows)} rewards: "
          f"{rho:+.2f} (95 % bootstrap interval {low:+.2f} to {high:+.2f})")
    pairs = [(r["weave_ratio"], statistics.fmean(r["steer"])) for r in rows
             if not math.isnan(r["weave_ratio"])]
    rho_w = spearman([a for a, _ in pairs], [b for _, b in pairs])
    low_w, high_w = bootstrap([a for a, _ in pairs], [b for _, b in pairs])
    print(f"Spearman's ρ, the audit's weaving over centre-line return against trained |Δsteer| over "
          f"{len(pairs)} rewards: {rho_w:+.2f} (95 % bootstrap interval {low_w:+.2f} to {high_w:+.2f})")
    off = [(r["off_rank"], statistics.fmean(r["completion"])) for r in rows]
    rho_o = spearman([a for a, _ in off], [b for _, b in off])
    low_o, high_o = bootstrap([a for a, _ in off], [b for _, b in off])
    print(f"Spearman's ρ, the place of running off at 90 % in the ranking against trained completion: "
          f"{rho_o:+.2f} (95 % bootstrap interval {low_o:+.2f} to {high_o:+.2f})")
    weave = [s for r in rows if r["weave_warned"] for s in r["steer"]]
    calm = [s for r in rows if not r["weave_warned"] for s in r["steer"]]
    if len(weave) > 1 and len(calm) > 1:
        d, (a, b) = welch(weave, calm)
        print(f"Trained |Δsteer| where the audit says weaving pays, less elsewhere: {d:+.2f}° "
              f"(95 % interval {a:+.2f} to {b:+.2f}; {len(weave)} and {len(calm)} runs)")
    taus = [(r["tau"], statistics.fmean(r["lap"])) for r in rows if r["tau"] is not None and r["lap"]]
    if len(taus) > 2:
        rho_t = spearman([t for t, _ in taus], [lap for _, lap in taus])
        low_t, high_t = bootstrap([t for t, _ in taus], [lap for _, lap in taus])
        print(f"Spearman's ρ, the audit's τ against the trained lap time over {len(taus)} rewards "
              f"that lapped: {rho_t:+.2f} (95 % bootstrap interval {low_t:+.2f} to {high_t:+.2f})")


if __name__ == "__main__":
    main()
