"""scripts/bench.py's selection of benchmarks (--sweep-only, --reflections-only), with
the benchmarks themselves replaced by stand-ins that record their calls."""

import pytest

from systems.run import benchmarks


@pytest.fixture
def calls(monkeypatch):
    seen = []
    for name in ("bench_default_landing", "bench_nlos_episode", "bench_apriltag_landing"):
        monkeypatch.setattr(benchmarks, name, lambda repeats, n=name: seen.append(n) or {})
    monkeypatch.setattr(benchmarks, "bench_sweep", lambda: seen.append("sweep") or {})
    monkeypatch.setattr(benchmarks, "bench_startup", lambda n: seen.append("startup") or {})
    monkeypatch.setattr(benchmarks, "bench_reflections",
                        lambda scene: seen.append(f"reflections {scene.stem}") or {})
    for line in ("sweep_line", "episode_line", "startup_line", "reflections_line"):
        monkeypatch.setattr(benchmarks, line, lambda result: "")
    return seen


REFLECTIONS = ["reflections nlos_env4", "reflections los_hall"]


def test_all_sweep_only_and_reflections_only(calls):
    benchmarks.run_benchmarks(one_core=False, log=lambda line: None)
    assert calls == ["sweep", "bench_default_landing", "bench_nlos_episode",
                     "bench_apriltag_landing", "startup"] + REFLECTIONS
    calls.clear()
    benchmarks.run_benchmarks(sweep_only=True, one_core=False, log=lambda line: None)
    assert calls == ["sweep"]
    calls.clear()
    benchmarks.run_benchmarks(reflections_only=True, one_core=False, log=lambda line: None)
    assert calls == REFLECTIONS


def test_the_script_refuses_both_selections():
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "scripts/bench.py", "--sweep-only",
                          "--reflections-only"], cwd=repo, capture_output=True, text=True)
    assert out.returncode == 2 and "exclude each other" in out.stderr
