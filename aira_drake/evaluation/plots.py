"""Plots of one episode from its logs (matplotlib, headless Agg backend)."""

import numpy as np

from aira_drake import frames


def plot_episode(logs: dict, result, phase_names, reading_labels, out_path,
                 station=None) -> None:
    """Top view and height of the trajectory, and the photodiode readings with phases.

    logs: {"log_drone_state": (t, x (13, T)), "log_readings": (t, (N, T)),
           "log_phase": (t, (1, T)), ...} as systems.run.episode_runner.episode_logs returns.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_x, x = logs["log_drone_state"]
    t_r, readings = logs["log_readings"]
    t_p, phase = logs["log_phase"]
    p = x[frames.POSITION]
    fig, (ax_top, ax_z, ax_r) = plt.subplots(1, 3, figsize=(15, 4.5))

    ax_top.plot(p[0], p[1], "-", color="tab:blue", label="flown path")
    ax_top.plot(p[0, 0], p[1, 0], "o", color="tab:green", label="start")
    ax_top.plot(p[0, -1], p[1, -1], "x", color="tab:red", label="end")
    if station is not None:
        sx, sy = station.pad_size
        cx, cy = station.position[:2]
        ax_top.add_patch(plt.Rectangle((cx - sx / 2, cy - sy / 2), sx, sy, fill=False,
                                       color="k", label="pad"))
    ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.set_xlabel("x [m]")
    ax_top.set_ylabel("y [m]")
    ax_top.set_title(f"{result.rig}: {result.outcome}")
    ax_top.legend(loc="best", fontsize=8)

    ax_z.plot(t_x, p[2], color="tab:blue")
    ax_z.set_xlabel("t [s]")
    ax_z.set_ylabel("z [m]")
    ax_z.set_title("height")

    for i, label in enumerate(reading_labels):
        ax_r.semilogy(t_r, np.maximum(readings[i], 1e-4), label=label)
    _shade_phases(ax_r, t_p, phase[0].astype(int), phase_names)
    ax_r.set_xlabel("t [s]")
    ax_r.set_ylabel("reading [V]")
    ax_r.set_title("photodiode readings (shading: guidance phase)")
    ax_r.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)
    plt.close(fig)


def _shade_phases(ax, t, phase, phase_names):
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10")
    starts = np.r_[0, np.flatnonzero(np.diff(phase)) + 1]
    ends = np.r_[starts[1:], len(phase) - 1]
    seen = set()
    for s, e in zip(starts, ends):
        k = phase[s]
        ax.axvspan(t[s], t[e], color=cmap(k % 10), alpha=0.12,
                   label=None if k in seen else phase_names[k])
        seen.add(k)
