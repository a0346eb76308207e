"""A scene's ReflectionModel as every caller builds it: default settings, the disk cache,
and one builder at a time per model across processes.

The landing Diagram (systems.diagram), the batch workers (systems.run.batch) and the
irradiance query (light_field.point_irradiance) all call :func:`scene_reflections`, so
the same scene and bounce count find the same cache file. Two processes that need the
same model at once (two sweep workers starting on one scene with a cold cache) would
both spend the precomputation (los_hall ~50 s); a lock file next to the cache makes the
second wait and then read the first one's file. The lock only saves work: the model's
own cache write is atomic, so without it (no ``fcntl``, as on Windows) the result is the
same.
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from pathlib import Path

from aira_drake.light.reflections.model import ReflectionModel, model_cache_key
from aira_drake.light.reflections.settings import ReflectionSettings
from aira_drake.scene.geometry import SceneGeometry

try:
    import fcntl
except ImportError:  # pragma: no cover  (not POSIX: build without the lock)
    fcntl = None


def _lock_name(geometry: SceneGeometry, emitters: Sequence, settings: ReflectionSettings
               ) -> str:
    """File name of the lock for one model: its cache key."""
    return f"build-{model_cache_key(geometry, emitters, settings)[:32]}.lock"


@contextlib.contextmanager
def _build_lock(cache_dir: Path, name: str):
    """Holds an exclusive advisory lock on cache_dir/name (released when the holder
    exits, however it exits)."""
    if fcntl is None:
        yield
        return
    cache_dir.mkdir(parents=True, exist_ok=True)
    with open(cache_dir / name, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def scene_reflections(geometry: SceneGeometry, emitters: Sequence, bounces: int, *,
                      cache_dir: str | Path | None) -> ReflectionModel | None:
    """The diffuse reflections of orders 1..bounces (default ReflectionSettings), or None
    for bounces 0 (direct light only).

    Args:
        geometry: the scene's optical mesh.
        emitters: emitters.PointEmitter list at nominal power.
        bounces: K >= 0.
        cache_dir: where the precomputation is cached; None: not cached, not locked.
    """
    if bounces < 0:
        raise ValueError(f"bounces must be >= 0, got {bounces}")
    if bounces == 0:
        return None
    settings = ReflectionSettings(bounces=bounces)
    if cache_dir is None:
        return ReflectionModel.build(geometry, emitters, settings)
    cache_dir = Path(cache_dir)
    with _build_lock(cache_dir, _lock_name(geometry, emitters, settings)):
        return ReflectionModel.build(geometry, emitters, settings, cache_dir=cache_dir)
