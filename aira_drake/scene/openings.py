"""Where a heading leads into direct sight of the light: the opening a drone is making for.

Out of sight of the bulb the drone flies towards the brightest lit walls; the opening
it is making for is where its path first enters the region that sees the bulb directly
(the door's line-of-sight wedge, the end of a corridor). This is viewer knowledge, not
the drone's: it uses the scene and the bulb's position, and only feeds the Meshcat
display (systems/viz/opening_marker.py) and tests of the jump detector's timing.
"""

import dataclasses

import numpy as np

# m, spacing of the visibility samples along the path: below the drone's 0.1-0.2 m size,
# so the marker lies within one sample of the true edge of the line-of-sight region.
PATH_STEP_M = 0.05


@dataclasses.dataclass(frozen=True)
class OpeningAhead:
    """What lies ahead of a drone flying from `origin` along a horizontal heading."""

    in_sight_now: bool  # the origin already sees a light directly
    point_W: np.ndarray | None  # first point of the path in direct sight of a light
    distance_m: float  # m, from the origin to point_W (inf when none)
    path_end_W: np.ndarray  # where the path meets the scene, or its length runs out


def opening_ahead(geometry, light_positions_W, origin_W, heading_W, *,
                  max_distance_m: float = 30.0, step_m: float = PATH_STEP_M) -> OpeningAhead:
    """The first point along origin + s * heading (s in [0, path end]) from which any
    of the lights is in direct sight (no scene surface on the segment).

    The heading's vertical part is dropped (the drone holds its altitude while it
    advances). The path ends at the first scene surface or after max_distance_m.
    Raises ValueError for a heading without a horizontal part.
    """
    origin = np.asarray(origin_W, float).reshape(3)
    heading = np.array(heading_W, float).reshape(3)
    heading[2] = 0.0
    norm = np.linalg.norm(heading)
    if not norm > 1e-9:
        raise ValueError(f"heading {heading_W} has no horizontal direction")
    heading /= norm
    lights = np.asarray(light_positions_W, float).reshape(-1, 3)
    if step_m <= 0 or max_distance_m <= 0:
        raise ValueError("step_m and max_distance_m must be > 0")
    _, hit_m = geometry.first_hit(origin[None], heading[None])
    end_m = float(min(hit_m[0], max_distance_m))
    path_end = origin + end_m * heading
    s = np.arange(0.0, end_m, step_m)
    points = origin + s[:, None] * heading
    seen = np.zeros(len(points), bool)
    for light in lights:
        seen |= ~geometry.occluded(points, np.broadcast_to(light, points.shape))
    if not seen.any():
        return OpeningAhead(False, None, float("inf"), path_end)
    k = int(np.argmax(seen))
    return OpeningAhead(bool(seen[0]), points[k], float(s[k]), path_end)
