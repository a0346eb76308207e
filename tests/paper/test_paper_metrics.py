"""Metrics of the paper figures on synthetic rows (no episodes)."""

import math

import numpy as np
import pytest

from aira_drake.evaluation.paper import metrics as pm


def row(x, y, outcome="landed", error=0.01, time=8.0, rig="arpd3", z=1.0, **kw):
    touch = outcome in pm.TOUCHDOWN_OUTCOMES
    return dict(rig=rig, start_x_m=x, start_y_m=y, start_z_m=z, outcome=outcome,
                landing_error_m=error if touch else None,
                landing_time_s=time if touch else None, final_x_m=kw.get("fx", 0.0),
                final_y_m=kw.get("fy", 0.0), scene="s.yaml")


def range_rows(success_by_distance, trials=5):
    rows = []
    for d, k in success_by_distance.items():
        for i in range(trials):
            b = 2 * math.pi * i / trials
            rows.append(row(d * math.cos(b), d * math.sin(b),
                            "landed" if i < k else "off_pad"))
    return rows


def test_operating_range_is_the_last_reliable_distance_of_a_contiguous_run():
    rows = range_rows({0.5: 5, 1.0: 4, 2.0: 5, 3.0: 3, 5.0: 5})
    # 3.0 m lands 3 of 5 < 80 %: the range ends at 2 m even though 5 m lands again.
    assert pm.operating_range_m(rows, 0.8) == pytest.approx(2.0)
    assert pm.operating_range_m(rows, 0.6) == pytest.approx(5.0)
    assert pm.operating_range_m(range_rows({0.5: 2, 1.0: 5}), 0.8) == 0.0
    assert pm.operating_range_m([], 0.8) is None


def test_operating_ranges_per_rig():
    rows = range_rows({0.5: 5, 1.0: 2}) + [dict(r, rig="aira") for r in range_rows({0.5: 5})]
    assert pm.operating_ranges(rows, 0.8) == {"arpd3": pytest.approx(0.5),
                                              "aira": pytest.approx(0.5)}


def test_success_by_distance_counts_trials_per_ground_distance():
    table = pm.success_by_distance(range_rows({1.0: 2, 2.0: 5}, trials=5))
    assert table == [(1.0, 5, 2), (2.0, 5, 5)]


def test_means_use_touchdowns_only():
    rows = [row(1, 0, error=0.02, time=6.0), row(1, 0, "off_pad", error=0.3, time=10.0),
            row(1, 0, "timeout")]
    assert pm.mean_landing_time_s(rows) == pytest.approx(8.0)
    assert pm.mean_landing_error_m(rows) == pytest.approx(0.16)
    assert pm.success_fraction(rows) == pytest.approx(1 / 3)
    assert pm.mean_landing_time_s([row(1, 0, "lost")]) is None


def test_rows_within_keeps_starts_inside_the_range():
    rows = [row(0.5, 0), row(0, 1.5), row(3, 4)]
    assert len(pm.rows_within(rows, 1.5)) == 2
    assert len(pm.rows_within(rows, None)) == 3


def test_heat_map_averages_per_start_and_marks_missing_cells():
    rows = [row(0.3, 0.3, time=4.0), row(0.3, 0.3, time=6.0), row(0.6, 0.3, time=9.0),
            row(0.3, 0.6, "timeout"), row(0.6, 0.6, time=7.0)]
    xs, ys, grid = pm.heat_map(rows, pm.touchdown_value("landing_time_s"))
    np.testing.assert_allclose(xs, [0.3, 0.6])
    np.testing.assert_allclose(grid[0], [5.0, 9.0])
    assert math.isnan(grid[1, 0]) and grid[1, 1] == 7.0


def test_displacement_direction_error():
    toward = row(1.0, 0.0, fx=0.5, fy=0.0)
    assert pm.displacement_direction_error_rad(toward) == pytest.approx(0.0)
    sideways = row(1.0, 0.0, fx=1.0, fy=0.3)
    assert pm.displacement_direction_error_rad(sideways) == pytest.approx(math.pi / 2)
    assert pm.displacement_direction_error_rad(row(1.0, 0.0, fx=0.99, fy=0.0)) is None


def test_empirical_cdf():
    v, f = pm.empirical_cdf([3.0, None, 1.0, float("nan"), 2.0])
    np.testing.assert_allclose(v, [1, 2, 3])
    np.testing.assert_allclose(f, [1 / 3, 2 / 3, 1])
