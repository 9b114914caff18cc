"""matplotlib figures of a response (the ``plot`` extra)."""

from __future__ import annotations

from typing import Any, Optional


def plot_response(response: Any, path: Optional[str] = None, window: Optional[float] = 10.0) -> Any:
    try:
        import matplotlib

        if path is not None:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the extra
        raise ImportError('plotting needs matplotlib: pip install matplotlib (or install this package with pip install "./python[plot]" from the repository)') from e
    t = response.t
    error = response.error
    eta = response.prescribed_funnel
    rho = response.funnel
    torque = response.torque
    limit = response.torque_limit
    from . import CONTROLLER_COLORS, WHEEL_COLORS

    # The controller's colour of the Rust figures; its own funnel dotted in
    # dark grey, apart from its error and from the prescribed funnel (dashed).
    color = CONTROLLER_COLORS.get(response.controller, "C0")
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    names = ["e1 = x - x_d (m)", "e2 = y - y_d (m)", "e3 = theta - theta_d (rad)"]
    for i, ax in enumerate(axes[:3]):
        ax.plot(t, error[:, i], label="error ({})".format(response.controller), color=color)
        ax.plot(t, eta[:, i], "k--", lw=1, label="prescribed funnel eta")
        ax.plot(t, -eta[:, i], "k--", lw=1)
        if rho is not None and (rho[:, i] > eta[:, i]).any():
            ax.plot(t, rho[:, i], color="0.35", ls=":", lw=2, label="its own funnel rho")
            ax.plot(t, -rho[:, i], color="0.35", ls=":", lw=2)
        extent = max(float(abs(error[:, i]).max()), 1e-9) * 1.5
        ax.set_ylim(-extent, extent)
        ax.set_ylabel(names[i])
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    ax = axes[3]
    for w in range(4):
        ax.plot(t, torque[:, w], lw=1, color=WHEEL_COLORS[w], label="tau{}".format(w + 1))
    ax.axhline(limit, color="grey", ls="--", lw=1, label="limit")
    ax.axhline(-limit, color="grey", ls="--", lw=1)
    ax.set_ylim(-1.4 * limit, 1.4 * limit)
    ax.set_ylabel("wheel torque (N m)")
    ax.set_xlabel("t (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8, ncol=5)
    if window is not None:
        ax.set_xlim(float(t[0]), min(float(t[-1]), float(t[0]) + window))
    fig.suptitle("{} on {}".format(response.controller.upper(), response.scenario))
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
