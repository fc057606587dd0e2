#!/usr/bin/env python3
"""Event/soft E_d ratio per cell from study tables (cells.csv of `millsim compare`).

Usage: scripts/engine_ratio.py SOFT_CELLS.csv EVENT_CELLS.csv [OLD_EVENT_CELLS.csv] [--min-balls N]

Cells are matched by reading, diameter, ball mass, powder mass and seed; the soft rows come from
the first file, the event rows from the second (and, if given, the third for an "old" column).
Prints a Markdown table with the ratio and whether it is within 10 % for cells with at least N
balls (default 20), then a line per reading with the worst ratio and the event wall-time sum.
"""
import csv
import sys


def rows(path, engine):
    with open(path, newline="") as f:
        out = {}
        for r in csv.DictReader(f):
            if r["engine"] != engine:
                continue
            # The study's nominal load names the cell (ball_mass_g is the balls placed since
            # nominal_ball_mass_g was added).
            load = r.get("nominal_ball_mass_g", r["ball_mass_g"])
            key = (r["reading"], float(r["diameter_mm"]), float(load), float(r["powder_mass_g"]), r["seed"])
            out[key] = r
        return out


def main(argv):
    min_balls = 20
    if "--min-balls" in argv:
        k = argv.index("--min-balls")
        min_balls = int(argv[k + 1])
        del argv[k:k + 2]
    if len(argv) not in (3, 4):
        sys.exit(__doc__)
    soft, event = rows(argv[1], "soft"), rows(argv[2], "event")
    old = rows(argv[3], "event") if len(argv) == 4 else {}
    missing = sorted(set(event) - set(soft))
    if missing:
        sys.exit(f"engine_ratio: {len(missing)} event cells have no soft cell, e.g. {missing[0]}")
    head = "| reading | d mm | nominal m_b g | balls | soft E_d W | event E_d W | event/soft |"
    if old:
        head += " before |"
    print(head + " within 10 % |")
    print("|" + "---|" * (head.count("|") - 1 + 1))
    worst = {}
    for key in sorted(event):
        s, e = soft[key], event[key]
        n = int(e["n_balls"])
        ratio = float(e["E_d_W"]) / float(s["E_d_W"])
        counted = n >= min_balls
        ok = abs(ratio - 1) <= 0.10
        line = f"| {key[0]} | {key[1]:g} | {key[2]:g} | {n} | {float(s['E_d_W']):.4g} | {float(e['E_d_W']):.4g} | {ratio:.3f} |"
        if old:
            o = old.get(key)
            line += f" {float(o['E_d_W']) / float(s['E_d_W']):.3f} |" if o else " — |"
        line += (" yes |" if ok else " **no** |") if counted else f" (< {min_balls} balls) |"
        print(line)
        if counted:
            w = worst.setdefault(key[0], [1.0, 0])
            if abs(ratio - 1) > abs(w[0] - 1):
                w[0] = ratio
            w[1] += 0 if ok else 1
    print()
    for reading, (ratio, fails) in worst.items():
        print(f"- {reading}: worst event/soft over cells with >= {min_balls} balls {ratio:.3f}, {fails} outside 10 %")


if __name__ == "__main__":
    main(sys.argv)
