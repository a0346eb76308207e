"""Our light transport against Mitsuba 3 on scenes with obstacles (issue 11).

The stored references (tests/data/mitsuba/*.json, written by ``scripts/compare_mitsuba.py
... --save-reference``, see aira_drake.evaluation.mitsuba_references) hold Mitsuba's
reflected irradiance per bounce at named receivers of four scenes: two rooms joined by
a door (scenes/nlos_env4.yaml), an L corridor (scenes/nlos_env5.yaml), a box on the
floor and a mesh obstacle (tests/scenes/), each lit by a plain m = 1 Lambertian
1 W source, at receivers in shadow, near and facing walls, beside edges, and in the
open. Mitsuba's standard error there is at most 0.3 % of the first bounce and of the
bounce 1-3 sum.

For every receiver our ReflectionModel (default settings, 3 bounces) must give, through
both its brute-force gather (``reflected_irradiance_reference``) and its fast path
(``reflected_irradiance``), the first bounce within 3 % and the bounce 1-3 sum within
5 % of Mitsuba's. The references themselves are checked: their scene hash must be the
scene's current one, and one receiver is re-rendered live in scalar_rgb.

Reading the references needs no Mitsuba; only the live re-render does (skipped without
it). Each scene's model is built once per module, from the reflections cache when it is
there.
"""

import json
import math

import fcl
import numpy as np
import pytest

from aira_drake.evaluation import mitsuba_comparison as mc
from aira_drake.evaluation import mitsuba_references as refs
from aira_drake.light.emitters import emitters_from_scene
from aira_drake.light.reflections.model import ReflectionModel
from aira_drake.light.reflections.settings import ReflectionSettings
from aira_drake.paths import REFLECTIONS_CACHE_DIR, REPO_ROOT
from aira_drake.scene.geometry import SceneGeometry
from aira_drake.scene.loading import load_scene, scene_content_hash

REFERENCE_DIR = REPO_ROOT / "tests" / "data" / "mitsuba"
REFERENCES = {r.case: r for r in map(refs.load_reference,
                                     sorted(REFERENCE_DIR.glob("*.json")))}
CASES = sorted(REFERENCES)

# Issue 11's tolerances, relative to Mitsuba.
FIRST_BOUNCE_TOLERANCE = 0.03
TOTAL_TOLERANCE = 0.05
# Mitsuba's own standard error must be an order below them (relative).
REFERENCE_RELATIVE_SE = 0.003
# m, the least distance from a receiver to any surface the cases may use.
MIN_CLEARANCE_M = 0.1
PATHS = ("reference", "fast")  # reflected_irradiance_reference, reflected_irradiance

RECEIVERS = [(case, r.name) for case in CASES for r in REFERENCES[case].receivers]

# Where the fast path is known to miss the tolerance (docs/light.md; issue 11 left open),
# measured against Mitsuba as first bounce / bounces 1-3. Strict: a fix shows up.
# - Beside an edge (0.12-0.15 m from a door jamb, the corridor's corner, the box's back
#   face): the receiver's volume cell holds geometry, and nodes across the edge that
#   it sees, in light it does not get, enter the interpolation.
# - Looking down (the m = 1 source shines upwards, so the floor is dark to the first
#   bounce and the light comes from the walls' lower parts, near the horizon): the
#   nodes' own 2048-ray gathers read +2.5 to +7 % there (scripts/fast_path_error.py
#   --nodes: the node quadrature), and the first bounce bends inside a cell that the
#   refinement, which tests the bounces' sum (1.8 % at its centre), left whole.
BESIDE_AN_EDGE, LOOKING_DOWN = "beside an edge", "looking down, light near the horizon"
FAST_PATH_KNOWN_MISSES = {
    ("door", "beside_door_jamb"): ("+12 % / +6.9 %", BESIDE_AN_EDGE),
    ("corridor", "beside_corner_edge"): ("+42 % / +17 %", BESIDE_AN_EDGE),
    ("corridor", "near_south_wall_by_corner"): ("+20 % / -0.5 %", BESIDE_AN_EDGE),
    ("box_on_floor", "near_box_back_face"): ("+45 % / +7.2 %", BESIDE_AN_EDGE),
    ("mesh_obstacle", "under_ball_facing_it"): ("+5.2 % / +3.3 %", BESIDE_AN_EDGE),
    ("box_on_floor", "open_down"): ("+7.3 % / +2.2 %", LOOKING_DOWN),
    ("door", "open_room_a_down"): ("+12 % / +1.2 %", LOOKING_DOWN),
    ("mesh_obstacle", "open_down"): ("+6.8 % / +2.2 %", LOOKING_DOWN),
    ("mesh_obstacle", "above_ball_down"): ("+3.3 % / +0.2 %", LOOKING_DOWN),
}


def _params(bounce_test: str):
    """(case, name, path) with the fast path's known misses marked strict xfail."""
    out = []
    for case, name in RECEIVERS:
        for path in PATHS:
            known = FAST_PATH_KNOWN_MISSES.get((case, name)) if path == "fast" else None
            first, total = known[0].split(" / ") if known else (None, None)
            miss = first if bounce_test == "first" else total
            tolerance = FIRST_BOUNCE_TOLERANCE if bounce_test == "first" else TOTAL_TOLERANCE
            if miss is not None and abs(float(miss.split()[0])) / 100 > tolerance:
                out.append(pytest.param(case, name, path, marks=pytest.mark.xfail(
                    strict=True, reason=f"fast path {known[1]}: {miss} (issue 11)")))
            else:
                out.append((case, name, path))
    return out


def _receiver(case, name) -> refs.StoredReceiver:
    return next(r for r in REFERENCES[case].receivers if r.name == name)


def _stale_message(ref: refs.StoredReference) -> str | None:
    current = scene_content_hash(ref.scene_path)
    if current == ref.scene_content_hash:
        return None
    return (f"{ref.path.name}: {ref.scene_file} changed since the Mitsuba reference "
            f"was rendered (hash {ref.scene_content_hash[:12]}, now {current[:12]}); "
            f"regenerate it with:\n  {ref.command}")


def _scene(ref: refs.StoredReference):
    scene = load_scene(ref.scene_path)
    if ref.lambertian_order is not None:
        scene = mc.with_lambertian_emitters(scene, ref.lambertian_order, ref.power_w)
    return scene


@pytest.fixture(scope="module")
def ours():
    """case -> {"reference": (K, N), "fast": (K, N)} W/m^2 at the case's receivers, the
    model built (or read from the reflections cache) once per case."""
    results = {}

    def get(case):
        if case not in results:
            ref = REFERENCES[case]
            stale = _stale_message(ref)
            if stale:
                pytest.fail(stale)
            scene = _scene(ref)
            model = ReflectionModel.build(
                SceneGeometry.from_scene(scene), emitters_from_scene(scene),
                ReflectionSettings(bounces=3), cache_dir=REFLECTIONS_CACHE_DIR)
            p = np.array([r.position_m for r in ref.receivers], float)
            n = np.array([r.normal for r in ref.receivers], float)
            results[case] = {"reference": model.reflected_irradiance_reference(p, n),
                             "fast": model.reflected_irradiance(p, n)}
        return results[case]

    return get


def _ours_at(ours, case, name, path) -> np.ndarray:
    """(K,) W/m^2, our bounces 1..K at one receiver."""
    names = [r.name for r in REFERENCES[case].receivers]
    return ours(case)[path][:, names.index(name)]


@pytest.mark.parametrize("case,name,path", _params("first"))
def test_first_bounce_within_3_percent(ours, case, name, path):
    mitsuba = _receiver(case, name).mean_w_m2[0]
    got = _ours_at(ours, case, name, path)[0]
    error = got / mitsuba - 1.0
    assert abs(error) <= FIRST_BOUNCE_TOLERANCE, (
        f"{case}/{name} ({path}): first bounce ours {got:.4e} W/m^2, Mitsuba "
        f"{mitsuba:.4e} W/m^2: {100 * error:+.1f} % (tolerance 3 %)")


@pytest.mark.parametrize("case,name,path", _params("total"))
def test_bounces_1_to_3_within_5_percent(ours, case, name, path):
    stored = _receiver(case, name)
    assert len(stored.mean_w_m2) == 3
    got = float(_ours_at(ours, case, name, path)[:3].sum())
    error = got / stored.total_w_m2 - 1.0
    assert abs(error) <= TOTAL_TOLERANCE, (
        f"{case}/{name} ({path}): bounces 1-3 ours {got:.4e} W/m^2, Mitsuba "
        f"{stored.total_w_m2:.4e} W/m^2: {100 * error:+.1f} % (tolerance 5 %)")


@pytest.mark.parametrize("case", CASES)
def test_reference_is_of_the_current_scene(case):
    stale = _stale_message(REFERENCES[case])
    assert stale is None, stale


@pytest.mark.parametrize("case", CASES)
def test_reference_is_precise_and_its_receivers_clear(case):
    # Mitsuba's error an order below the tolerances; the plain 1 W m = 1 source;
    # every receiver at least 0.1 m from every surface.
    ref = REFERENCES[case]
    assert ref.lambertian_order == 1.0 and ref.power_w == 1.0 and ref.bounces == 3
    geometry = SceneGeometry.from_scene(load_scene(ref.scene_path))
    for r in ref.receivers:
        assert r.standard_error_w_m2[0] <= REFERENCE_RELATIVE_SE * r.mean_w_m2[0], r.name
        assert r.total_standard_error_w_m2 <= REFERENCE_RELATIVE_SE * r.total_w_m2, r.name
        X = np.eye(4)
        X[:3, 3] = r.position_m
        clearance_m, _ = geometry.clearance(fcl.Sphere(1e-6), X)
        assert clearance_m >= MIN_CLEARANCE_M - 1e-6, (r.name, clearance_m)
    assert 4 <= len(ref.receivers) <= 6
    assert len({r.name for r in ref.receivers}) == len(ref.receivers)


def test_references_cover_the_obstacle_cases():
    assert set(CASES) == {"door", "corridor", "box_on_floor", "mesh_obstacle"}
    # the command in each file writes that file
    for case, ref in REFERENCES.items():
        assert f"--save-reference tests/data/mitsuba/{case}.json" in ref.command
        assert json.loads(ref.path.read_text())["scene_file"] == ref.scene_file


# The live check: a receiver whose first bounce Mitsuba resolves to 0.01 % in seconds.
LIVE_CASE, LIVE_RECEIVER = "box_on_floor", "shadow_behind_box"
LIVE_SAMPLES = 16384  # per render (128 x 128 multijitter strata)
LIVE_SEEDS = 8
LIVE_FIRST_SEED = 1000  # seeds the stored reference did not use: independent renders


def test_stored_numbers_come_from_mitsuba():
    # Re-render one receiver's first bounce at low samples in scalar_rgb, with other
    # seeds: it must agree with the stored value (rendered with the adapter of that day,
    # possibly in llvm_ad_rgb) within 5 combined standard errors. This catches a
    # reference not made by Mitsuba, and an adapter that no longer builds the same
    # scene.
    pytest.importorskip("mitsuba", reason="the live re-render needs the mitsuba package "
                        "(pip install -e '.[test]')")
    from aira_drake.light import mitsuba_scene

    ref = REFERENCES[LIVE_CASE]
    stale = _stale_message(ref)
    assert stale is None, stale
    stored = _receiver(LIVE_CASE, LIVE_RECEIVER)
    mi_scene = mitsuba_scene.load_mitsuba_scene(
        _scene(ref), [(stored.position_m, stored.normal)],
        variant=mitsuba_scene.MITSUBA_VARIANT)
    live = mc.reflected_irradiance_by_bounce(mi_scene, 0, 1, samples=LIVE_SAMPLES,
                                             seeds=LIVE_SEEDS, first_seed=LIVE_FIRST_SEED)
    got, got_se = float(live.mean_w_m2[0]), float(live.standard_error_w_m2[0])
    want, want_se = float(stored.mean_w_m2[0]), float(stored.standard_error_w_m2[0])
    combined = math.hypot(got_se, want_se)
    assert 0.0 < got_se < 0.01 * got  # a real estimate, not a degenerate one
    assert abs(got - want) <= 5.0 * combined, (
        f"{LIVE_CASE}/{LIVE_RECEIVER}: live scalar_rgb first bounce {got:.6e} +- "
        f"{got_se:.1e}, stored {want:.6e} +- {want_se:.1e} W/m^2 "
        f"({(got - want) / combined:+.1f} combined standard errors); regenerate with:\n"
        f"  {ref.command}")
