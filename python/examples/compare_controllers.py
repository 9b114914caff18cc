"""Runs the paper's three controllers on both paper scenarios, prints the
metrics table and saves a figure of the tracking errors.

    python python/examples/compare_controllers.py [--dt 1e-3] [--out compare.png]

(from the repository root; needs the `plot` extra: pip install "./python[plot]")
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import mecanum  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dt", type=float, default=1e-3, help="RK4 step, s (the files' own: 1e-4)")
    parser.add_argument("--out", default="compare.png", help="figure file")
    args = parser.parse_args()

    runs = []
    for name in ["paper-nominal", "paper-disturbed"]:
        scenario = mecanum.load_scenario(ROOT / "scenarios" / f"{name}.toml")
        scenario = scenario.with_overrides({"simulation.dt": args.dt})
        for controller in scenario.controllers:
            runs.append(mecanum.run(scenario, controller=controller))
    print(mecanum.metrics_table(runs))

    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for col, scenario in enumerate(["nominal", "disturbed"]):
        for r in (r for r in runs if r.scenario == scenario):
            for axis in range(3):
                axes[axis, col].semilogy(r.t, np.abs(r.error[:, axis]), label=r.controller.upper(), lw=1, color=mecanum.CONTROLLER_COLORS[r.controller])
        first = next(r for r in runs if r.scenario == scenario)
        for axis, name in enumerate(["|e1| (m)", "|e2| (m)", "|e3| (rad)"]):
            ax = axes[axis, col]
            ax.semilogy(first.t, first.prescribed_funnel[:, axis], "k--", lw=1, label="FXAFC-G funnel eta")
            ax.set_ylabel(name)
            ax.set_ylim(1e-12, 1e3)
            ax.grid(True, alpha=0.3)
        axes[0, col].set_title(f"scenario {scenario}")
        axes[2, col].set_xlabel("t (s)")
    axes[0, 1].legend(loc="upper right", fontsize=8)
    fig.suptitle("Tracking errors of the paper's controllers (log scale)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"saved {args.out}")


if __name__ == "__main__":
    main()
