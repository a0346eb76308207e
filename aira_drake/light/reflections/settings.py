"""ReflectionSettings: how finely the diffuse reflections are discretised.

Every field enters the cache key of :mod:`aira_drake.light.reflections.model`, so a
changed setting never reuses a stale precomputation.
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class ReflectionSettings:
    """Discretisation of the diffuse reflections; every field enters the cache key."""

    bounces: int = 3  # K: reflection orders computed (issue 4: default 3)
    # m, longest patch edge away from the emitters. 1.5 m keeps los_hall (2160 m^2)
    # near 5000 patches: the transfer matrix then builds in well under 60 s.
    patch_size_m: float = 1.5
    # Patches near an emitter: longest edge <= this x distance to the emitter.
    emitter_refinement: float = 0.5
    min_patch_m: float = 0.01  # m, the emitter refinement stops at this edge length
    # Transfer pairs closer than near_factor x (r_i + r_j) use the exact polygon kernel.
    near_factor: float = 2.0
    # Fast path (reflection_volume): irradiance volume node spacing, m. 0.5 m keeps
    # los_hall at 21600 nodes (7 MB of float32 probes per emitter-bounce).
    volume_spacing_m: float = 0.5
    # Cluster cut for the node gathers: a cluster is one element when its radius is at
    # most volume_theta x distance (volume_theta_patch for a single patch) ...
    volume_theta: float = 0.3
    volume_theta_patch: float = 0.45
    # ... and the remaining near patches are split until each piece's radius is at most
    # volume_sub_theta x distance.
    volume_sub_theta: float = 0.3
    # Receiver normals per node: a side x side octahedral grid (reflection_volume), odd
    # so that +-x, +-y, +-z (down- and side-facing photodiodes) are samples; 13 x 13 =
    # 169 normals ~0.13 rad apart halve the error of 9 x 9 (measured, los_hall).
    volume_normal_side: int = 13
    # Non-cosine angular response or FOV < 90 deg: near patches are split into 4^L
    # sub-triangles, each weighted by response(c) / c at its centroid direction.
    response_subdivision: int = 2

    def __post_init__(self):
        if self.bounces < 0:
            raise ValueError(f"bounces must be >= 0, got {self.bounces}")
        if self.volume_normal_side < 3 or self.volume_normal_side % 2 == 0:
            raise ValueError("volume_normal_side must be odd and >= 3, got "
                             f"{self.volume_normal_side}")
        for name in ("patch_size_m", "emitter_refinement", "min_patch_m", "near_factor",
                     "volume_spacing_m", "volume_theta", "volume_theta_patch",
                     "volume_sub_theta"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
