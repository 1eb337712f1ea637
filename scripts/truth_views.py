#!/usr/bin/env python3
"""What a perfect state is worth to the learner, and which part of it the camera cannot give.

The true-state learner (``state="truth"``) learns on the world's true state in the learner's
frame: the ball's position and velocity, the goal's position and the learner's heading, the
other robot's pose and speed. ``learn.truth_view`` hides an object's true block as its camera
would: ``"in_view"`` (zeros and flag 0 out of view: perfect current features) or ``"held"``
(the last value seen, flag 0.5, while out of view: perfect features with a perfect memory).

This runs the shooting task of the anticipation setting (``configs/table2_anticipation.json``,
or with ``--setting default`` the default task) on the protocol's tuning seeds 101-104, each view with the same grid of tile resolutions as the
protocol's choice (3, 4, 6, 8 tiles, 8 tilings), the built-in learning budget, and prints each
view's best mean, as ``docs/experiments.md`` quotes it. Results go to ``--out`` (a second call
runs only what is missing); runs are those of ``table2`` with the same settings.

Usage: .venv/bin/python scripts/truth_views.py [--setting anticipation|default]
    [--out results/truth_views] [--workers N]
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import defaultdict
from typing import Any

import cvasoccer.experiments as ex

ANTICIPATION = {"kick_speed": [0.55, 0.8], "gap_start": [10, 20], "gap_length": [30, 50]}
SEEDS = range(101, 105)
TILES = (3, 4, 6, 8)

#: Each view: what the learner is told of each object ("always" unless named).
VIEWS: dict[str, dict[str, str]] = {
    "everything, always": {},
    "ball in view, goal and passer always": {"ball": "in_view"},
    "ball held, goal and passer always": {"ball": "held"},
    "ball and goal in view, passer always": {"ball": "in_view", "goal": "in_view"},
    "ball and passer in view, goal always": {"ball": "in_view", "robot": "in_view"},
    "everything in view (perfect current features)": {
        "ball": "in_view",
        "goal": "in_view",
        "robot": "in_view",
    },
    "everything held (perfect current features, perfect memory)": {
        "ball": "held",
        "goal": "held",
        "robot": "held",
    },
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--setting", choices=("anticipation", "default"), default="anticipation")
    parser.add_argument("--out", default=None, help="default: results/truth_views_<setting>")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    grid: list[dict[str, Any]] = [
        {"learn.truth_view": view, "learn.quantizer": {"Tiles": {"tiles_per_dim": tiles}}}
        for view in VIEWS.values()
        for tiles in TILES
    ]
    config: ex.RunConfig = {"shoot": ANTICIPATION} if args.setting == "anticipation" else {}
    rows = ex.sweep(
        grid,
        SEEDS,
        args.out or f"results/truth_views_{args.setting}",
        task="shoot",
        state="truth",
        config=config,
        max_workers=args.workers,
    )
    rates: dict[tuple[str, int], list[float]] = defaultdict(list)
    for row in rows:
        point = json.dumps(row["learn.truth_view"], sort_keys=True)
        tiles = row["learn.quantizer"]["Tiles"]["tiles_per_dim"]
        rates[(point, tiles)].append(100.0 * row["success_rate"])
    print("| what the learner is told | " + " | ".join(f"{t} tiles" for t in TILES) + " | best |")
    print("|---|" + "---|" * (len(TILES) + 1))
    for name, view in VIEWS.items():
        key = json.dumps(view, sort_keys=True)
        cells = [statistics.fmean(rates[(key, t)]) for t in TILES]
        best = max(range(len(TILES)), key=lambda i: cells[i])
        sd = statistics.stdev(rates[(key, TILES[best])])
        shown = " | ".join(f"{c:.1f}" for c in cells)
        print(f"| {name} | {shown} | {cells[best]:.1f} ± {sd:.1f} ({TILES[best]}) |")


if __name__ == "__main__":
    main()
