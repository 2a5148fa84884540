"""Tip displacement against rain rate: a parameter sweep from Python.

For each peak rain rate, the built-in `default` scene (a branch with six
leaves) is stepped for `--duration` simulated seconds next to a dry twin
(the same scene and seed without rain): the leaves sag under their own
weight in both, so what the rain does is the distance between a leaf's
apex in the wet world and in the dry one. The largest of these over the
frames and leaves, and the largest tip displacement from the rest pose
(summary.json's measure), are recorded per rate. The result goes to
`sweep.csv`, and to `sweep.png` if matplotlib is installed (`pip install
matplotlib`).

    python python/examples/sweep.py [--out DIR] [--rates 10,20,40,80,160] [--duration 2] [--seed 1]
"""

import argparse
import csv
from pathlib import Path

import numpy as np

import rainbough


def sweep(rates, duration, seed):
    rows = []
    for rate in rates:
        scene = rainbough.Scene.builtin("default")
        scene.rain.peak_rain_rate_mm_h = rate
        dry_scene = scene.copy()
        dry_scene.rain.enabled = False
        wet = rainbough.World(scene, seed=seed)
        dry = rainbough.World(dry_scene, seed=seed)
        frames = round(duration / wet.frame_dt)
        by_rain = np.zeros(wet.counts()["leaves"])
        from_rest = np.zeros_like(by_rain)
        for _ in range(frames):
            wet.step_frame()
            dry.step_frame()
            apart = np.linalg.norm(wet.leaf_apices() - dry.leaf_apices(), axis=1)
            by_rain = np.maximum(by_rain, apart)
            from_rest = np.maximum(from_rest, wet.leaf_tip_displacement())
        ledger = wet.ledger()
        rows.append(
            {
                "rain_rate_mm_h": rate,
                "max_tip_deflection_by_rain_m": float(by_rain.max()),
                "mean_tip_deflection_by_rain_m": float(by_rain.mean()),
                "max_tip_displacement_from_rest_m": float(from_rest.max()),
                "water_on_leaves_ml": (ledger["on_leaves"] + ledger["hanging"]) * 1e6,
                "impacts": wet.events()["impacts"],
            }
        )
        print(
            f"{rate:7.1f} mm/h: tips moved by the rain up to {by_rain.max() * 1e3:6.3f} mm "
            f"(mean over leaves {by_rain.mean() * 1e3:6.3f} mm), {rows[-1]['impacts']} impacts, "
            f"{rows[-1]['water_on_leaves_ml']:.3f} mL on the leaves at the end"
        )
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("sweep-out"))
    parser.add_argument("--rates", default="10,20,40,80,160", help="peak rain rates, mm/h, comma-separated")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds per rate")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rates = [float(r) for r in args.rates.split(",")]
    rows = sweep(rates, args.duration, args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "sweep.csv"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {path}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (pip install matplotlib): the CSV only")
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    x = [r["rain_rate_mm_h"] for r in rows]
    ax.plot(x, [r["max_tip_deflection_by_rain_m"] * 1e3 for r in rows], "o-", label="largest leaf")
    ax.plot(x, [r["mean_tip_deflection_by_rain_m"] * 1e3 for r in rows], "s--", label="mean over leaves")
    ax.set_xlabel("peak rain rate (mm/h)")
    ax.set_ylabel("largest tip deflection by the rain (mm)")
    ax.set_title(f"built-in default scene, {args.duration:g} s, seed {args.seed}")
    ax.legend()
    fig.tight_layout()
    png = args.out / "sweep.png"
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
