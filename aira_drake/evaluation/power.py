"""Sensing power budgets: photodiodes (+ ADC, + tilt servo) against camera + tag
detection. Paper claim to check ("Line of Sight Evaluation", 4. Power Consumption,
and the Introduction): "uW level power consumption per PD" against "mW level for
vision-based methods".

Every draw is current x supply voltage, each with its source and how solid it is
(``basis``): "datasheet", "third-party measurement", or "estimate". Nothing here
is simulated; the only simulated input is the fraction of time the servo moves, which
the paper report measures from a recorded AIRA episode's tilt log.
"""

import dataclasses


@dataclasses.dataclass(frozen=True)
class PowerDraw:
    name: str
    current_a: float  # A
    supply_v: float  # V
    source: str
    basis: str  # "datasheet" | "third-party measurement" | "estimate"

    @property
    def power_w(self) -> float:
        return self.current_a * self.supply_v


# The board's 5 V rail (aira_drake.sensing.photodiode.Opt101Params.supply_v).
PD_SUPPLY_V = 5.0

OPT101 = PowerDraw(
    "OPT101 quiescent (dark, typ; 240 uA max)", 120e-6, PD_SUPPLY_V,
    "TI SBBS002 (OPT101 datasheet): quiescent current 120 uA typ, 240 uA max, "
    "V_S = 2.7 to 36 V; ~100 uA more with the output driven (typical curve)",
    "datasheet")
ADS1115 = PowerDraw(
    "ADS1115 ADC, continuous conversion", 150e-6, PD_SUPPLY_V,
    "TI SBAS444 (ADS1115 datasheet) features: 150 uA in continuous-conversion mode "
    "(quoted from memory, not re-checked against the table)", "datasheet")
SERVO_IDLE = PowerDraw(
    "SG90-class micro servo holding (powered, not moving)", 7.5e-3, PD_SUPPLY_V,
    "hobby measurements, no datasheet figure: 5-10 mA at rest (kpower.com SG90 current "
    "note); midpoint taken", "estimate")
SERVO_MOVING = PowerDraw(
    "SG90-class micro servo moving (light load)", 175e-3, PD_SUPPLY_V,
    "same source: 100-250 mA moving under load, ~650 mA stalled; midpoint taken",
    "estimate")
CAMERA_MODULE = PowerDraw(
    "Raspberry Pi Camera Module v2 (IMX219) streaming 1080p", 52e-3, 3.3,
    "camerafmc.com RPi Camera FMC specifications: four v2 cameras streaming 1080p draw "
    "209 mA at 3.3 V in total, i.e. ~52 mA each", "third-party measurement")
SBC_IDLE = PowerDraw(
    "Raspberry Pi Zero 2 W, idle (Raspberry Pi OS Bullseye)", 120e-3, 5.0,
    "cnx-software.com, 'A deep dive into Raspberry Pi Zero 2 W's power consumption' "
    "(2021): ~120 mA at 5 V idle", "third-party measurement")
SBC_DETECTION_LOAD = PowerDraw(
    "AprilTag detection load on the Zero 2 W, above idle", 200e-3, 5.0,
    "estimate: the detector keeps one to two Cortex-A53 cores busy per frame; no "
    "measurement at hand", "estimate")
MCU_CAMERA = PowerDraw(
    "OpenMV Cam H7 class (sensor + Cortex-M7 running AprilTag, 240x240 at ~20 FPS)",
    130e-3, 3.3,
    "mynw.cn OpenMV Cam H7 power note: a running board easily exceeds 120 mA; "
    "forums.openmv.io: AprilTags at 240x240 max, ~20 FPS on the H7", "estimate")


@dataclasses.dataclass(frozen=True)
class BudgetLine:
    draw: PowerDraw
    count: float  # how many (PDs), or the duty fraction for the moving servo

    @property
    def power_w(self) -> float:
        return self.count * self.draw.power_w


@dataclasses.dataclass(frozen=True)
class SensingBudget:
    method: str
    lines: tuple[BudgetLine, ...]

    @property
    def total_w(self) -> float:
        return sum(line.power_w for line in self.lines)

    def power_of(self, draw: PowerDraw) -> float:
        return sum(line.power_w for line in self.lines if line.draw is draw)


def photodiode_budget(method: str, n_photodiodes: int, *, servo: bool = False,
                      servo_moving_fraction: float = 0.0) -> SensingBudget:
    """n OPT101s and one ADS1115 (4 inputs per ADC); a tilt servo holding all the time
    and moving for ``servo_moving_fraction`` of it."""
    if not 0.0 <= servo_moving_fraction <= 1.0:
        raise ValueError(f"servo_moving_fraction must lie in [0, 1], got "
                         f"{servo_moving_fraction}")
    adcs = -(-n_photodiodes // 4)
    lines = [BudgetLine(OPT101, n_photodiodes), BudgetLine(ADS1115, adcs)]
    if servo:
        lines += [BudgetLine(SERVO_IDLE, 1.0), BudgetLine(SERVO_MOVING, servo_moving_fraction)]
    return SensingBudget(method, tuple(lines))


def sensing_budgets(servo_moving_fraction: float) -> list[SensingBudget]:
    """The paper's methods and two camera-based baselines."""
    return [
        photodiode_budget("arpd3", 3),
        photodiode_budget("arpd6", 6),
        photodiode_budget("mpd", 1, servo=True, servo_moving_fraction=servo_moving_fraction),
        photodiode_budget("aira", 3, servo=True, servo_moving_fraction=servo_moving_fraction),
        SensingBudget("apriltag (Pi camera + Pi Zero 2 W)",
                      (BudgetLine(CAMERA_MODULE, 1), BudgetLine(SBC_IDLE, 1),
                       BudgetLine(SBC_DETECTION_LOAD, 1))),
        SensingBudget("apriltag (OpenMV-class camera MCU)", (BudgetLine(MCU_CAMERA, 1),)),
    ]


def servo_moving_fraction(tilt_rad, t_s, moving_rate_rad_s: float = 0.05) -> float:
    """Fraction of the time the servo turns faster than moving_rate_rad_s."""
    import numpy as np

    tilt, t = np.asarray(tilt_rad, float), np.asarray(t_s, float)
    if len(t) < 2 or t[-1] <= t[0]:
        return 0.0
    rate = np.abs(np.diff(tilt) / np.maximum(np.diff(t), 1e-12))
    return float(np.sum(np.diff(t)[rate > moving_rate_rad_s]) / (t[-1] - t[0]))
