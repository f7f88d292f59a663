"""Per source and planner: runs, successes, runs with a collision and the three collision kinds.

The realism campaigns' tables and the sweep figure (docs/performance.md, "Realism")::

    .venv/bin/python benchmarks/realism_table.py realism-ablation.sqlite
    .venv/bin/python benchmarks/realism_table.py realism-sweep.sqlite --plot docs/realism-sweep.png

``--plot`` reads sources named ``level-0``, ``latency-X`` and ``pose-X`` (the sweep's) and
draws success and collision rate against the level, one line per planner.
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from pathlib import Path

from fuzzydwa.bench.db import ResultsDB


def table(db_path: Path) -> dict[tuple[str, str], dict[str, float]]:
    """``(source, planner) -> counts`` over the ok runs."""
    out: dict[tuple[str, str], dict[str, float]] = defaultdict(lambda: defaultdict(float))
    with ResultsDB(db_path) as db:
        for r in db.records():
            if r.status != "ok":
                continue
            m = r.metrics
            row = out[(r.source, r.planner)]
            row["runs"] += 1
            row["success"] += bool(m.get("success"))
            row["collided"] += int(m.get("collisions", 0)) > 0
            for k in ("static", "moving", "while_stopped"):
                row[k] += int(m.get(f"collisions_{k}", 0))
            for k in ("track_vel_rmse_mps", "pose_error_rmse_m", "watchdog_time_s"):
                if k in m:
                    row[k] += float(m[k])
                    row[f"n_{k}"] += 1
            if m.get("barn_score") is not None:
                row["barn_score"] += float(m["barn_score"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("db", type=Path)
    ap.add_argument("--plot", type=Path, default=None)
    args = ap.parse_args()
    rows = table(args.db)
    print("| source | planner | runs | success | runs with a collision | static | moving | "
          "while stopped | track v RMSE | BARN score |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (src, pl), r in rows.items():
        n = r["runs"]
        tv = (f"{r['track_vel_rmse_mps'] / r['n_track_vel_rmse_mps']:.2f}"
              if r.get("n_track_vel_rmse_mps") else "-")
        score = f"{r['barn_score'] / n:.3f}" if r.get("barn_score") else "-"
        print(f"| {src} | {pl} | {n:.0f} | {r['success'] / n:.3f} | {r['collided']:.0f} "
              f"({100 * r['collided'] / n:.1f} %) | {r['static']:.0f} | {r['moving']:.0f} | "
              f"{r['while_stopped']:.0f} | {tv} | {score} |")
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        planners = sorted({pl for _, pl in rows})
        for ax, kind, unit in ((axes[0], "latency", "latency (s)"),
                               (axes[1], "pose", "pose noise sigma (m)")):
            for pl in planners:
                pts = []
                for (src, p), r in rows.items():
                    if p != pl:
                        continue
                    m = re.match(rf"^{kind}-([\d.]+)$", src)
                    level = 0.0 if src == "level-0" else (float(m.group(1)) if m else None)
                    if level is not None:
                        pts.append((level, r["success"] / r["runs"], r["collided"] / r["runs"]))
                pts.sort()
                if not pts:
                    continue
                xs = [p[0] for p in pts]
                ax.plot(xs, [p[1] for p in pts], "o-", label=f"{pl}: success")
                ax.plot(xs, [p[2] for p in pts], "s--", label=f"{pl}: runs with a collision")
            ax.set_xlabel(unit)
            ax.set_ylim(0, 1)
            ax.grid(alpha=0.3)
            ax.set_title(f"fuzzy-dwa against {kind}")
        axes[0].set_ylabel("share of runs")
        axes[1].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
