"""Beyond the paper (issue 15): the detection ranges of the DC chain and the lock-in,
the DC counterpart of a lock-in scenario, and the beyond experiment's pairs."""

import dataclasses
import math

import pytest

from aira_drake.evaluation import power
from aira_drake.evaluation.paper import beyond
from aira_drake.evaluation.paper import experiments as ex
from aira_drake.evaluation.paper.grids import REPO_ROOT, load_grid, named_grid
from aira_drake.scenario import Dc, LockIn, Scenario, load_scenario, uses_lockin
from aira_drake.scene.loading import load_scene
from aira_drake.sensing import lockin, photodiode
from aira_drake.sensing.adc import lsb_v
from aira_drake.typed_yaml import SceneError

HALL = REPO_ROOT / "scenes" / "los_hall_beacon.yaml"


def test_the_dc_range_is_the_bulbs_calibration():
    """The bulb's 1.09 W is set so that one ADC step reads at 40 m (a side-facing
    photodiode through the default filters): the DC range, whose floor is that step."""
    r = beyond.detection_range_m(load_scene(HALL), Scenario(scene_file=str(HALL)), 1.0)
    assert not r.saturated and r.ambient_w_m2 == 0.0
    assert r.range_m == pytest.approx(40.0, abs=0.5)


def test_the_lockin_range_follows_its_lower_noise_floor():
    """Far out the bulb's light falls as 1 / d^2 (its pattern near the horizontal
    changes slowly), so the ranges scale as the square root of the floors: the DC
    chain's one ADC step against 3 sigma of one lock-in quadrature."""
    scene, scenario = load_scene(HALL), Scenario(scene_file=str(HALL))
    dc = beyond.detection_range_m(scene, scenario, 1.0).range_m
    params = LockIn()
    li = beyond.detection_range_m(scene, dataclasses.replace(scenario, receiver=params),
                                  1.0).range_m
    pd = photodiode.Opt101Params()
    channel = lockin.carriers([scene.emitters[0].modulation])[0]
    floor_li = beyond.SNR * float(lockin.quadrature_noise_rms_v(
        params, pd, [0.0], channel.frequency_hz)[0]) / lockin.carrier_gain(channel, pd, params)
    floor_dc = lsb_v(photodiode.AdcParams())
    assert li > dc
    assert li / dc == pytest.approx(math.sqrt(floor_dc / floor_li), rel=0.03)


def test_full_sun_saturates_the_dc_chain_not_the_lockin_at_100_kohm():
    scenario = load_scenario(REPO_ROOT / "scenes" / "scenarios" / "lockin_sun.yaml")
    scene = load_scene(REPO_ROOT / "scenes" / "outdoor_sun.yaml")
    dc = beyond.detection_range_m(scene, ex.dc_counterpart(scenario), 1.0)
    li = beyond.detection_range_m(scene, scenario, 1.0)
    assert dc.saturated and dc.range_m == 0.0
    assert not li.saturated and 6.0 < li.range_m < 40.0
    assert li.ambient_w_m2 == dc.ambient_w_m2 > 1.0
    one_mohm = dataclasses.replace(scenario, receiver=LockIn())
    assert beyond.detection_range_m(scene, one_mohm, 1.0).saturated  # clipped


def test_the_dc_counterpart_reads_the_same_scenario_with_the_papers_chain():
    relay = load_scenario(REPO_ROOT / "scenes" / "scenarios" / "nlos_env3_relay.yaml")
    dc = ex.dc_counterpart(relay)
    assert isinstance(dc.receiver, Dc) and not uses_lockin(dc)
    assert dc.relays == [] and dc.target_emitter == ""
    assert dc.scene_file == relay.scene_file and dc.rig == relay.rig
    own = ex.dc_counterpart(relay, "scenes/scenarios/nlos_env3_dc.yaml")
    assert own.scene_file.endswith("nlos_env3.yaml") and not uses_lockin(own)


def test_the_beyond_experiment_flies_each_case_with_both_receivers():
    grid = load_grid(named_grid("quick"))
    labels = ex.beyond_labels(grid)
    episodes = ex.experiment_episodes(grid, "beyond")
    assert len(episodes) == len(labels) == 2 * sum(
        len(c.starts) * len(c.seeds) for c in grid.beyond.cases)
    for episode in episodes:
        name, side = labels[episode.key]
        assert uses_lockin(episode.scenario) == (side == "lockin")
        assert episode.scenario.duration_s == grid.beyond.duration_s
    assert {n for n, _ in labels.values()} == {c.name for c in grid.beyond.cases}


def test_a_bad_beyond_case_names_the_key(tmp_path):
    bad = tmp_path / "grid.yaml"
    bad.write_text("beyond:\n  cases:\n    - {name: x, scenario: scenes/nowhere.yaml, "
                   "starts: [a], seeds: [1]}\n")
    with pytest.raises(SceneError, match=r"beyond.cases\[0\].scenario: no such file"):
        load_grid(bad)
    bad.write_text("beyond:\n  cases:\n    - {scenario: scenes/scenarios/lockin_sun.yaml}\n")
    with pytest.raises(SceneError, match=r"beyond.cases\[0\]: needs a name"):
        load_grid(bad)


def test_the_lockin_budget_swaps_the_adc_for_the_microcontroller():
    dc = power.photodiode_budget("aira", 3, servo=True, servo_moving_fraction=0.2)
    li = beyond.lockin_budget("aira", 3, servo=True, servo_moving_fraction=0.2)
    assert li.power_of(power.ADS1115) == 0.0
    assert li.total_w == pytest.approx(dc.total_w - dc.power_of(power.ADS1115)
                                       + beyond.LOCKIN_MCU.power_w)
    drive = beyond.bulb_drive(load_scene(HALL))
    assert drive["peak_w"] == pytest.approx(2.0 * drive["average_w"])  # 50 % duty
