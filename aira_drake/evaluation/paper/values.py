"""The AIRA paper's numbers that the reproduction report sets beside the simulation.

Each value is quoted from the paper's text (figures carry no numbers in the source we
have), with the section it comes from. ``inferred`` marks values the text implies but
does not state as a number; the report flags them.
"""

import dataclasses


@dataclasses.dataclass(frozen=True)
class PaperValue:
    key: str  # used by aira_drake.evaluation.paper.report to pair it with a simulated value
    quantity: str
    value: float
    unit: str
    figure: int  # the figure number (0: no figure, e.g. the power budget)
    section: str  # paper section
    quote: str  # the sentence (shortened) the value comes from
    inferred: bool = False


PAPER_VALUES: tuple[PaperValue, ...] = (
    PaperValue("lf_bulb_time", "mean landing time, IR bulb field (ArPD6, 1.1 m)", 5.0, "s",
               1, "Drone and Light Field Simulation Environment",
               "this simple pattern allowed the drone to land faster than any other method "
               "(around 5 seconds vs. 10 seconds)"),
    PaperValue("lf_vcsel_time", "mean landing time, VCSEL fields (no lens, lens 1, lens 2)",
               10.0, "s", 1, "Drone and Light Field Simulation Environment",
               "(around 5 seconds vs. 10 seconds)"),
    PaperValue("lf_error_ratio", "mean landing error, VCSEL fields / bulb", 1.0,
               "x (paper: > 1)", 1, "Drone and Light Field Simulation Environment",
               "high landing error for each VCSEL + lens generated light field ... The IR "
               "light bulb (light field 4) had low and relatively uniform error", True),
    PaperValue("npd_arpd3_time", "mean landing time, 3 PDs (bulb, 1.1 m)", 7.0, "s", 2,
               "Number of Photodiodes", "approximately 7 seconds with 3 PDs and 4 seconds "
               "with 16"),
    PaperValue("npd_arpd16_time", "mean landing time, 16 PDs", 4.0, "s", 2,
               "Number of Photodiodes", "approximately 7 seconds with 3 PDs and 4 seconds "
               "with 16"),
    PaperValue("npd_time_gap", "landing time, 3 PDs minus 16 PDs", 3.0, "s (upper bound)",
               2, "Number of Photodiodes",
               "the difference between using three PDs versus 16 is less than 3 seconds"),
    PaperValue("tilt_side_beyond", "ground distance beyond which side-facing (0 deg) reads "
               "most, 1 m high", 1.5, "m", 3, "Angle of Photodiodes and Operating Range",
               "When the drone is far from the light source (> 1.5 meters), the PD sees the "
               "most light intensity when it is side-facing (0 degrees)"),
    PaperValue("tilt_down_within", "ground distance within which downward (90 deg) reads "
               "most, 1 m high", 1.0, "m", 3, "Angle of Photodiodes and Operating Range",
               "this peak shifts to a greater angle until the drone is within around 1 "
               "meters. Within this range, the PD is completely downward facing"),
    PaperValue("yaw_side_lower", "nearest distance where a side-facing PD's yaw sweep finds "
               "the station, 1.2 m high", 0.9, "m", 4, "Line of Sight Evaluation",
               "the upper and lower bound of the operating range of the side facing and "
               "downward facing PD, respectively, is at 0.9 meters", True),
    PaperValue("yaw_down_upper", "farthest distance where a downward PD's yaw sweep finds "
               "the station, 1.2 m high", 0.9, "m", 4, "Line of Sight Evaluation",
               "... is at 0.9 meters away from the landing station, which is exactly "
               "complementary to one another", True),
    PaperValue("yaw_side_max", "side-facing PD detects the direction up to", 40.0, "m", 4,
               "Line of Sight Evaluation", "the side facing PD can still detect the "
               "direction of the light source up to around 40 meters"),
    PaperValue("los_arpd3_time", "ArPD3 mean landing time (final leg, in range)", 7.1, "s",
               6, "Line of Sight Evaluation", "ArPD3: 7.1 sec, 9.2cm"),
    PaperValue("los_arpd3_error", "ArPD3 mean landing error", 0.092, "m", 6,
               "Line of Sight Evaluation", "ArPD3: 7.1 sec, 9.2cm"),
    PaperValue("los_arpd6_time", "ArPD6 mean landing time (final leg, in range)", 7.3, "s",
               6, "Line of Sight Evaluation", "ArPD6: 7.3 sec, 7.3cm"),
    PaperValue("los_arpd6_error", "ArPD6 mean landing error", 0.073, "m", 6,
               "Line of Sight Evaluation", "ArPD6: 7.3 sec, 7.3cm"),
    PaperValue("los_apriltag_time", "AprilTag mean landing time (in range)", 8.3, "s", 6,
               "Line of Sight Evaluation", "AprilTag: 8.3 sec, 9.4cm"),
    PaperValue("los_apriltag_error", "AprilTag mean landing error", 0.094, "m", 6,
               "Line of Sight Evaluation", "AprilTag: 8.3 sec, 9.4cm"),
    PaperValue("range_aira", "AIRA operating range at 1 m height", 11.1, "m", 7,
               "Line of Sight Evaluation", "At a typical height of 1m, AIRA can reliably "
               "guide the drone within 11.1 meters"),
    PaperValue("range_arpd6", "ArPD6 operating range at 1 m height", 0.9, "m", 7,
               "Line of Sight Evaluation", "while ArPD6 fails past 0.9 meters"),
    PaperValue("range_apriltag", "AprilTag operating range at 1 m height", 0.6, "m", 7,
               "Line of Sight Evaluation", "camera-based AprilTag markers fails past 0.6 "
               "meters"),
    PaperValue("range_ratio", "AIRA range / AprilTag range", 9.3, "x", 7, "Conclusion",
               "up to 11.1 meters away, which is 9.3x greater in range than traditional "
               "marker-based methods from the same height (note: 11.1 / 0.6 = 18.5)"),
    PaperValue("nlos_env1", "NLOS env1 successes of 10", 9.0, "/10", 8,
               "Non Line of Sight Evaluation", "most of our runs began around point 1 ... "
               "and were successful. The run that began at point 5 failed", True),
    PaperValue("nlos_env2", "NLOS env2 successes of 10", 10.0, "/10", 8,
               "Non Line of Sight Evaluation", "For environments 2, 4, and 5 AIRA was able "
               "to guide the drone successfully in all attempts"),
    PaperValue("nlos_env3", "NLOS env3 successes of 10", 0.0, "/10", 8,
               "Non Line of Sight Evaluation", "In environment 3, the drone was completely "
               "non line of sight ... AIRA could not guide the drone", True),
    PaperValue("nlos_env4", "NLOS env4 successes of 10", 10.0, "/10", 8,
               "Non Line of Sight Evaluation", "in all attempts (env 4, through a door)"),
    PaperValue("nlos_env5", "NLOS env5 successes of 10", 10.0, "/10", 8,
               "Non Line of Sight Evaluation", "in all attempts (env 5, turning corners)"),
    PaperValue("power_per_pd", "sensing power per photodiode", 1e-3, "W (upper end of "
               "'uW level')", 0, "Line of Sight Evaluation, 4. Power Consumption",
               "AIRA leverages 3 PDs, which adds uW level power consumption per PD", True),
    PaperValue("power_vision", "sensing power of vision (camera + tag detection)", 1e-3,
               "W (lower end of 'mW level')", 0, "Introduction",
               "at a fraction of the energy cost (uW level vs mW level for vision-based "
               "methods)", True),
)


def paper_value(key: str) -> PaperValue:
    for v in PAPER_VALUES:
        if v.key == key:
            return v
    raise KeyError(f"no paper value '{key}'")
