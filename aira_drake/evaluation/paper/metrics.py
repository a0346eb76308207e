"""Metrics of the paper figures as pure functions of episode rows (dicts, one per
episode, with the columns of aira_drake.evaluation.results, as load_results returns).

Conventions: a *touchdown* is an episode that came to rest (``landed`` on the pad or
``off_pad``); it has a landing error and time. A *success* is ``landed`` (on the 20 x
25 cm pad). Ground distance is the horizontal distance of the start from the station.
"""

import math
from collections import defaultdict

import numpy as np

TOUCHDOWN_OUTCOMES = ("landed", "off_pad")


def is_touchdown(row) -> bool:
    return row["outcome"] in TOUCHDOWN_OUTCOMES


def is_success(row) -> bool:
    return row["outcome"] == "landed"


def ground_distance_m(row, center_xy=(0.0, 0.0)) -> float:
    return math.hypot(row["start_x_m"] - center_xy[0], row["start_y_m"] - center_xy[1])


def group_by(rows, column) -> dict:
    groups = defaultdict(list)
    for row in rows:
        groups[row[column]].append(row)
    return dict(groups)


def mean_or_none(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(values)) if values else None


def mean_landing_time_s(rows):
    """Mean touchdown time over the touchdowns (None without any)."""
    return mean_or_none([r["landing_time_s"] for r in rows if is_touchdown(r)])


def mean_landing_error_m(rows):
    return mean_or_none([r["landing_error_m"] for r in rows if is_touchdown(r)])


def success_fraction(rows):
    return sum(map(is_success, rows)) / len(rows) if rows else None


def success_by_distance(rows, center_xy=(0.0, 0.0), decimals: int = 3):
    """[(ground distance m, trials, successes)] sorted by distance."""
    table = defaultdict(lambda: [0, 0])
    for row in rows:
        d = round(ground_distance_m(row, center_xy), decimals)
        table[d][0] += 1
        table[d][1] += is_success(row)
    return [(d, n, k) for d, (n, k) in sorted(table.items())]


def operating_range_m(rows, reliable_fraction: float, center_xy=(0.0, 0.0)):
    """The largest ground distance d of the grid such that at d and at every nearer
    grid distance at least ``reliable_fraction`` of the trials land on the pad.

    0.0 when even the nearest distance is not reliable; None without rows.
    """
    table = success_by_distance(rows, center_xy)
    if not table:
        return None
    reach = 0.0
    for d, n, k in table:
        if k < reliable_fraction * n - 1e-9:
            break
        reach = d
    return reach


def operating_ranges(rows, reliable_fraction: float) -> dict:
    """rig -> operating_range_m of its rows."""
    return {rig: operating_range_m(r, reliable_fraction)
            for rig, r in group_by(rows, "rig").items()}


def rows_within(rows, max_distance_m, center_xy=(0.0, 0.0)):
    """Rows whose start lies within max_distance_m of the station (all if None)."""
    if max_distance_m is None:
        return list(rows)
    return [r for r in rows if ground_distance_m(r, center_xy) <= max_distance_m + 1e-6]


def heat_map(rows, value):
    """(xs, ys, grid (len(ys), len(xs))) of value(row) averaged per start, NaN where
    value is None for every row at that start."""
    xs = sorted({round(r["start_x_m"], 6) for r in rows})
    ys = sorted({round(r["start_y_m"], 6) for r in rows})
    sums = np.zeros((len(ys), len(xs)))
    counts = np.zeros_like(sums)
    for r in rows:
        v = value(r)
        if v is None:
            continue
        i, j = ys.index(round(r["start_y_m"], 6)), xs.index(round(r["start_x_m"], 6))
        sums[i, j] += v
        counts[i, j] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        grid = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return np.array(xs), np.array(ys), grid


def touchdown_value(column):
    return lambda r: r[column] if is_touchdown(r) else None


def displacement_direction_error_rad(row, center_xy=(0.0, 0.0), min_move_m: float = 0.05):
    """Angle between where the drone went (start -> final, horizontal) and the
    direction to the station; None if it moved less than min_move_m."""
    dx, dy = row["final_x_m"] - row["start_x_m"], row["final_y_m"] - row["start_y_m"]
    if math.hypot(dx, dy) < min_move_m:
        return None
    tx, ty = center_xy[0] - row["start_x_m"], center_xy[1] - row["start_y_m"]
    a = math.atan2(dy, dx) - math.atan2(ty, tx)
    return abs((a + math.pi) % (2.0 * math.pi) - math.pi)


def empirical_cdf(values):
    """(sorted values, cumulative fraction) of the finite values."""
    v = np.sort(np.asarray([x for x in values if x is not None and math.isfinite(x)], float))
    return v, (np.arange(1, len(v) + 1) / len(v)) if len(v) else np.array([])
