"""The paper figures as pure plotting functions: rows (and light results) in, PNG out.

Each ``plot_*`` takes the episode rows of one experiment (dicts as
aira_drake.evaluation.results.load_results returns), the example trajectories
({"p": (3, T) m, "outcome": str, "rig": str, "scene": str}) and/or the light results
(aira_drake.evaluation.paper.light.light_results), writes one PNG with matplotlib's Agg
backend and returns its path. Nothing here simulates.
"""

import math
from pathlib import Path

import numpy as np

from aira_drake.evaluation.paper import metrics as pm

PAD_SIZE_M = (0.20, 0.25)  # the paper's glass sheet, drawn at the station
OUTCOME_COLORS = {"landed": "tab:green", "off_pad": "tab:orange", "timeout": "tab:gray",
                  "lost": "tab:purple", "crashed": "tab:red"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    _pyplot().close(fig)
    return path


def _pad(ax, center=(0.0, 0.0), color="k"):
    plt = _pyplot()
    sx, sy = PAD_SIZE_M
    ax.add_patch(plt.Rectangle((center[0] - sx / 2, center[1] - sy / 2), sx, sy,
                               fill=False, color=color, lw=1.0))


def _heat(ax, fig, rows, column, label, vmax=None):
    xs, ys, grid = pm.heat_map(rows, pm.touchdown_value(column))
    if len(xs) == 0:
        ax.text(0.5, 0.5, "no episodes", ha="center", transform=ax.transAxes)
        return
    dx = xs[1] - xs[0] if len(xs) > 1 else 0.1
    dy = ys[1] - ys[0] if len(ys) > 1 else 0.1
    ext = [xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2]
    cmap = _pyplot().get_cmap("viridis").with_extremes(bad="lightgray")  # no touchdown
    im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", extent=ext, cmap=cmap,
                   vmin=0.0, vmax=vmax, aspect="equal")
    fig.colorbar(im, ax=ax, label=label, shrink=0.8)
    ax.set_xlabel("start x (m)")
    ax.set_ylabel("start y (m)")


def _trajectories(ax, trajectories, center=(0.0, 0.0)):
    for tr in trajectories:
        p = np.asarray(tr["p"])
        color = OUTCOME_COLORS.get(str(tr["outcome"]), "k")
        ax.plot(p[0], p[1], "-", color=color, lw=1.0)
        ax.plot(p[0, 0], p[1, 0], "o", color=color, ms=3)
    _pad(ax, center)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _grouped_maps(groups: dict, trajectories: dict, path, title: str, extra_axis=None):
    plt = _pyplot()
    names = list(groups)
    ncols = len(names) + (1 if extra_axis else 0)
    fig, axes = plt.subplots(3, max(ncols, 1), figsize=(3.8 * max(ncols, 1), 10.5),
                             squeeze=False)
    err_max = max([r["landing_error_m"] * 100 for rows in groups.values() for r in rows
                   if pm.is_touchdown(r)] + [1.0])
    time_max = max([r["landing_time_s"] for rows in groups.values() for r in rows
                    if pm.is_touchdown(r)] + [1.0])
    for k, name in enumerate(names):
        rows = groups[name]
        cm_rows = [dict(r, landing_error_cm=None if r["landing_error_m"] is None
                        else 100 * r["landing_error_m"]) for r in rows]
        _heat(axes[0, k], fig, cm_rows, "landing_error_cm", "landing error (cm)", err_max)
        _heat(axes[1, k], fig, rows, "landing_time_s", "landing time (s)", time_max)
        n = len(rows)
        landed = sum(map(pm.is_success, rows))
        axes[0, k].set_title(f"{name}: {landed}/{n} on the pad", fontsize=9)
        axes[1, k].set_title(f"{name}: mean time "
                             f"{_fmt(pm.mean_landing_time_s(rows), 's')}", fontsize=9)
        _trajectories(axes[2, k], trajectories.get(name, []))
        axes[2, k].set_title(f"{name}: example trajectories", fontsize=9)
    if extra_axis:
        for ax in axes[:, -1]:
            ax.remove()
        extra_axis(fig.add_subplot(1, ncols, ncols))
    fig.suptitle(title + "  (gray cells: no touchdown; paths: green landed, orange "
                 "off pad, gray timeout, purple lost, red crashed)", fontsize=10)
    return _save(fig, path)


def _legend(ax, **kw):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, **kw)


def _fmt(value, unit, scale=1.0, digits=1):
    return "n/a" if value is None else f"{value * scale:.{digits}f} {unit}"


def plot_light_field_comparison(rows, trajectories, path):
    """Figure 1: landing error and time heat maps and example paths per light source."""
    groups = pm.group_by(rows, "light_source")
    return _grouped_maps(groups, trajectories, path,
                         "Light-field comparison, ArPD6 from one quadrant at 1.1 m")


def plot_num_pd(rows, trajectories, path):
    """Figure 2: heat maps, paths and landing-time distributions per number of PDs."""
    groups = pm.group_by(rows, "rig")
    order = sorted(groups, key=lambda name: int("".join(c for c in name if c.isdigit()) or 0))
    groups = {name: groups[name] for name in order}

    def distributions(ax):
        data = [[r["landing_time_s"] for r in groups[n] if pm.is_touchdown(r)] or [np.nan]
                for n in order]
        ax.boxplot(data, showmeans=True)
        ax.set_xticks(range(1, len(order) + 1), order)
        ax.set_ylabel("landing time (s)")
        ax.set_title("landing-time distributions", fontsize=9)
        ax.grid(alpha=0.3)

    return _grouped_maps(groups, trajectories, path,
                         "Number of photodiodes (bulb, 1.1 m)", extra_axis=distributions)


def plot_tilt_sweep(light, path):
    """Figure 3: reading against PD tilt at several distances, and the best tilt."""
    plt = _pyplot()
    t = light["tilt"]
    fig, (ax, ax_n, ax_b) = plt.subplots(1, 3, figsize=(15, 4.4))
    for d, v in zip(t["distances_m"], t["readings_v"]):
        ax.semilogy(t["tilts_deg"], v, label=f"{d:g} m")
        ax_n.plot(t["tilts_deg"], np.asarray(v) / max(v), label=f"{d:g} m")
    for a in (ax, ax_n):
        a.set_xlabel("PD tilt (deg; 0 side-facing, 90 downward)")
        a.grid(alpha=0.3)
        a.legend(fontsize=7, title="ground distance")
    ax.set_ylabel("OPT101 output (V)")
    ax.set_title(f"PD facing the station, {t['height_m']:g} m high", fontsize=9)
    ax_n.set_ylabel("reading / its maximum")
    ax_n.set_title("normalised per distance", fontsize=9)
    ax_b.plot(t["best_distances_m"], t["best_tilt_deg"])
    ax_b.set_xscale("log")
    ax_b.set_xlabel("ground distance (m)")
    ax_b.set_ylabel("tilt of the largest reading (deg)")
    ax_b.set_title("best tilt (paper: 0 deg beyond 1.5 m, 90 deg within ~1 m)", fontsize=9)
    ax_b.grid(alpha=0.3)
    return _save(fig, path)


def plot_yaw_sweep(light, path):
    """Figure 4: 360 deg yaw sweeps of a side-facing and a downward PD at 1.2 m."""
    plt = _pyplot()
    y = light["yaw"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    for ax, key, name in ((axes[0], "side_v", "side-facing (0 deg)"),
                          (axes[1], "down_v", "downward (90 deg)")):
        for d, v in zip(y["distances_m"], y[key]):
            v = np.asarray(v)
            ax.plot(y["yaws_deg"], v / v.max(), label=f"{d:g} m")
        ax.set_xlabel("drone yaw (deg; station at 180)")
        ax.set_ylabel("reading / its maximum")
        ax.set_title(f"{name} PD, {y['height_m']:g} m high", fontsize=9)
        ax.legend(fontsize=7, title="ground distance")
        ax.grid(alpha=0.3)
    ax = axes[2]
    for key, name in (("side_rms_deg", "side-facing"), ("down_rms_deg", "downward")):
        ax.loglog(y["range_distances_m"], np.maximum(y[key], 1e-2), "o-", label=name)
    ax.axhline(y["accurate_deg"], color="k", ls=":", label="accurate limit")
    ax.axvline(0.9, color="tab:red", ls="--", lw=0.8, label="paper: 0.9 m")
    ax.set_xlabel("ground distance (m)")
    ax.set_ylabel("rms azimuth error of a noisy sweep (deg)")
    ax.set_title("direction finding from one turn", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return _save(fig, path)


def plot_directions(light, camera_rows, path, ranges_m=None):
    """Figure 5: quiver maps of estimated movement directions at 1 m and the CDF of
    direction error inside each method's operating range (``ranges_m``: name -> m)."""
    plt = _pyplot()
    d = light["directions"]
    methods = list(d["rigs"])
    camera = pm.group_by(camera_rows, "rig") if camera_rows else {}
    fig, axes = plt.subplots(1, len(methods) + len(camera) + 1,
                             figsize=(4.6 * (len(methods) + len(camera) + 1), 4.6),
                             squeeze=False)
    axes = axes[0]
    cdfs = {}
    pts = np.asarray(d["points_xy"])
    for ax, name in zip(axes, methods):
        dirs = np.asarray(d["rigs"][name]["directions_first_trial"], float)
        err = np.asarray(d["rigs"][name]["errors_deg"], float)
        q = ax.quiver(pts[:, 0], pts[:, 1], dirs[:, 0], dirs[:, 1], np.nanmean(err, 0),
                      cmap="coolwarm", clim=(0, 90), scale=25)
        fig.colorbar(q, ax=ax, label="mean direction error (deg)", shrink=0.8)
        r = np.hypot(pts[:, 0], pts[:, 1])
        inside = r <= (ranges_m or {}).get(name, np.inf) + 1e-6
        cdfs[name] = err[:, inside].ravel()
        ax.set_title(f"{name} at {d['height_m']:g} m", fontsize=9)
    for ax, (name, rows) in zip(axes[len(methods):], camera.items()):
        errs = []
        for row in rows:
            e = pm.displacement_direction_error_rad(row)
            sx, sy = row["start_x_m"], row["start_y_m"]
            if e is None:
                ax.plot(sx, sy, "x", color="gray", ms=4)
                continue
            v = np.array([row["final_x_m"] - sx, row["final_y_m"] - sy])
            v /= np.linalg.norm(v)
            ax.quiver(sx, sy, v[0], v[1], color=plt.get_cmap("coolwarm")(math.degrees(e) / 90),
                      scale=25)
            if math.hypot(sx, sy) <= (ranges_m or {}).get(name, np.inf) + 1e-6:
                errs.append(math.degrees(e))
        cdfs[name] = np.asarray(errs)
        ax.set_title(f"{name}: first metres flown (x: did not move)", fontsize=9)
    for ax in axes[:-1]:
        _pad(ax)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    ax = axes[-1]
    for name, errs in cdfs.items():
        v, f = pm.empirical_cdf(errs)
        if len(v):
            ax.plot(v, f, label=name)
    ax.set_xlabel("direction error (deg)")
    ax.set_ylabel("CDF")
    ax.set_title("inside each method's operating range", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_los(rows, path, ranges_m=None):
    """Figure 6: landing scatter, landing-error CDF, and landing time against ground
    distance per height, one colour per method; rows outside a method's operating
    range (``ranges_m``) are left out, as in the paper."""
    plt = _pyplot()
    groups = pm.group_by(rows, "rig")
    names = list(groups)
    fig, axes = plt.subplots(2, max(len(names), 2), figsize=(4.2 * max(len(names), 2), 8.4),
                             squeeze=False)
    ax_s, ax_c = axes[0, 0], axes[0, 1]
    for k, name in enumerate(names):
        within = pm.rows_within(groups[name], (ranges_m or {}).get(name))
        touch = [r for r in within if pm.is_touchdown(r)]
        color = f"C{k}"
        ax_s.plot([100 * r["final_x_m"] for r in touch], [100 * r["final_y_m"] for r in touch],
                  ".", color=color, label=name)
        v, f = pm.empirical_cdf([100 * r["landing_error_m"] for r in touch])
        if len(v):
            ax_c.plot(v, f, color=color, label=name)
        ax_t = axes[1, k]
        for h, by_h in sorted(pm.group_by(touch, "start_z_m").items()):
            table = {}
            for r in by_h:
                table.setdefault(round(pm.ground_distance_m(r), 3), []).append(
                    r["landing_time_s"])
            ds = sorted(table)
            ax_t.errorbar(ds, [np.mean(table[x]) for x in ds],
                          yerr=[np.std(table[x]) for x in ds], marker="o", capsize=2,
                          label=f"{h:g} m")
        ax_t.set_title(f"{name}: landing time", fontsize=9)
        ax_t.set_xlabel("ground distance of the start (m)")
        ax_t.set_ylabel("landing time (s)")
        _legend(ax_t, title="height")
        ax_t.grid(alpha=0.3)
    for ax in axes[0, 2:]:
        ax.remove()
    sx, sy = PAD_SIZE_M
    ax_s.add_patch(plt.Rectangle((-50 * sx, -50 * sy), 100 * sx, 100 * sy, fill=False))
    ax_s.set_aspect("equal", adjustable="datalim")
    ax_s.set_xlabel("touchdown x (cm)")
    ax_s.set_ylabel("touchdown y (cm)")
    ax_s.set_title("landing locations (box: the pad)", fontsize=9)
    _legend(ax_s)
    ax_c.set_xlabel("landing error (cm)")
    ax_c.set_ylabel("CDF")
    ax_c.set_title("landing error", fontsize=9)
    _legend(ax_c)
    ax_c.grid(alpha=0.3)
    return _save(fig, path)


def plot_operating_range(rows, path, reliable_fraction: float):
    """Figure 7: success against ground distance at 1 m, and each method's range."""
    plt = _pyplot()
    groups = pm.group_by(rows, "rig")
    fig, (ax, ax_b) = plt.subplots(1, 2, figsize=(12, 4.4))
    ranges = {}
    for name, rig_rows in groups.items():
        table = pm.success_by_distance(rig_rows)
        ax.plot([d for d, _, _ in table], [k / n for _, n, k in table], "o-", label=name)
        ranges[name] = pm.operating_range_m(rig_rows, reliable_fraction)
    ax.axhline(reliable_fraction, color="k", ls=":", label="reliable")
    ax.set_xscale("log")
    ax.set_xlabel("ground distance of the start (m)")
    ax.set_ylabel("fraction landed on the pad")
    ax.set_title("landing success at 1 m height", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    names = list(ranges)
    ax_b.bar(names, [ranges[n] or 0.0 for n in names], color=[f"C{k}" for k in range(len(names))])
    for k, n in enumerate(names):
        ax_b.text(k, (ranges[n] or 0.0), f"{ranges[n] or 0.0:g} m", ha="center", va="bottom")
    ax_b.set_ylabel("operating range (m)")
    ax_b.set_title("largest distance landing reliably (paper: AIRA 11.1, ArPD6 0.9, "
                   "AprilTag 0.6 m)", fontsize=9)
    return _save(fig, path)


def plot_nlos(rows, trajectories, scenes: dict, path):
    """Figure 8: per environment, the layout, example paths and the success count.

    scenes: scene file name -> aira_drake.scene.schema.Scene (for walls and station)."""
    plt = _pyplot()
    groups = pm.group_by(rows, "scene")
    names = sorted(groups)
    fig, axes = plt.subplots(1, max(len(names), 1), figsize=(4.4 * max(len(names), 1), 4.6),
                             squeeze=False)
    for ax, name in zip(axes[0], names):
        scene = scenes.get(name)
        if scene is not None:
            _draw_scene(ax, scene)
        for tr in trajectories.get(name, []):
            p = np.asarray(tr["p"])
            ax.plot(p[0], p[1], "-", color=OUTCOME_COLORS.get(str(tr["outcome"]), "k"), lw=1)
            ax.plot(p[0, 0], p[1, 0], "o", color="k", ms=3)
        env_rows = groups[name]
        ok = sum(map(pm.is_success, env_rows))
        ax.set_title(f"{Path(name).stem}: {ok}/{len(env_rows)} landed", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    return _save(fig, path)


def _draw_scene(ax, scene):
    plt = _pyplot()
    if scene.room is not None:
        (x0, y0, _), (x1, y1, _) = scene.room.min, scene.room.max
        ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color="k"))
    for box in scene.boxes:
        c, s = np.asarray(box.center[:2]), np.asarray(box.size[:2]) / 2
        yaw = math.radians(getattr(box, "yaw_deg", 0.0))
        R = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * s @ R.T + c
        ax.fill(corners[:, 0], corners[:, 1], color="0.6")
    if scene.station is not None:
        _pad(ax, scene.station.position[:2], color="tab:blue")
