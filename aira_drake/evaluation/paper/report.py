"""The comparison report of a paper run (``scripts/report.py``, and the ``report``
stage of systems.run.paper): every simulated number is computed here from the rows and
light results on disk (paper.results_dir), never typed in.

write_report writes ``report.md`` and, beside it, ``report.json``: one object per paper
value (report_entries), with the same verdict as the markdown table and, for each
disagreement, its likely reason and a computed sensitivity (paper.sensitivity).
"""

import dataclasses
import datetime
import json
from pathlib import Path

from aira_drake.evaluation import power
from aira_drake.evaluation.paper import beyond
from aira_drake.evaluation.paper import metrics as pm
from aira_drake.evaluation.paper import sensitivity as sv
from aira_drake.evaluation.paper.experiments import unavailable_rigs
from aira_drake.evaluation.paper.figures import FIGURES, operating_ranges
from aira_drake.evaluation.paper.grids import PaperGrid, repo_path
from aira_drake.evaluation.paper.reasons import NOT_COMPUTED, REASONS
from aira_drake.evaluation.paper.results_dir import (experiment_rows, load_light_results,
                                                     load_trajectories, read_manifest)
from aira_drake.evaluation.paper.values import PAPER_VALUES, PaperValue
from aira_drake.light.reflections.settings import TRANSPORT_VERSION
from aira_drake.scenario import Scenario
from aira_drake.scene.loading import load_scene
from aira_drake.vehicle.airframe import vehicle_params

# sim / paper within +-30 % (issue 13): "agrees". The paper's numbers are means of a few
# real flights, read off as "around" or "approximately"; 30 % is the choice.
AGREE_LOW, AGREE_HIGH = 0.7, 1.3
MIN_COVERAGE = 0.5  # a mean time or error needs touchdowns in half the episodes
REPORT_JSON = "report.json"  # written beside report.md

# How each paper value is compared: a ratio band, a bound, or an order of magnitude.
COMPARISON = {"npd_time_gap": "at_most", "lf_error_ratio": "at_least",
              "power_per_pd": ("between", 1e-6, 1e-3), "power_vision": ("between", 1e-3, 1.0),
              # success counts out of 10: within one run of the paper's count
              **{f"nlos_env{k}": ("within", 1.0) for k in range(1, 6)}}

def ratio_agrees(ratio: float | None) -> bool:
    """Whether simulated / paper lies within +-30 % (the band's edges agree)."""
    tolerance = 1e-9  # 0.7 * v / v is not always 0.7 in floating point
    return ratio is not None and AGREE_LOW - tolerance <= ratio <= AGREE_HIGH + tolerance


def comparison_text(key: str) -> str:
    """How the paper value `key` is compared, as report.json's `comparison` says."""
    kind = COMPARISON.get(key, "ratio")
    if kind == "at_most":
        return "simulated <= paper (the paper states an upper bound)"
    if kind == "at_least":
        return "simulated > paper (the paper states a lower bound)"
    if isinstance(kind, tuple) and kind[0] == "within":
        return f"|simulated - paper| <= {kind[1]:g} (a success count of ten runs)"
    if isinstance(kind, tuple):
        return f"{kind[1]:g} <= simulated <= {kind[2]:g} (an order of magnitude)"
    return f"{AGREE_LOW:g} <= simulated / paper <= {AGREE_HIGH:g} (within +-30 %)"


@dataclasses.dataclass
class Quantity:
    paper: PaperValue
    simulated: float | None
    command: str
    note: str = ""  # why the value is missing
    detail: str = ""  # what it was computed from (touchdowns of episodes, runs)
    # Fraction of the episodes behind a mean that touched down: a mean over a few
    # touchdowns of many episodes does not stand for the method.
    coverage: float = 1.0
    rows: list = dataclasses.field(default_factory=list, repr=False)  # the episodes behind it

    @property
    def ratio(self) -> float | None:
        if self.simulated is None or self.paper.value == 0:
            return None
        return self.simulated / self.paper.value

    @property
    def verdict(self) -> str:
        if self.simulated is None:
            return "not available"
        if self.coverage < MIN_COVERAGE:
            return "disagrees (most episodes did not touch down)"
        return "agrees" if value_agrees(self.paper.key, self.simulated,
                                        self.paper.value) else "disagrees"

    @property
    def agrees(self) -> bool:
        return self.verdict == "agrees"

    @property
    def disagrees(self) -> bool:
        return self.verdict.startswith("disagrees")


def value_agrees(key: str, simulated: float, paper: float) -> bool:
    """The comparison of COMPARISON (a ratio band by default) for paper value `key`."""
    kind = COMPARISON.get(key, "ratio")
    if kind == "at_most":
        return simulated <= paper
    if kind == "at_least":
        return simulated > paper
    if isinstance(kind, tuple) and kind[0] == "within":
        return abs(simulated - paper) <= kind[1] + 1e-9
    if isinstance(kind, tuple):
        return kind[1] <= simulated <= kind[2]
    if paper == 0:
        return simulated == 0
    return ratio_agrees(simulated / paper)


def _by_prefix(table: dict, key: str) -> str:
    """table's entry for key: the longest prefix of it, then los_*_time / los_*_error."""
    for prefix in sorted(table, key=len, reverse=True):
        if key == prefix or key.startswith(prefix):
            return table[prefix]
    for suffix in ("time", "error"):
        if key.startswith("los_") and key.endswith("_" + suffix):
            return table.get(f"los_{suffix}", "")
    return ""


def _reason(key: str) -> str:
    return _by_prefix(REASONS, key)


LIGHT_BOUNDARY_KEYS = ("tilt_side_beyond", "tilt_down_within", "yaw_side_lower",
                       "yaw_down_upper")


def _law_speed_limits(rig: str) -> list:
    """[(scenario field, m/s, phases it sets, assumption)] of the rig's law as the paper
    grid flies it: Scenario() defaults (experiments.experiment_sweeps sets no tuning)."""
    defaults = Scenario()
    cap_bound = ("as if all of the centring were flown at the cap: optimistic, as the "
                 "gain-limited approach and the equal-readings hold do not shrink")
    if rig == "apriltag":
        return [("apriltag.descend_speed_m_s", defaults.apriltag.descend_speed_m_s,
                 sv.DESCENT_PHASES, ""),
                ("apriltag.max_speed_m_s", defaults.apriltag.max_speed_m_s,
                 sv.CENTRING_PHASES, cap_bound)]
    return [("guidance.descent.speed_m_s", defaults.guidance.descent.speed_m_s,
             sv.DESCENT_PHASES, ""),
            ("guidance.centring.speed_max_m_s", defaults.guidance.centring.speed_max_m_s,
             sv.CENTRING_PHASES, cap_bound)]


def sensitivities(grid: PaperGrid, quantities) -> dict:
    """paper key -> [sv.Sensitivity] for every disagreeing quantity. The light scan
    runs once, and only when a light boundary disagrees."""
    disagreeing = [q for q in quantities if q.disagrees]
    keys = {q.paper.key for q in disagreeing}
    need_tilt = bool(keys & {"tilt_side_beyond", "tilt_down_within"})
    need_yaw = bool(keys & {"yaw_side_lower", "yaw_down_upper"})
    scanned = []
    if need_tilt or need_yaw:
        scanned = sv.light_boundaries_by_exponent(load_scene(repo_path(grid.scene)),
                                                  grid.tilt, grid.yaw, tilt=need_tilt,
                                                  yaw=need_yaw)
    return {q.paper.key: _sensitivity(q, scanned) for q in disagreeing}


def _sensitivity(q: Quantity, scanned) -> list:
    key = q.paper.key
    if q.coverage < MIN_COVERAGE:
        return [sv.not_computed(f"most episodes did not touch down ({q.detail}): what "
                                "would make them land needs new flights, not a rescaling "
                                "of the few that did")]
    if key.endswith("_time") and q.rows:
        rigs = sorted({r["rig"] for r in q.rows})
        vehicles = sorted({r["vehicle"] for r in q.rows})
        if len(rigs) != 1 or len(vehicles) != 1:
            return [sv.not_computed("the episodes fly several rigs or vehicles ("
                                    + ", ".join(rigs + vehicles) + ")")]
        limit = vehicle_params(vehicles[0]).max_speed_m_s
        return [sv.landing_time_sensitivity(q.rows, q.paper.value, field, speed, phases,
                                            assumption, limit)
                for field, speed, phases, assumption in _law_speed_limits(rigs[0])]
    if key in LIGHT_BOUNDARY_KEYS:
        return [sv.exponent_sensitivity(
            scanned, key, lambda v: value_agrees(key, v, q.paper.value))]
    why = _by_prefix(NOT_COMPUTED, key)
    return [sv.not_computed(why or "no cheap computation for this quantity")]


def report_entries(quantities, sensitivity_of: dict) -> list[dict]:
    """report.json: one object per paper value, verdicts as in report.md."""
    entries = []
    for q in quantities:
        key = q.paper.key
        comparison = comparison_text(key)
        if q.rows:
            comparison += (f"; a mean over touchdowns in fewer than {MIN_COVERAGE:.0%} of "
                           "its episodes disagrees")
        entries.append({
            "key": key, "quantity": q.paper.quantity, "figure": q.paper.figure,
            "paper": q.paper.value, "simulated": q.simulated, "unit": q.paper.unit,
            "ratio": q.ratio, "comparison": comparison, "agrees": q.agrees,
            "verdict": q.verdict, "note": q.note, "detail": q.detail,
            "coverage": q.coverage, "inferred": q.paper.inferred,
            "source": f"{q.paper.section}: {q.paper.quote}",
            "reason": _reason(key) if q.disagrees else None,
            "sensitivity": ([s.as_dict() for s in sensitivity_of.get(key, [])]
                            if q.disagrees else None),
        })
    return entries


def _sensitivity_lines(q: Quantity, found: list) -> list[str]:
    lines = []
    for s in found:
        if not s.computed:
            lines.append(f"- {q.paper.quantity}: sensitivity not computed: {s.method}.")
            continue
        source = ("no source (see 'Speed limits' above)"
                  if s.supported == sv.LAW_SPEEDS_UNSOURCED else s.supported or "-")
        unit = f" {s.unit}" if s.unit else ""
        if s.needed is None:
            lines.append(f"- {q.paper.quantity}: no value of {s.parameter} (now "
                         f"{s.current:g}{unit}) matches the paper: {s.method}.")
        else:
            lines.append(f"- {q.paper.quantity}: {s.parameter} would have to be "
                         f"{s.needed:.3g}{unit} (now {s.current:g}{unit}): {s.method}. "
                         f"Source: {source}.")
    return lines


def _servo_fraction(out_dir) -> tuple[float, str]:
    tracks = load_trajectories(out_dir, "los").get("aira", [])
    if not tracks:
        return 0.2, "assumed 0.2 (no AIRA trajectory recorded)"
    tr = tracks[0]
    f = power.servo_moving_fraction(tr["tilt"], tr["t_tilt"])
    return f, f"measured from one AIRA flight's tilt log: {f:.2f}"


def simulated_quantities(grid: PaperGrid, out_dir, command_prefix: str) -> list[Quantity]:
    out = Path(out_dir)
    light = load_light_results(out)
    by_source = pm.group_by(experiment_rows(grid, out, "light_field"), "light_source")
    vcsel = [r for s, rows in by_source.items() if s != "ir_bulb" for r in rows]
    npd = pm.group_by(experiment_rows(grid, out, "num_pd"), "rig")
    los = pm.group_by(experiment_rows(grid, out, "los"), "rig")
    ranges = operating_ranges(grid, out)
    nlos = pm.group_by(experiment_rows(grid, out, "nlos"), "scene")
    unavailable = set(unavailable_rigs(grid))

    def cmd(stage):
        return f"`{command_prefix} --only {stage}`"

    def ratio_or_none(a, b):
        return None if a is None or b in (None, 0) else a / b

    details, coverage, rows_of = {}, {}, {}

    def counted(key, rows):
        rows_of[key] = rows
        n_touch = sum(map(pm.is_touchdown, rows))
        details[key] = f"{n_touch} touchdowns of {len(rows)} episodes"
        coverage[key] = n_touch / len(rows) if rows else 0.0
        return rows

    def los_value(rig, column):
        key = f"los_{rig}_{column}"
        rows = counted(key, pm.rows_within(los.get(rig, []), ranges.get(rig)))
        return (pm.mean_landing_time_s(rows) if column == "time"
                else pm.mean_landing_error_m(rows))

    values = {
        "lf_bulb_time": pm.mean_landing_time_s(counted("lf_bulb_time",
                                                       by_source.get("ir_bulb", []))),
        "lf_vcsel_time": pm.mean_landing_time_s(counted("lf_vcsel_time", vcsel)),
        "lf_error_ratio": ratio_or_none(pm.mean_landing_error_m(vcsel),
                                        pm.mean_landing_error_m(by_source.get("ir_bulb", []))),
        "npd_arpd3_time": pm.mean_landing_time_s(counted("npd_arpd3_time",
                                                         npd.get("arpd3", []))),
        "npd_arpd16_time": pm.mean_landing_time_s(counted("npd_arpd16_time",
                                                          npd.get("arpd16", []))),
        "range_aira": ranges.get("aira"), "range_arpd6": ranges.get("arpd6"),
        "range_apriltag": ranges.get("apriltag"),
        "range_ratio": ratio_or_none(ranges.get("aira"), ranges.get("apriltag")),
    }
    coverage["lf_error_ratio"] = coverage.get("lf_vcsel_time", 1.0)
    rows_of["lf_error_ratio"] = vcsel
    details["lf_error_ratio"] = details.get("lf_vcsel_time", "")
    farthest = max(grid.range.distances_m)
    for rig in ("aira", "arpd6", "apriltag"):
        if ranges.get(rig) is not None and ranges[rig] >= farthest - 1e-9:
            details[f"range_{rig}"] = "the grid's farthest distance: a lower bound"
    a3, a16 = values["npd_arpd3_time"], values["npd_arpd16_time"]
    values["npd_time_gap"] = None if a3 is None or a16 is None else a3 - a16
    for rig in ("arpd3", "arpd6", "apriltag"):
        values[f"los_{rig}_time"] = los_value(rig, "time")
        values[f"los_{rig}_error"] = los_value(rig, "error")
    if light is not None:
        values["tilt_side_beyond"] = light["tilt"]["side_beyond_m"]
        values["tilt_down_within"] = light["tilt"]["down_within_m"]
        side, down = light["yaw"]["side_band_m"], light["yaw"]["down_band_m"]
        values["yaw_side_lower"] = side[0] if side else None
        values["yaw_side_max"] = side[1] if side else None
        values["yaw_down_upper"] = down[1] if down else None
        if side and side[1] is not None and side[1] >= max(grid.yaw.range_distances_m) - 1e-9:
            details["yaw_side_max"] = "the grid's farthest distance: a lower bound"
    for k in range(1, 6):
        rows = nlos.get(f"nlos_env{k}.yaml", [])
        values[f"nlos_env{k}"] = 10.0 * pm.success_fraction(rows) if rows else None
        details[f"nlos_env{k}"] = f"{sum(map(pm.is_success, rows))} of {len(rows)} runs"
    fraction, _ = _servo_fraction(out)
    budgets = {b.method: b for b in power.sensing_budgets(fraction)}
    values["power_per_pd"] = power.OPT101.power_w
    values["power_vision"] = budgets["apriltag (Pi camera + Pi Zero 2 W)"].total_w

    stage_of = {"lf": "light_field", "npd": "num_pd", "tilt": "light", "yaw": "light",
                "los": "los", "range": "range", "nlos": "nlos", "power": "report"}
    quantities = []
    for pv in PAPER_VALUES:
        stage = stage_of[pv.key.split("_", 1)[0]]
        note = ""
        if values.get(pv.key) is None and "apriltag" in pv.key and "apriltag" in unavailable:
            note = "not available: rig 'apriltag' is not in aira_drake.guidance.rigs yet"
        elif values.get(pv.key) is None:
            note = "not available in this run (" + details.get(pv.key, "no rows") + ")"
        quantities.append(Quantity(pv, values.get(pv.key), cmd(stage), note,
                                   details.get(pv.key, ""), coverage.get(pv.key, 1.0),
                                   rows_of.get(pv.key, [])))
    return quantities


def _num(value):
    return "—" if value is None else f"{value:.3g}"


FIGURE_TEXT = {
    1: "Light-field comparison: ArPD6 from every start of one quadrant at 1.1 m, once per "
       "light source (heat maps: landing error, landing time; bottom: example paths).",
    2: "Number of photodiodes (ArPD3 to ArPD16, bulb): heat maps, example paths and "
       "landing-time distributions.",
    3: "Photodiode tilt against the reading at several ground distances, 1 m high "
       "(direct light, free field), and the tilt of the largest reading.",
    4: "360 deg yaw sweeps at 1.2 m of a side-facing (0 deg) and a downward (90 deg) PD, "
       "and the rms azimuth error of one noisy turn against distance.",
    5: "Estimated movement directions at 1 m (ArPD vector from noisy readings; camera "
       "rigs: the first metres flown) and the CDF of direction error inside each "
       "method's operating range (figure 7).",
    6: "End-to-end LOS landings within each method's operating range: landing scatter, "
       "error CDF, landing time against ground distance per height.",
    7: "Operating range: fraction landed on the pad against ground distance at 1 m, and "
       "the largest distance that lands reliably.",
    8: "NLOS: example AIRA paths (3 reflection bounces) and successes per environment.",
}


def write_report(grid: PaperGrid, out_dir) -> Path:
    out = Path(out_dir)
    manifest = read_manifest(out)
    prefix = manifest.get("command_prefix", f"python scripts/paper.py --grid {grid.name} "
                          f"--out {out}")
    quantities = simulated_quantities(grid, out, prefix)
    sensitivity_of = sensitivities(grid, quantities)
    lines = [f"# AIRA-Drake against the AIRA paper ({grid.name} grid)", "",
             f"Generated {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC "
             f"by `{manifest.get('command', prefix)}`.",
             f"Stage wall times (s): {manifest.get('stage_wall_s', {})}.",
             f"Rigs not available (left out of every figure): "
             f"{', '.join(manifest.get('unavailable_rigs', [])) or 'none'}.", "",
             "Definitions: a *success* lands on the 20 x 25 cm pad; *landing time* is from "
             "the start to touchdown (for ArPD rigs the whole flight is the final leg); the "
             f"*operating range* is the largest grid distance at 1 m height where at least "
             f"{grid.range.reliable_fraction:.0%} of the trials succeed, and every nearer "
             f"distance too. A value *agrees* when simulated / paper lies in "
             f"[{AGREE_LOW}, {AGREE_HIGH}], within +-30 % (bounds and orders of magnitude "
             "as marked; NLOS success counts within one run of ten); a "
             f"mean time or error over fewer than {MIN_COVERAGE:.0%} touchdowns of its "
             "episodes disagrees. No parameter was tuned to any number below. "
             "`report.json` beside this file holds the same table, and for each "
             "disagreement its reason and sensitivity: which parameter would have to "
             "change, to what, and whether a source supports that value "
             "(aira_drake/evaluation/paper/sensitivity.py).", "",
             "Speed limits: the laws centre at up to "
             f"{Scenario().guidance.centring.speed_max_m_s:g} m/s and descend at "
             f"{Scenario().guidance.descent.speed_m_s:g} m/s (the camera law the same), "
             f"our choices, with {sv.LAW_SPEEDS_UNSOURCED}. Landing times follow from them, "
             "so a time that disagrees is reported with the speed it would take, not "
             "tuned to.", "",
             f"Light: every episode experiment flies with {grid.reflection_bounces} "
             "reflection bounces (NLOS with its own setting), on light transport "
             f"version {TRANSPORT_VERSION}. Since version 2 (issue 11) the transport "
             "traces each gather ray's hit point: its reference gather agrees with "
             "Mitsuba 3 within 3 % (first bounce) and 5 % (bounces 1-3) on scenes with "
             "doors, corners and obstacles. The fast path the flights read (version 3: "
             "direction bins, point sources for the bright patches, two brick levels) "
             "is within 1.1-1.6 % rms and 5-12 % at most of it over random free-space "
             "receivers in the hall and NLOS scenes 1, 2, 4 and 5 (15 % rms in env3), "
             "and up to 45 % off beside door and corner edges (docs/light.md). "
             "Before it, LOS experiments saw direct light only, and the walls' light "
             "through a door was overestimated up to 3.3x. The light-only figures "
             "(tilt, yaw, direction sweeps) stay in free field, direct light.", "",
             "## Paper against simulation", "",
             "Simulated values are in the paper value's unit.", "",
             "| fig | quantity | paper | simulated | ratio | verdict | reproduced by |",
             "|---|---|---|---|---|---|---|"]
    for q in quantities:
        paper = f"{_num(q.paper.value)} {q.paper.unit}" + (" (inferred)" if q.paper.inferred
                                                            else "")
        verdict = q.verdict if not q.note else q.note
        sim = _num(q.simulated) + (f" ({q.detail})" if q.detail and not q.note else "")
        lines.append(f"| {q.paper.figure or '-'} | {q.paper.quantity} | {paper} | "
                     f"{sim} | {_num(q.ratio)} | {verdict} | {q.command} |")
    lines += ["", "Sources of the paper values (section: sentence):", ""]
    for q in quantities:
        lines.append(f"- `{q.paper.key}` ({q.paper.section}): \"{q.paper.quote}\"")
    for number, name in FIGURES.items():
        lines += ["", f"## Figure {number}", "", FIGURE_TEXT[number], ""]
        lines.append(f"![figure {number}]({name})" if (out / name).is_file()
                     else "(not produced: no data for it in this run)")
        disagree = [q for q in quantities if q.paper.figure == number
                    and q.verdict.startswith("disagrees")]
        missing = [q for q in quantities if q.paper.figure == number and q.note]
        reasons = sorted({_reason(q.paper.key) for q in disagree} - {""})
        if disagree:
            lines += ["", "Disagrees with the paper: " + ", ".join(
                f"{q.paper.quantity} ({_num(q.simulated)} against {_num(q.paper.value)} "
                f"{q.paper.unit})" for q in disagree) + ". Likely reason: " + " ".join(reasons)]
            lines += ["", "Sensitivity:", ""] + [
                line for q in disagree
                for line in _sensitivity_lines(q, sensitivity_of.get(q.paper.key, []))]
        for q in missing:
            lines += ["", f"{q.paper.quantity}: {q.note}."]
    servo = _servo_fraction(out)
    lines += _power_section(servo, quantities)
    lines += beyond.beyond_section(grid, out, servo[0])
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    entries = report_entries(quantities, sensitivity_of)
    (out / REPORT_JSON).write_text(json.dumps(entries, indent=1, allow_nan=False) + "\n")
    return path


def _power_section(servo, quantities) -> list[str]:
    fraction, how = servo  # _servo_fraction's
    lines = ["", "## Sensing power", "",
             f"Current x supply for each part (servo moving fraction {how}; 'moving' is any "
             "tilt rate above 3 deg/s, charged at the light-load moving current: an upper "
             "estimate, as slow tracking draws less). Paper claim: "
             "\"uW level\" per PD against \"mW level\" for vision.", "",
             "| method | part | count | power (W) | basis | source |", "|---|---|---|---|---|---|"]
    for budget in power.sensing_budgets(fraction):
        for line in budget.lines:
            lines.append(f"| {budget.method} | {line.draw.name} | {line.count:.3g} | "
                         f"{line.power_w:.3g} | {line.draw.basis} | {line.draw.source} |")
        lines.append(f"| **{budget.method}** | **total** | | **{budget.total_w:.3g}** | | |")
    for q in quantities:
        if q.paper.key.startswith("power") and q.verdict.startswith("disagrees"):
            lines += ["", f"{q.paper.quantity}: {_num(q.simulated)} W — {_reason(q.paper.key)}"]
    lines += ["", "The servo, not the photodiodes, dominates AIRA's and MPD's budget; "
              "without it (ArPD3) the sensing board needs a few mW, hundreds of times "
              "less than the camera baselines (the paper: the motors draw Watt-level power)."]
    return lines
