"""What the synthesized noise looks like: statistics per split and view, and an example plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motionrnn.evaluation.metrics import l1_distance
from motionrnn.io.views import NoisySet
from motionrnn.markdown import pyplot, save_figure


def noise_statistics(data: NoisySet) -> dict[str, dict[str, float]]:
    """Per view: the empirical lost-tracking rate over the (frame, joint) cells of live views'
    valid frames, the mean drawn scales thB, thI, thL, the mean per-motion L1 distance to the
    ground truth (paper's Eq. 1, over valid frames), and the dead and dropped fractions."""
    stats = {}
    for index, view in enumerate(("a", "b")):
        views = [pair[index] for pair in data.views]
        live = [v for v in views if not v.dead]
        lost_cells = sum(int(v.lost[v.valid].sum()) for v in live)
        cells = sum(int(v.valid.sum()) * v.lost.shape[1] for v in live)
        stats[view] = {
            "motions": len(views),
            "lost_rate": lost_cells / cells if cells else float("nan"),
            "mean_theta_bias": float(np.mean([v.scales["bias"] for v in views])),
            "mean_theta_imprecision": float(np.mean([v.scales["imprecision"] for v in views])),
            "mean_theta_lost": float(np.mean([v.scales["lost"] for v in views])),
            "mean_l1": float(np.nanmean([l1_distance(v.rotations, c, v.valid) for v, c in zip(views, data.clean)])),
            "dead_fraction": float(np.mean([v.dead for v in views])),
            "dropped_frame_rate": float(np.mean(np.concatenate([~v.valid for v in views]))),
        }
    return stats


def plot_noise_example(data: NoisySet, path: str | Path, joint_names: list[str] | None = None) -> None:
    """One joint's four quaternion components over time: ground truth and both views, with the
    lost-tracking frames marked. Picks the motion and joint with the most lost frames."""
    plt = pyplot()
    live = [i for i, (a, b) in enumerate(data.views) if not a.dead and not b.dead] or list(range(len(data)))
    motion = max(live, key=lambda i: int(data.views[i][0].lost.sum() + data.views[i][1].lost.sum()))
    a, b = data.views[motion]
    joint = int(np.argmax(a.lost.sum(axis=0) + b.lost.sum(axis=0)))
    clean = data.clean[motion]
    frames = np.arange(len(clean))
    label = joint_names[joint] if joint_names else f"joint {joint}"
    fig, axes = plt.subplots(4, 1, figsize=(10, 8), sharex=True)
    for c, ax in enumerate(axes):
        ax.plot(frames, clean[:, joint, c], color="black", lw=1.5, label="ground truth")
        for view, name, color in ((a, "view A", "tab:blue"), (b, "view B", "tab:orange")):
            series = np.where(view.valid, view.rotations[:, joint, c], np.nan)
            ax.plot(frames, series, color=color, lw=0.8, alpha=0.8, label=name)
            lost = np.nonzero(view.lost[:, joint])[0]
            ax.scatter(lost, series[lost], color=color, marker="x", s=30, zorder=3,
                       label=f"{name} lost tracking" if c == 0 else None)
        ax.set_ylabel("wxyz"[c])
    axes[0].set_title(f"{data.names[motion]}, {label}: quaternion components")
    axes[0].legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1].set_xlabel("frame")
    fig.tight_layout()
    save_figure(fig, path)
