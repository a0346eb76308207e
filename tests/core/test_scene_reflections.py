"""aira_drake.light.scene_reflections: the one builder every caller uses, its cache and
its cross-process lock."""

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from aira_drake.light import emitters
from aira_drake.light import scene_reflections as sr
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.light.reflections.settings import ReflectionSettings
from aira_drake.scene.loading import load_scene

REPO = Path(__file__).resolve().parents[2]
# A 2 x 2 x 2 m room: its precomputation takes a fraction of a second.
SMALL_ROOM = """room: {min: [-1, -1, 0], max: [1, 1, 2]}
emitters:
  - {name: led, position: [0, 0, 0.5], direction: [0, 0, 1], radiant_power_w: 0.1,
     pattern: !Lambertian {order: 1}}
"""
BUILD_IN_CHILD = """
import sys
from aira_drake.light import emitters
from aira_drake.light.scene_reflections import scene_reflections
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scene.loading import load_scene
scene = load_scene(sys.argv[1])
print("ready", flush=True)
model = scene_reflections(SceneGeometry.from_scene(scene), emitters.emitters_from_scene(scene),
                          2, cache_dir=sys.argv[2])
print("cache" if model.from_cache else "built")
"""


def small_room(tmp_path):
    path = tmp_path / "room.yaml"
    path.write_text(SMALL_ROOM)
    scene = load_scene(path)
    return path, SceneGeometry.from_scene(scene), emitters.emitters_from_scene(scene)


def test_bounces_zero_is_no_model_and_negative_bounces_an_error(tmp_path):
    path, geometry, sources = small_room(tmp_path)
    assert sr.scene_reflections(geometry, sources, 0, cache_dir=tmp_path / "c") is None
    assert not (tmp_path / "c").exists()
    with pytest.raises(ValueError, match=">= 0"):
        sr.scene_reflections(geometry, sources, -1, cache_dir=None)


@pytest.mark.skipif(sr.fcntl is None, reason="no fcntl: the build is not locked")
def test_a_second_process_waits_for_the_build_and_reads_its_cache(tmp_path):
    path, geometry, sources = small_room(tmp_path)
    cache = tmp_path / "cache"
    lock = sr._lock_name(geometry, sources, ReflectionSettings(bounces=2))
    # This process holds the model's lock, as a worker building it would: the child
    # asking for the same model waits, and builds once the lock is free.
    with sr._build_lock(cache, lock):
        child = subprocess.Popen([sys.executable, "-c", BUILD_IN_CHILD, str(path), str(cache)],
                                 cwd=REPO, stdout=subprocess.PIPE, text=True)
        assert child.stdout.readline().strip() == "ready"  # imported, about to build
        # Unlocked, the child would have built and written the room's cache by now
        # (~2 s here); locked, it cannot finish, however slow the machine.
        time.sleep(4.0)
        assert child.poll() is None, "the child did not wait for the lock"
        assert not list(cache.glob("reflections-*.npz"))
    assert child.communicate(timeout=120)[0].strip() == "built"
    # Whoever comes next reads the file the child wrote, with the same answer.
    again = sr.scene_reflections(geometry, sources, 2, cache_dir=cache)
    assert again.from_cache
    fresh = sr.scene_reflections(geometry, sources, 2, cache_dir=None)
    p, n = np.array([[0.3, 0.2, 1.0]]), np.array([[0.0, 0.0, 1.0]])
    np.testing.assert_allclose(again.reflected_irradiance_reference(p, n),
                               fresh.reflected_irradiance_reference(p, n), rtol=1e-12)
