"""PNG figures of ``robocue workspace``: the wrist space and the head envelope."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from robot.motion.workspace import AXES, Envelope, WristSpace


def plot_workspace(out_dir: Path, space: WristSpace, everywhere: np.ndarray, rect,
                   envelope: Envelope, recommended: Envelope, budget: np.ndarray) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    deg = np.degrees
    paths = []
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    fraction = space.free.mean(axis=(2, 3))
    im = axes[0].imshow(fraction.T, origin="lower", aspect="auto",
                        extent=[deg(space.q2[0]), deg(space.q2[-1]), deg(space.q3[0]), deg(space.q3[-1])])
    fig.colorbar(im, ax=axes[0], label="free fraction of the q4/q5 grid")
    axes[0].set_xlabel("q2 [deg]")
    axes[0].set_ylabel("q3 [deg]")
    axes[0].set_title("collision-free wrist space over q2/q3")
    axes[1].imshow(everywhere.T, origin="lower", aspect="auto", cmap="Greens",
                   extent=[deg(space.q4[0]), deg(space.q4[-1]), deg(space.q5[0]), deg(space.q5[-1])])
    if rect is not None:
        q4, q5 = space.q4[rect[0]], space.q5[rect[1]]
        axes[1].add_patch(plt.Rectangle((deg(q4[0]), deg(q5[0])), deg(q4[-1] - q4[0]),
                                        deg(q5[-1] - q5[0]), fill=False, color="red", lw=2,
                                        label="largest rectangle"))
        axes[1].legend(loc="upper right")
    axes[1].set_xlabel("q4 [deg]")
    axes[1].set_ylabel("q5 [deg]")
    axes[1].set_title("q4/q5 free for every q2/q3 near neutral")
    fig.tight_layout()
    path = out_dir / "wrist-space.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    paths.append(path)

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    scale = np.array([1, 1, 1, 180 / math.pi, 180 / math.pi, 180 / math.pi])
    for ax, sl, unit in ((axes[0], slice(0, 3), "m"), (axes[1], slice(3, 6), "deg")):
        names = AXES[sl]
        x = np.arange(len(names))
        for offset, env, label in ((-0.2, envelope, "neutral"), (0.2, recommended, "recommended")):
            ax.bar(x + offset, (env.plus * scale)[sl], 0.35, label=f"{label} +")
            ax.bar(x + offset, -(env.minus * scale)[sl], 0.35, label=f"{label} -")
        for k in x:
            b = (budget * scale)[sl][k]
            ax.hlines([b, -b], k - 0.45, k + 0.45, colors="red", linestyles="--")
        ax.set_xticks(x, names)
        ax.set_ylabel(f"reach [{unit}]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("reachable head envelope (red: cueing budget)")
    fig.tight_layout()
    path = out_dir / "head-envelope.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    paths.append(path)
    return paths
