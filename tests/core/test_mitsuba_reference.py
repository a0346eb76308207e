"""The Mitsuba 3 adapter (aira_drake.light.mitsuba_scene) against closed forms.

These check the independent renderer itself, so that its numbers can judge our light
transport: the emitters' exact pattern and power, the pad glass, the geometry, the
depth convention of Mitsuba's path integrator (bounce k = max_depth k + 1 minus
max_depth k) and the receiver. Each test takes seconds. Tolerances are stated per
test: a few Mitsuba standard errors (over the seeds) plus the deterministic bias
budget (float32 geometry, the 1 mm receiver disk, a finite plane).
"""

import math

import numpy as np
import pytest
import trimesh

pytest.importorskip("mitsuba", reason="the independent renderer needs the mitsuba "
                    "package (pip install -e '.[test]')")

from aira_drake.evaluation import mitsuba_comparison as mc  # noqa: E402
from aira_drake.light import mitsuba_scene as ms  # noqa: E402
from aira_drake.light.emitters import emitters_from_scene  # noqa: E402
from aira_drake.scene import schema as sc  # noqa: E402
from aira_drake.scene.geometry import SceneGeometry  # noqa: E402


def lambertian_intensity(order, power_w, axis, u):
    """I(u) = (m + 1) / (2 pi) P cos^m(phi), 0 behind (optics.md)."""
    c = float(np.dot(axis, u))
    return (order + 1) / (2 * math.pi) * power_w * c**order if c > 0 else 0.0


@pytest.mark.parametrize("order", [1.0, 2.0])
def test_direct_irradiance_of_a_lambertian_source(order):
    # E = I(phi) cos(psi) / d^2 at points around a tilted source; a box hides one.
    p_s = np.array([0.0, 0.0, 2.0])
    axis = np.array([0.3, -0.2, -1.0]) / np.linalg.norm([0.3, -0.2, -1.0])
    scene = sc.Scene(
        boxes=[sc.Box(center=[-1.5, 0.0, 1.0], size=[0.4, 0.4, 0.4])],
        emitters=[sc.Emitter(position=p_s.tolist(), direction=axis.tolist(),
                             radiant_power_w=0.7, pattern=sc.Lambertian(order=order))])
    receivers = [([0.5, 0.2, 0.3], [0.1, 0.2, 1.0]), ([1.2, -0.8, 1.0], [-1.0, 0.5, 0.3]),
                 ([0.0, 0.4, 0.0], [0.0, 0.0, 1.0]), ([-3.0, 0.0, 0.0], [0.5, 0.0, 1.0])]
    mi_scene = ms.load_mitsuba_scene(scene, receivers)
    for k, (p, n) in enumerate(receivers):
        v = np.asarray(p) - p_s
        d = np.linalg.norm(v)
        n_unit = np.asarray(n) / np.linalg.norm(n)
        expected = (lambertian_intensity(order, 0.7, axis, v / d)
                    * max(0.0, float(-v / d @ n_unit)) / d**2)
        if k == 3:  # behind the box
            expected = 0.0
        got = mc.mitsuba_direct_irradiance(mi_scene, p, n)
        # float32 directions: 1e-5 relative
        assert got == pytest.approx(expected, rel=1e-5, abs=1e-12), (k, got, expected)
    assert expected == 0.0 and lambertian_intensity(order, 0.7, axis, v / d) > 0.0


def test_pad_glass_attenuates_the_legs_through_it():
    # The default station: a receiver straight above sees the source through the pad
    # (factor T), one low and to the side does not.
    T = 0.9
    scene = sc.Scene(station=sc.Station(position=[0.0, 0.0, 0.10], glass_transmittance=T),
                     emitters=[sc.Emitter(position=[0.0, 0.0, 0.05], direction=[0, 0, 1],
                                          radiant_power_w=1.0,
                                          pattern=sc.Lambertian(order=1.0))])
    above, side = ([0.05, 0.02, 1.0], [0.0, 0.0, -1.0]), ([1.0, 0.0, 0.3], [-1.0, 0, 0])
    mi_scene = ms.load_mitsuba_scene(scene, [above, side])
    for (p, n), factor in ((above, T), (side, 1.0)):
        v = np.asarray(p) - [0.0, 0.0, 0.05]
        d = np.linalg.norm(v)
        expected = (factor * lambertian_intensity(1.0, 1.0, [0, 0, 1], v / d)
                    * float(-v / d @ np.asarray(n)) / d**2)
        assert mc.mitsuba_direct_irradiance(mi_scene, p, n) == pytest.approx(
            expected, rel=1e-5)


@pytest.mark.parametrize("order", [1.0, 2.0])
def test_first_bounce_over_a_plane(order):
    # Source I0 cos^m pointing down at h = 1 m over a Lambertian plane, receiver at the
    # same point facing the plane: E = 2 rho I0 / ((m + 5) h^2) (optics.md).
    # Finite plane: a 20 x 20 m box top; on a plane the integrand outside radius R
    # carries a fraction (1 + R^2/h^2)^(-(m+5)/2) of E, < 1e-6 for R = 10 h.
    # The receiver disk sits 1e-5 m above the source (a relative 1e-5 bias), so that
    # the shadow rays to the source end before the disk.
    h, rho, power = 1.0, 0.5, 1.0
    scene = sc.Scene(
        boxes=[sc.Box(center=[0.0, 0.0, -0.5], size=[20.0, 20.0, 1.0], reflectance=rho)],
        emitters=[sc.Emitter(position=[0.0, 0.0, h], direction=[0, 0, -1],
                             radiant_power_w=power, pattern=sc.Lambertian(order=order))])
    mi_scene = ms.load_mitsuba_scene(scene, [([0.0, 0.0, h + 1e-5], [0.0, 0.0, -1.0])])
    result = mc.reflected_irradiance_by_bounce(mi_scene, 0, 2, samples=4096, seeds=4)
    i0 = (order + 1) / (2 * math.pi) * power
    expected = 2 * rho * i0 / ((order + 5) * h**2)
    mean, se = result.mean_w_m2, result.standard_error_w_m2
    # 4 standard errors plus 1e-4 of bias budget (the SE is ~1e-5 relative here)
    assert abs(mean[0] - expected) < 4 * se[0] + 1e-4 * expected, (mean[0], se[0], expected)
    assert se[0] < 1e-3 * expected
    assert mean[1] == 0.0  # one plane: nothing is reflected twice


def test_integrating_sphere_series():
    # Isotropic source of power Phi at the centre of a sphere of radius R, uniform rho:
    # order k adds rho^k Phi / (4 pi R^2) at any interior point, any orientation
    # (optics.md). With the source at the centre every path gives the same value, so
    # only float32 rounding remains: 1e-3 relative. (Off the centre order 1 is not
    # uniform inside the sphere; orders >= 2 are.) The isotropic source is a
    # !Tabulated pattern, which also checks its normalisation.
    R, rho, power = 1.0, 0.5, 2.0
    scene = sc.Scene(emitters=[sc.Emitter(
        position=[0.0, 0.0, 0.0], direction=[0, 0, 1], radiant_power_w=power,
        pattern=sc.Tabulated(angles_deg=[0.0, 90.0, 180.0],
                             relative_intensity=[1.0, 1.0, 1.0]))])
    mi = ms.import_mitsuba()
    d = ms.mitsuba_scene_dict(scene, [([0.3, -0.4, 0.2], [0.2, 1.0, -0.5])])
    d["sphere"] = {"type": "sphere", "radius": R, "flip_normals": True,
                   "bsdf": ms._diffuse(rho)}
    mi_scene = mi.load_dict(d, optimize=False)
    result = mc.reflected_irradiance_by_bounce(mi_scene, 0, 3, samples=1024, seeds=2)
    expected = [rho**k * power / (4 * math.pi * R**2) for k in (1, 2, 3)]
    np.testing.assert_allclose(result.mean_w_m2, expected, rtol=1e-3)


@pytest.mark.parametrize("pattern", [sc.Lambertian(order=2.0),
                                     sc.Tabulated(angles_deg=[0, 30, 100, 150],
                                                  relative_intensity=[1, 3, 0.5, 0]),
                                     sc.PaperSource(name="ir_bulb")])
def test_light_tracing_rays_carry_the_radiant_power(pattern):
    # sample_ray (light tracers) weights by I / pdf: its mean weight is the power.
    source = ms.sources_from_scene(sc.Scene(emitters=[sc.Emitter(
        position=[0.0, 0.0, 1.0], direction=[0.2, 0.1, 1.0], radiant_power_w=1.5,
        pattern=pattern)]))[0]
    mi = ms.import_mitsuba()
    emitter = ms.point_pattern_emitter(source)
    rng = np.random.default_rng(3)
    weights = np.array([float(emitter.sample_ray(0.0, 0.5, mi.Point2f(*xi),
                                                  mi.Point2f(0.5, 0.5))[1][0])
                        for xi in rng.random((20000, 2))])
    # 4 standard errors of the mean weight
    assert abs(weights.mean() - 1.5) < 4 * weights.std() / math.sqrt(len(weights))


@pytest.mark.parametrize("name", sc.PAPER_SOURCE_NAMES)
def test_paper_sources_radiate_the_project_pattern(name):
    # The plugin tabulates the paper patterns finely: within 1e-7 of the peak.
    config = sc.Emitter(pattern=sc.PaperSource(name=name))
    pattern = emitters_from_scene(sc.Scene(emitters=[config]))[0].pattern
    intensity = ms.pattern_intensity_per_watt(
        config.pattern, emitters_from_scene(sc.Scene(emitters=[config]))[0])
    mu = np.random.default_rng(5).uniform(-1.0, 1.0, 20000)
    expected = pattern.intensity_per_watt_cos(mu)
    got = np.array([intensity(m) for m in mu])
    assert np.max(np.abs(got - expected)) < 1e-7 * expected.max()


def test_geometry_matches_our_optical_mesh(tmp_path):
    # Rays in a room with a yawed box and a posed, scaled, inside-out mesh: Mitsuba
    # hits the same surface at the same distance as SceneGeometry, on the face that
    # looks at free space, with that surface's reflectance.
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    sphere.invert()
    sphere.export(tmp_path / "ball.obj")
    scene = sc.Scene(
        room=sc.Room(min=[-3.0, -2.0, 0.0], max=[4.0, 3.0, 2.5],
                     reflectance=sc.RoomReflectance(floor=0.2, ceiling=0.7, walls=0.55)),
        boxes=[sc.Box(center=[1.0, 0.5, 0.6], size=[1.2, 0.5, 1.2], yaw_deg=30.0,
                      reflectance=0.35)],
        meshes=[sc.MeshObstacle(file=str(tmp_path / "ball.obj"), position=[-1.2, -0.5, 1.0],
                                rpy_deg=[10.0, 20.0, 30.0], scale=1.4, reflectance=0.45)])
    geometry = SceneGeometry.from_scene(scene)
    mi = ms.import_mitsuba()
    mi_scene = ms.load_mitsuba_scene(scene)
    rng = np.random.default_rng(7)
    origins = rng.uniform([-2.9, -1.9, 0.1], [3.9, 2.9, 2.4], (300, 3))
    free = ((np.linalg.norm(origins - [-1.2, -0.5, 1.0], axis=1) > 0.75)  # the ball
            & (np.linalg.norm(origins - [1.0, 0.5, 0.6], axis=1) > 0.9))  # the box
    origins = origins[free]
    dirs = rng.normal(size=(len(origins), 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    tri, dist = geometry.first_hit(origins, dirs)
    labels = set()
    for o, u, t, dd in zip(origins, dirs, tri, dist):
        assert t >= 0  # a closed room: every ray hits
        si = mi_scene.ray_intersect(mi.Ray3f(mi.Point3f(*o), mi.Vector3f(*u)))
        assert si.is_valid()
        assert float(si.t) == pytest.approx(dd, abs=1e-4)
        assert float(np.asarray(si.n) @ u) < 0.0  # the front (reflecting) side
        albedo = float(si.bsdf().eval_diffuse_reflectance(si)[0])
        assert albedo == pytest.approx(geometry.reflectance[t], abs=1e-6)
        labels.add(geometry.surface_names[geometry.surface_label[t]])
    assert {"room.floor", "room.ceiling", "room.walls", "boxes[0]", "meshes[0]"} <= labels


def test_comparison_runs_end_to_end(tmp_path):
    # The script's library path on a small room with a box: every number is there and
    # Mitsuba's direct light equals ours (the same sources, glass and occlusion).
    scene_file = tmp_path / "room.yaml"
    scene_file.write_text(
        "room: {min: [0, 0, 0], max: [4, 3, 2.5]}\n"
        "boxes:\n  - {center: [2.5, 1.5, 0.5], size: [0.6, 0.6, 1.0], reflectance: 0.4}\n"
        "station: {position: [1.0, 1.5, 0.10]}\n"
        "emitters:\n  - {position: [1.0, 1.5, 0.05], direction: [0, 0, 1], "
        "radiant_power_w: 1.0, pattern: !Lambertian {order: 1}}\n")
    receivers = [mc.Receiver("open", [1.5, 1.0, 1.2], [0.0, 0.0, -1.0]),
                 mc.Receiver("behind_box", [3.3, 1.5, 0.4], [-1.0, 0.0, 0.0])]
    result = mc.compare_with_mitsuba(scene_file, receivers, bounces=2, samples=1024,
                                     seeds=2, cache_dir=tmp_path / "cache")
    assert [row.receiver.name for row in result.rows] == ["open", "behind_box"]
    for row in result.rows:
        assert row.direct_mitsuba == pytest.approx(row.direct_ours, rel=1e-5, abs=1e-12)
        assert row.reference.shape == row.fast.shape == row.mitsuba.mean_w_m2.shape == (2,)
        assert np.all(row.mitsuba.mean_w_m2 > 0.0)
    assert result.rows[0].direct_ours > 0.0 and result.rows[1].direct_ours == 0.0
    as_json = mc.comparison_json(result)
    assert as_json["receivers"][1]["reflected_w_m2"]["mitsuba_standard_error"]
    assert "behind_box" in mc.format_table(result)


def test_receivers_from_presets_and_files(tmp_path):
    assert [r.name for r in mc.load_receivers("hall_downward")] == [
        "hall_1m_down", "hall_3m_down", "hall_10m_down"]
    good = tmp_path / "receivers.yaml"
    good.write_text("receivers:\n  - {name: a, position: [1, 2, 1.1], normal: [0, 0, -1]}\n"
                    "  - {position: [2, 2, 1.1], normal: [1, 0, 0]}\n")
    receivers = mc.load_receivers(str(good))
    assert [r.name for r in receivers] == ["a", "receiver_1"]
    assert receivers[1].normal == [1.0, 0.0, 0.0]
    bad = tmp_path / "bad.yaml"
    bad.write_text("receivers:\n  - {position: [1, 2], normal: [0, 0, -1]}\n")
    with pytest.raises(ValueError, match=r"receivers\[0\]"):
        mc.load_receivers(str(bad))
    bad.write_text("receivers:\n  - {positon: [1, 2, 1], normal: [0, 0, -1]}\n")
    with pytest.raises(ValueError, match="positon"):  # a typo is an error
        mc.load_receivers(str(bad))
    with pytest.raises(ValueError, match="neither a preset"):
        mc.load_receivers(str(tmp_path / "missing.yaml"))


# ----------------------------------------------------------------------------------
# The llvm_ad_rgb variant (scripts/compare_mitsuba.py --variant): skipped where it
# cannot run (it needs a libLLVM that compiles Dr.Jit's kernels, e.g. Debian 12's
# libllvm19; CI needs none of this).
# ----------------------------------------------------------------------------------


def _needs_llvm():
    if not ms.llvm_variant_works():
        pytest.skip("llvm_ad_rgb does not run here (Dr.Jit needs a libLLVM that "
                    "compiles its kernels: 19 does, Debian 12's 14 and 15 do not)")


@pytest.mark.parametrize("pattern", [sc.Lambertian(order=1.0),
                                     sc.Lambertian(half_power_angle_deg=40.0),
                                     sc.Tabulated(angles_deg=[0, 30, 100, 150],
                                                  relative_intensity=[1, 3, 0.5, 0]),
                                     sc.PaperSource(name="ir_bulb")])
def test_llvm_plugin_radiates_what_the_scalar_plugin_does(pattern):
    # The vectorised plugin's intensity, pad glass included, along random directions
    # equals the scalar plugin's (float32: 1e-4 of the peak, the table lookup's acos
    # near the axis included); its light-tracing rays carry the radiant power.
    _needs_llvm()
    mi = ms.import_mitsuba(ms.JIT_VARIANT)
    config = sc.Emitter(position=[0.0, 0.0, 1.0], direction=[0.2, 0.1, 1.0],
                        radiant_power_w=1.5, pattern=pattern)
    glass = sc.Station(position=[0.0, 0.0, 1.05], pad_size=[0.2, 0.25],
                       glass_transmittance=0.9)
    with_glass = ms.sources_from_scene(sc.Scene(station=glass, emitters=[config]))[0]
    rng = np.random.default_rng(11)
    u = rng.normal(size=(20000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    emitter = ms.point_pattern_emitter(with_glass, ms.JIT_VARIANT)
    got = np.asarray(emitter._intensity_w_sr(mi.Vector3f(u[:, 0], u[:, 1], u[:, 2])))
    expected = np.array([with_glass.intensity_w_sr(tuple(x)) for x in u])
    through_glass = [with_glass.glass.factor(with_glass.p_WS, tuple(x)) < 1.0 for x in u]
    assert sum(through_glass) > 1000  # the glass factor is exercised
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-4 * expected.max())
    free = ms.sources_from_scene(sc.Scene(emitters=[config]))[0]
    emitter = ms.point_pattern_emitter(free, ms.JIT_VARIANT)
    xi = rng.random((20000, 2))
    ray, weight = emitter.sample_ray(mi.Float(0.0), mi.Float(0.5),
                                     mi.Point2f(xi[:, 0], xi[:, 1]), mi.Point2f(0.5, 0.5))
    w = np.asarray(weight)[0]  # (3, N) lanes: the gray channels are equal
    np.testing.assert_allclose(np.linalg.norm(np.asarray(ray.d), axis=0), 1.0, atol=1e-5)
    # 4 standard errors of the mean weight
    assert abs(w.mean() - 1.5) < 4 * w.std() / math.sqrt(len(w))


def test_llvm_variant_agrees_with_scalar():
    # A room with a box and the pad glass, rendered in both variants with different
    # seeds: per bounce within 5 combined standard errors, the direct light equal to
    # float32 (1e-5).
    _needs_llvm()
    scene = sc.Scene(
        room=sc.Room(min=[0.0, 0.0, 0.0], max=[4.0, 3.0, 2.5]),
        boxes=[sc.Box(center=[2.5, 1.5, 0.5], size=[0.6, 0.6, 1.0], reflectance=0.4)],
        station=sc.Station(position=[1.0, 1.5, 0.10], glass_transmittance=0.9),
        emitters=[sc.Emitter(position=[1.0, 1.5, 0.05], direction=[0, 0, 1],
                             radiant_power_w=1.0, pattern=sc.Lambertian(order=1.0))])
    receivers = [([1.5, 1.0, 1.2], [0.0, 0.0, -1.0]), ([3.3, 1.5, 0.4], [-1.0, 0.0, 0.0])]
    results, direct = {}, {}
    for variant, first_seed in ((ms.MITSUBA_VARIANT, 0), (ms.JIT_VARIANT, 100)):
        mi_scene = ms.load_mitsuba_scene(scene, receivers, variant=variant)
        results[variant] = [mc.reflected_irradiance_by_bounce(
            mi_scene, i, 3, samples=4096, seeds=4, first_seed=first_seed)
            for i in range(len(receivers))]
        direct[variant] = [mc.mitsuba_direct_irradiance(mi_scene, p, n)
                           for p, n in receivers]
    for a, b in zip(results[ms.MITSUBA_VARIANT], results[ms.JIT_VARIANT]):
        assert b.variant == ms.JIT_VARIANT and a.variant == ms.MITSUBA_VARIANT
        combined = np.hypot(a.standard_error_w_m2, b.standard_error_w_m2)
        assert np.all(a.mean_w_m2 > 0.0)
        assert np.all(np.abs(a.mean_w_m2 - b.mean_w_m2) <= 5.0 * combined), (
            a.mean_w_m2, b.mean_w_m2, combined)
    np.testing.assert_allclose(direct[ms.JIT_VARIANT], direct[ms.MITSUBA_VARIANT],
                               rtol=1e-5, atol=1e-12)
    assert direct[ms.MITSUBA_VARIANT][0] > 0.0 and direct[ms.MITSUBA_VARIANT][1] == 0.0


def test_reference_rendering_adds_seeds_to_reach_the_target():
    # mitsuba_references.render_to_precision: seeds are added until the relative
    # standard error is at most the target, and it gives up past max_seeds.
    from aira_drake.evaluation import mitsuba_references as refs

    scene = sc.Scene(
        room=sc.Room(min=[0.0, 0.0, 0.0], max=[4.0, 3.0, 2.5]),
        emitters=[sc.Emitter(position=[1.0, 1.5, 0.05], direction=[0, 0, 1],
                             radiant_power_w=1.0, pattern=sc.Lambertian(order=1.0))])
    mi_scene = ms.load_mitsuba_scene(scene, [([2.5, 1.0, 1.2], [1.0, 0.0, 0.0])])
    first = refs.render_to_precision(mi_scene, 0, 2, samples=256, seeds=2, max_seeds=2,
                                     target_relative_se=1.0)
    worst = refs._worst_relative_se(first)
    assert first.seeds == 2 and 0.0 < worst < 1.0
    more = refs.render_to_precision(mi_scene, 0, 2, samples=256, seeds=2, max_seeds=200,
                                    target_relative_se=worst / 2.0)
    assert more.seeds > 2 and refs._worst_relative_se(more) <= worst / 2.0
    # the first two seeds are the same renders
    np.testing.assert_array_equal(more.per_seed_w_m2[:2], first.per_seed_w_m2)
    with pytest.raises(RuntimeError, match="max-seeds"):
        refs.render_to_precision(mi_scene, 0, 2, samples=256, seeds=2, max_seeds=4,
                                 target_relative_se=1e-9)


def test_stored_reference_round_trip(tmp_path):
    # scripts/compare_mitsuba.py --save-reference's library path writes what
    # load_reference reads, with a command that names the scene repository-relative.
    from aira_drake.evaluation import mitsuba_references as refs
    from aira_drake.paths import REPO_ROOT

    out = tmp_path / "tiny.json"
    stored = refs.render_reference(
        REPO_ROOT / "tests/scenes/box_on_floor.yaml", "box_on_floor_obstacles", out,
        bounces=2, samples=256, seeds=2, max_seeds=2, target_relative_se=1.0,
        lambertian_order=1.0, power_w=1.0, echo=lambda line: None)
    refs.save_reference(stored, out)
    back = refs.load_reference(out)
    assert back.case == "tiny" and back.scene_file == "tests/scenes/box_on_floor.yaml"
    assert back.variant == ms.MITSUBA_VARIANT and back.samples_per_render == 256
    assert [r.name for r in back.receivers] == [
        r.name for r in mc.load_receivers("box_on_floor_obstacles")]
    r = back.receivers[0]
    assert r.mean_w_m2.shape == r.standard_error_w_m2.shape == (2,) and r.seeds == 2
    assert r.total_w_m2 == pytest.approx(r.mean_w_m2.sum(), rel=1e-12)
    assert "scripts/compare_mitsuba.py tests/scenes/box_on_floor.yaml" in back.command
    assert "--lambertian-order 1 --power-w 1" in back.command
