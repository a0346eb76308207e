"""scripts/irradiance.py and scripts/light_field.py in a subprocess, plus the light-field
library they call."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from aira_drake.light import emitters
from aira_drake.light import light_field as lf
from aira_drake.scene import schema as sc
from aira_drake.scene.loading import load_scene

REPO = Path(__file__).resolve().parents[2]
LOS_HALL = REPO / "scenes" / "los_hall.yaml"
LAMBERTIAN = REPO / "tests" / "scenes" / "lambertian_room.yaml"


def run_script(name: str, *args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(REPO / "scripts" / name), *map(str, args)],
                          cwd=REPO, capture_output=True, text=True, timeout=120)


def irradiance_json(scene, at, normal, *options) -> dict:
    proc = run_script("irradiance.py", scene, "--at", *at, "--normal", *normal, *options,
                      "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def direct_closed_form(p_S, p, n, intensity_w_sr_of_theta, t_glass) -> float:
    """E = I(theta) cos(psi) / d^2 * T_glass for an axis along +z."""
    v = np.asarray(p, float) - p_S
    d = np.linalg.norm(v)
    n = np.asarray(n, float) / np.linalg.norm(n)
    cos_theta = v[2] / d
    cos_psi = max(0.0, float(-n @ v) / d)
    return intensity_w_sr_of_theta(math.acos(cos_theta)) * cos_psi / d**2 * t_glass


@pytest.mark.parametrize("at, normal, through_glass", [
    ((0.3, 0.2, 1.2), (0.0, 0.0, -1.0), True),
    ((3.0, -1.0, 0.5), (-1.0, 0.2, -0.3), False),
])
def test_irradiance_matches_lambertian_closed_form(at, normal, through_glass):
    # the closed form is the direct light alone: ask for no reflections
    out = irradiance_json(LAMBERTIAN, at, normal, "--bounces", 0)
    assert set(out) == {"direct_w_m2", "reflected_w_m2", "total_w_m2", "bounces", "method"}
    assert out["reflected_w_m2"] == [] and out["bounces"] == 0
    assert out["method"] == "direct_only"
    # tests/scenes/lambertian_room.yaml: m = 2, P = 0.5 W at (0, 0, 0.05), glass 0.95
    m, power = 2.0, 0.5
    p_S = np.array([0.0, 0.0, 0.05])
    # the segment crosses z = 0.1 at 0.05 / (z - 0.05) of the way: inside the pad or not
    s = 0.05 / (at[2] - 0.05)
    inside = abs(at[0] * s) <= 0.10 and abs(at[1] * s) <= 0.125
    assert inside == through_glass
    expected = direct_closed_form(
        p_S, at, normal, lambda th: (m + 1) / (2 * math.pi) * power * math.cos(th) ** m,
        0.95 if inside else 1.0)
    assert out["direct_w_m2"] == pytest.approx(expected, rel=5e-3)
    assert out["total_w_m2"] == pytest.approx(out["direct_w_m2"], rel=1e-12)


def test_irradiance_matches_default_scene_with_paper_bulb():
    at, normal = (0.5, 0.0, 1.1), (0.0, 0.0, -1.0)
    out = irradiance_json(LOS_HALL, at, normal, "--bounces", 0)  # the direct closed form
    scene = load_scene(LOS_HALL)
    config = scene.emitters[0]
    pattern = emitters.make_pattern(config.pattern)
    expected = direct_closed_form(
        np.asarray(config.position, float), at, normal,
        lambda th: config.radiant_power_w * float(pattern.intensity_per_watt(th)),
        scene.station.glass_transmittance)  # 0.5 m off at 1.1 m: through the pad
    assert out["direct_w_m2"] == pytest.approx(expected, rel=5e-3)


def barry_first_bounce(scene, p, n, cell_m=0.05) -> float:
    """Independent first-bounce quadrature (Barry et al. 1993, optics.md): every room
    face on a cell_m grid, E0 from the direct transport, rho E0 / pi cos(beta)
    cos(psi) / d^2 dA, no patches, no polygon kernel."""
    from aira_drake.scene.geometry import SceneGeometry
    from aira_drake.light.direct import direct_irradiance

    geometry = SceneGeometry.from_scene(scene, room_cell_m=cell_m)
    y = geometry.mesh.triangles_center
    ny = geometry.mesh.face_normals
    area = geometry.mesh.area_faces
    E0 = direct_irradiance(geometry, emitters.emitters_from_scene(scene), y, ny)
    d = np.asarray(p, float) - y
    d2 = (d * d).sum(1)
    n = np.asarray(n, float) / np.linalg.norm(n)
    cos_b = np.maximum((d * ny).sum(1), 0.0) / np.sqrt(d2)
    cos_p = np.maximum(-(d @ n), 0.0) / np.sqrt(d2)
    return float((geometry.reflectance * E0 / math.pi * cos_b * cos_p / d2 * area).sum())


def test_irradiance_bounces_per_order(tmp_path):
    # tilted up: sees the ceiling the order-2 source (pointing up) lights
    at, normal = (1.0, 0.5, 1.2), (0.6, 0.0, 0.8)
    cache = tmp_path / "cache"
    options = ("--bounces", 2, "--reference", "--cache-dir", cache)
    out = irradiance_json(LAMBERTIAN, at, normal, *options)
    assert out["method"] == "reference" and out["bounces"] == 2
    direct, orders = out["direct_w_m2"], out["reflected_w_m2"]
    assert len(orders) == 2 and all(e > 0.0 for e in orders)
    assert out["total_w_m2"] == pytest.approx(direct + sum(orders), rel=1e-12)
    assert direct == irradiance_json(LAMBERTIAN, at, normal, "--bounces", 0)["direct_w_m2"]
    # order 1 of the brute-force gather against an independent quadrature over the
    # room's faces
    scene = load_scene(LAMBERTIAN)
    assert orders[0] == pytest.approx(barry_first_bounce(scene, at, normal), rel=0.02)
    # the precomputation went to the cache and is reused, with the same answer
    assert len(list(cache.glob("reflections-*.npz"))) == 1
    assert irradiance_json(LAMBERTIAN, at, normal, *options) == out
    human = run_script("irradiance.py", LAMBERTIAN, "--at", *at, "--normal", *normal,
                       *options)
    assert human.returncode == 0 and "reflected [" in human.stdout
    assert f"{orders[0]:.6g}" in human.stdout and "brute-force" in human.stdout


def test_irradiance_defaults_to_three_bounces_on_the_flights_fast_path(tmp_path):
    from aira_drake.light.scene_reflections import scene_reflections
    from aira_drake.scene.geometry import SceneGeometry

    at, normal = (1.0, 0.5, 1.2), (0.6, 0.0, 0.8)
    cache = tmp_path / "cache"
    out = irradiance_json(LAMBERTIAN, at, normal, "--cache-dir", cache)
    assert out["method"] == "fast" and out["bounces"] == 3
    assert len(out["reflected_w_m2"]) == 3
    # what the landing simulation's photodiodes receive (LightTransport's call), from
    # the precomputation the script cached
    scene = load_scene(LAMBERTIAN)
    model = scene_reflections(SceneGeometry.from_scene(scene),
                              emitters.emitters_from_scene(scene), 3, cache_dir=cache)
    assert model.from_cache
    flight = float(model.reflected_total(np.array([at]), np.array([normal]))[0])
    assert sum(out["reflected_w_m2"]) == pytest.approx(flight, rel=1e-9)
    # the brute-force gather: the same direct light, reflections within the fast
    # path's error (a few per cent here)
    reference = irradiance_json(LAMBERTIAN, at, normal, "--reference", "--cache-dir", cache)
    assert reference["direct_w_m2"] == out["direct_w_m2"]
    assert sum(out["reflected_w_m2"]) == pytest.approx(sum(reference["reflected_w_m2"]),
                                                       rel=0.05)
    human = run_script("irradiance.py", LAMBERTIAN, "--at", *at, "--normal", *normal,
                       "--cache-dir", cache)
    assert human.returncode == 0 and "3 bounces, fast path" in human.stdout


def test_irradiance_human_line_and_bad_bounces():
    proc = run_script("irradiance.py", LOS_HALL, "--at", 0, 0, 1, "--normal", 0, 0, -1,
                      "--bounces", 0)
    assert proc.returncode == 0 and "W/m^2" in proc.stdout and "direct" in proc.stdout
    assert "(direct light only)" in proc.stdout
    proc = run_script("irradiance.py", LOS_HALL, "--at", 0, 0, 1, "--normal", 0, 0, -1,
                      "--bounces", -1, "--json")
    assert proc.returncode == 2
    assert "bounces must be >= 0" in proc.stderr and proc.stdout == ""
    assert "Traceback" not in proc.stderr
    proc = run_script("irradiance.py", LOS_HALL, "--at", 0, 0, 1, "--normal", 0, 0, -1,
                      "--bounces", 0, "--reference")
    assert proc.returncode == 2 and "--reference" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_scene_exits_2_with_the_message(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("room: {min: [0, 0, 0], max: [1, 1, 1], colour: red}\n")
    for proc in (run_script("irradiance.py", bad, "--at", 0.5, 0.5, 0.5,
                            "--normal", 0, 0, 1, "--json"),
                 run_script("light_field.py", bad, "--height", 0.5,
                            "--out", tmp_path / "x.png")):
        assert proc.returncode == 2
        assert str(bad) in proc.stderr and "room.colour" in proc.stderr
        assert "unknown key" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.png").exists()


def read_png(path: Path) -> np.ndarray:
    import matplotlib.image

    assert path.is_file() and path.stat().st_size > 20_000
    return matplotlib.image.imread(path)


def test_light_field_script_writes_png(tmp_path):
    out = tmp_path / "map.png"
    proc = run_script("light_field.py", LOS_HALL, "--height", 1.1, "--resolution", 41,
                      "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert "peak" in proc.stdout and str(out) in proc.stdout
    img = read_png(out)
    assert img.shape[0] > 300 and img.shape[1] > 2 * img.shape[0]  # map + 2 sections
    assert img[..., :3].std() > 0.05  # not a blank canvas


def test_light_field_compare_sources_writes_four_columns(tmp_path):
    out = tmp_path / "sources.png"
    proc = run_script("light_field.py", LOS_HALL, "--height", 0.5, "--resolution", 41,
                      "--compare-sources", "--out", out)
    assert proc.returncode == 0, proc.stderr
    for name in sc.PAPER_SOURCE_NAMES:
        assert name in proc.stdout
    img = read_png(out)
    assert img.shape[1] > 1.8 * img.shape[0]  # four columns of map over cross-section
    assert img[..., :3].std() > 0.05


@pytest.fixture(scope="module")
def source_maps():
    scene = load_scene(LOS_HALL)
    return lf.compare_paper_sources(scene, height_m=0.5, extent_m=1.0, resolution=21,
                                    section_samples=201)


def test_paper_source_shapes(source_maps):
    by_name = {m.label: m for m in source_maps}
    assert list(by_name) == list(sc.PAPER_SOURCE_NAMES)
    for name, fmap in by_name.items():
        centre = len(fmap.section_s_m) // 2
        assert fmap.section_s_m[centre] == 0.0
        for section in (fmap.x_section_w_m2, fmap.y_section_w_m2):
            peak = int(np.argmax(section))
            if name == "ir_bulb":  # single central peak, monotone falling outwards
                assert peak == centre
                assert np.all(np.diff(section[centre:]) <= 1e-15)
            else:  # a ring: the centre is a local minimum well below the peaks
                assert abs(fmap.section_s_m[peak]) > 0.02
                assert section[centre] < 0.75 * section[peak]
                assert section[centre] < section[centre + 1]
    # the lenses push the ring outwards
    ring = [abs(by_name[n].section_s_m[np.argmax(by_name[n].x_section_w_m2)])
            for n in ("vcsel_no_lens", "vcsel_lens1", "vcsel_lens2")]
    assert ring[0] < ring[1] < ring[2]


def test_side_normals_face_the_station():
    pts = np.array([[1.0, 0.0, 1.0], [0.0, -2.0, 0.5], [0.0, 0.0, 1.0]])
    n = lf.receiver_normals(pts, "side", [0.0, 0.0])
    np.testing.assert_allclose(n, [[-1, 0, 0], [0, 1, 0], [1, 0, 0]])
    np.testing.assert_allclose(lf.receiver_normals(pts, "down", [0, 0]),
                               np.tile([0, 0, -1.0], (3, 1)))
    with pytest.raises(ValueError):
        lf.receiver_normals(pts, "up", [0, 0])


def test_irradiance_photodiode_reading(tmp_path):
    """--photodiode: the flights' receiver, OPT101 and ADC at one point."""
    from aira_drake.light import spectra
    from aira_drake.sensing import photodiode

    at, normal = (0.6, 0.2, 1.1), (0.0, 0.0, -1.0)
    plain = irradiance_json(LAMBERTIAN, at, normal, "--bounces", 0)["direct_w_m2"]
    # a scenario with bare, ideal photodiodes: the reading is the plain irradiance times
    # the bulb's weight on a bare OPT101, through the OPT101's gain
    scenario = tmp_path / "bare.yaml"
    scenario.write_text(f"scene_file: {LAMBERTIAN}\nfilters: []\n"
                        "filter_angle_shift: false\npackage_window: false\n")
    bare = irradiance_json(LAMBERTIAN, at, normal, "--bounces", 0, "--photodiode", scenario)
    weight = float(spectra.spectral_weight(spectra.ir_bulb_spectrum(), []))
    assert bare["direct_w_m2"] == pytest.approx(weight * plain, rel=1e-12)
    assert bare["reflected_w_m2"] == [] and bare["method"] == "direct_only"
    opt101, adc = photodiode.Opt101Params(), photodiode.AdcParams()
    gain = opt101.responsivity_a_w * opt101.active_area_m2 * opt101.feedback_resistance_ohm
    assert bare["signal_v"] == pytest.approx(gain * bare["effective_irradiance_w_m2"])
    assert abs(bare["reading_v"] - bare["output_v"]) <= 0.5 * bare["lsb_v"] + 1e-12
    assert bare["reading_v"] / bare["lsb_v"] == pytest.approx(
        round(bare["reading_v"] / bare["lsb_v"]), abs=1e-9)
    # the default scenario's filters: the stack's weight, and its noise at the data rate
    default = irradiance_json(LAMBERTIAN, at, normal, "--bounces", 0, "--photodiode")
    assert default["data_rate_sps"] == adc.data_rate_sps
    assert default["direct_w_m2"] < 0.8 * bare["direct_w_m2"]
    fast = irradiance_json(LAMBERTIAN, at, normal, "--bounces", 0, "--photodiode",
                           "--data-rate", 860)
    assert fast["data_rate_sps"] == 860 and fast["noise_v_rms"] > 1.5 * default["noise_v_rms"]
    assert fast["direct_w_m2"] == default["direct_w_m2"]
    bad = run_script("irradiance.py", LAMBERTIAN, "--at", *at, "--normal", *normal,
                     "--bounces", 0, "--photodiode", "--data-rate", 100)
    assert bad.returncode == 2 and "data_rate_sps" in bad.stderr
    human = run_script("irradiance.py", LAMBERTIAN, "--at", *at, "--normal", *normal,
                       "--bounces", 0, "--photodiode")
    assert human.returncode == 0 and "uV rms at 250 SPS" in human.stdout
