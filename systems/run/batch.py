"""The batch runner: many episodes in parallel, each appended to a results file.

:func:`run_episodes` runs the episodes (aira_drake.evaluation.sweep_spec.EpisodeSpec)
whose keys are not yet in the results file (aira_drake.evaluation.results: one CSV row
per finished episode, fsync'ed at once), in a pool of spawned worker processes or on a
Dask cluster. An interrupted run (Ctrl-C, SIGTERM) ends its workers at once and keeps
every finished row; running it again runs only what is missing. :func:`run_sweep` does
it for a sweep file, systems.run.paper for each of the paper's experiments.

:func:`map_in_workers` is the pool itself, for any picklable function (the paper's
trajectory recording uses it too). Drake is imported lazily, in the function each
worker calls.
"""

import dataclasses
import multiprocessing
import signal
import sys
import threading
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from aira_drake.evaluation.results import ResultsFile, completed_keys, result_columns
from aira_drake.evaluation.sweep_spec import EpisodeSpec, SweepSpec, expand
from aira_drake.scenario import Scenario
from aira_drake.scene.light_sources import scene_with_paper_source
from aira_drake.scene.loading import load_scene


@dataclasses.dataclass
class SweepSummary:
    """What one run_episodes call did."""

    total: int  # episodes asked for
    already_done: int  # found in the results file and skipped
    ran: int  # finished and appended in this call
    failed: list  # [(key, error text)] of episodes that raised (not appended)
    outcomes: dict  # outcome -> count, over the episodes run in this call
    wall_time_s: float

    @property
    def episodes_per_minute(self) -> float:
        return 60.0 * self.ran / self.wall_time_s if self.wall_time_s > 0 else 0.0

    def summary_line(self) -> str:
        counts = ", ".join(f"{k} {v}" for k, v in sorted(self.outcomes.items())) or "none"
        return (f"ran {self.ran} of {self.total} episodes ({self.already_done} already done, "
                f"{len(self.failed)} failed) in {self.wall_time_s:.1f} s, "
                f"{self.episodes_per_minute:.1f} episodes/min; outcomes: {counts}")


class SweepInterrupted(KeyboardInterrupt):
    """SIGTERM during a run; finished rows are kept, a rerun resumes."""


# ----------------------------------------------------------------------------------
# One episode, in a worker.
# ----------------------------------------------------------------------------------

# Per thread (a Dask worker may run several threads): scene, geometry and reflections
# by (scene file, light source, bounces), built once per worker and reused.
_PREPARED = threading.local()


def episode_scene(scenario: Scenario, light_source: str):
    """The scene an episode flies: its scene file, with the landing light swapped for
    the named paper source ("" = the scene's own emitters)."""
    scene = load_scene(scenario.scene_file)
    return scene_with_paper_source(scene, light_source) if light_source else scene


def prepared_scene(scenario: Scenario, light_source: str):
    """(scene, geometry, reflections or None) of an episode, cached in this thread."""
    cache = getattr(_PREPARED, "cache", None)
    if cache is None:
        cache = _PREPARED.cache = {}
    key = (scenario.scene_file, light_source, scenario.reflection_bounces)
    if key not in cache:
        from aira_drake.light import emitters
        from aira_drake.light.reflections.model import default_cache_dir
        from aira_drake.light.scene_reflections import scene_reflections
        from aira_drake.scene.geometry import SceneGeometry

        scene = episode_scene(scenario, light_source)
        geometry = SceneGeometry.from_scene(scene)
        # As MakeLandingDiagram builds them; the emitters enter the cache key. Workers
        # that start on the same scene build it once (the others wait for its file).
        reflections = scene_reflections(
            geometry, emitters.emitters_from_scene(scene), scenario.reflection_bounces,
            cache_dir=default_cache_dir())
        cache[key] = (scene, geometry, reflections)
    return cache[key]


def run_episode_task(episode: EpisodeSpec) -> dict:
    """Runs one episode; {"key", "row"} on success, {"key", "error"} if it raised.

    The function every worker (process pool or Dask) runs; an exception is returned as
    text, not raised, so one bad episode does not stop the others.
    """
    try:
        from systems.run.episode_runner import run_episode

        scene, geometry, reflections = prepared_scene(episode.scenario, episode.light_source)
        result = run_episode(episode.scenario, scene=scene, geometry=geometry,
                             reflections=reflections)
        row = episode.parameter_columns()
        row.update(result_columns(dataclasses.asdict(result)))
        return {"key": episode.key, "row": row}
    except Exception:  # noqa: BLE001  (reported per episode in the summary)
        return {"key": episode.key, "error": traceback.format_exc()}


# ----------------------------------------------------------------------------------
# Running.
# ----------------------------------------------------------------------------------


def run_sweep(spec: SweepSpec | str | Path, results_path: str | Path, *, workers: int = 2,
              dask_scheduler=None, progress: bool = True) -> SweepSummary:
    """Runs the episodes of a sweep (a SweepSpec or its file) not yet in
    `results_path`; run_episodes says how."""
    return run_episodes(expand(spec), results_path, workers=workers,
                        dask_scheduler=dask_scheduler, progress=progress)


def count_missing(spec: SweepSpec | str | Path, results_path: str | Path) -> tuple[int, int]:
    """(episodes in the grid, episodes not yet in the results file)."""
    episodes = expand(spec)
    done = completed_keys(results_path)
    return len(episodes), sum(e.key not in done for e in episodes)


def run_episodes(episodes: list[EpisodeSpec], results_path: str | Path, *,
                 workers: int = 2, dask_scheduler=None,
                 progress: bool = True) -> SweepSummary:
    """Runs the episodes not yet in `results_path`, appending each as it ends.

    workers: processes of the local pool (spawned; 0 runs in this process).
    dask_scheduler: a Dask scheduler address ("tcp://host:8786"), or a
    distributed.Client / cluster; the episodes then run there and `workers` is unused.
    The Dask workers need this package importable and the scene files at the same paths.
    """
    start = time.perf_counter()
    with ResultsFile(results_path) as results, _terminate_as_interrupt():
        pending = [e for e in episodes if e.key not in results.keys]
        summary = SweepSummary(total=len(episodes), already_done=len(episodes) - len(pending),
                               ran=0, failed=[], outcomes={}, wall_time_s=0.0)
        bar = _progress_bar(len(pending), progress)
        outputs = map_in_workers(run_episode_task, pending, workers=workers,
                                 dask_scheduler=dask_scheduler)
        try:
            for out in outputs:
                if "row" in out:
                    results.append(out["row"])
                    summary.ran += 1
                    outcome = out["row"]["outcome"]
                    summary.outcomes[outcome] = summary.outcomes.get(outcome, 0) + 1
                else:
                    summary.failed.append((out["key"], out["error"]))
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(", ".join(
                        f"{k} {v}" for k, v in sorted(summary.outcomes.items()))
                        + (f", failed {len(summary.failed)}" if summary.failed else ""))
        finally:
            outputs.close()  # on an interrupt: ends the pool / cancels the Dask futures
            if bar is not None:
                bar.close()
    summary.wall_time_s = time.perf_counter() - start
    return summary


def map_all(function, items: list, *, workers: int = 2, dask_scheduler=None) -> list:
    """[function(item) for each item] in workers (map_in_workers, in no fixed order);
    SIGTERM ends the workers as Ctrl-C does."""
    with _terminate_as_interrupt():
        outputs = map_in_workers(function, items, workers=workers,
                                 dask_scheduler=dask_scheduler)
        try:
            return list(outputs)
        finally:
            outputs.close()


def map_in_workers(function, items: list, *, workers: int = 2, dask_scheduler=None):
    """Yields function(item) for each item as each finishes (in no fixed order).

    In `workers` spawned processes (0: in this process, in order), or on a Dask
    scheduler when one is given. Closing the generator early (an interrupt) ends the
    workers now, not after their items.
    """
    if dask_scheduler is not None:
        return _map_on_dask(function, items, dask_scheduler)
    return _map_on_pool(function, items, workers)


def _map_on_pool(function, items: list, workers: int):
    if not items:
        return
    if workers <= 0:
        for item in items:
            yield function(item)
        return
    # Spawned, not forked: a fork of a process holding Drake and Embree state is fragile.
    executor = ProcessPoolExecutor(min(workers, len(items)),
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_ignore_sigint)
    futures = [executor.submit(function, item) for item in items]
    try:
        for future in as_completed(futures):
            yield future.result()  # a dead worker raises BrokenProcessPool here
    except BaseException:
        # An interrupt: the running items are abandoned and the workers ended now, not
        # after their items. (shutdown forgets the processes: first.)
        _terminate_workers(executor)
        executor.shutdown(wait=True, cancel_futures=True)
        raise
    executor.shutdown(wait=True)


def _terminate_workers(executor: ProcessPoolExecutor) -> None:
    terminate = getattr(executor, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((getattr(executor, "_processes", None) or {}).values()):
        process.terminate()
    for process in list((getattr(executor, "_processes", None) or {}).values()):
        process.join(timeout=10)


def _ignore_sigint():
    # Ctrl-C reaches the whole process group; the parent handles it and ends the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _map_on_dask(function, items: list, scheduler):
    if not items:
        return
    from distributed import Client, as_completed

    own_client = not isinstance(scheduler, Client)
    client = Client(scheduler) if own_client else scheduler
    futures = client.map(function, items, pure=False)
    try:
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.cancel(futures)
        if own_client:
            client.close()


class _terminate_as_interrupt:
    """Within the block, SIGTERM raises SweepInterrupted (main thread only), so the
    pool is ended and the results file closed as on Ctrl-C."""

    def __enter__(self):
        self._previous = None
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGTERM, self._raise)
        return self

    @staticmethod
    def _raise(signum, frame):
        raise SweepInterrupted("SIGTERM")

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGTERM, self._previous)


def _progress_bar(total: int, enabled: bool):
    if not enabled or total == 0 or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="episode", file=sys.stderr, dynamic_ncols=True)
