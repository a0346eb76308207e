"""ReflectionSettings: how finely the diffuse reflections are discretised.

Every field enters the cache key of :mod:`aira_drake.light.reflections.model`, so a
changed setting never reuses a stale precomputation.
"""

from __future__ import annotations

import dataclasses

# The transport's version: bump when the method changes what it computes. It keys the
# model's disk cache (model.py) and the sweeps' episode keys (evaluation.sweep_spec), so
# neither reuses results of an older transport. 2: the ray gather of 2026-12-17.
TRANSPORT_VERSION = 2


@dataclasses.dataclass(frozen=True)
class ReflectionSettings:
    """Discretisation of the diffuse reflections; every field enters the cache key."""

    bounces: int = 3  # K: reflection orders computed (issue 4: default 3)
    # m, longest patch edge away from emitters and shadow edges. The first bounce does
    # not depend on it (traced exactly at each ray's hit point); later bounces changed
    # by < 2 % between 0.75 m and 0.5 m in nlos_env4 (docs/light.md), and the transfer
    # matrix costs the square of the patch count.
    patch_size_m: float = 1.0
    # ... unless the scene would then have more base patches than this: the transfer
    # matrix is P^2 float32 (5000 patches: 100 MB) and its visibility P^2 / 2 rays.
    # los_hall (2160 m^2) then gets 1.65 m patches.
    max_base_patches: int = 5000
    # Patches near an emitter: longest edge <= this x distance to the emitter. Only the
    # patches' own direct light (a 16-point rule) feeds bounces 2 and on; 1.0 was
    # 0.5's 3 % on the first bounce over a plane when the first bounce read patches.
    emitter_refinement: float = 1.0
    min_patch_m: float = 0.01  # m, the emitter refinement stops at this edge length
    # m, patches an emitter's shadow edge crosses (some of their 16 test points lit,
    # some not) are halved down to this longest edge.
    shadow_patch_m: float = 0.25
    # Transfer pairs closer than near_factor x (r_i + r_j) use the exact polygon kernel.
    near_factor: float = 2.0
    # Rays from a receiver in the reference gather (cosine-distributed, low
    # discrepancy): each reads the surface radiance where it lands. Light that reaches
    # a receiver near its horizon through a door needs many: in nlos_env4, facing the
    # dividing wall 0.6 m from it, 4096 rays are 15 % low against Mitsuba, 16384 1 %.
    gather_rays: int = 16384
    # Fast path (volume.py): irradiance volume node spacing, m (the NLOS rooms: 1911
    # nodes in nlos_env4) ...
    volume_spacing_m: float = 0.5
    # ... coarser where the scene's box would need more nodes than this: each node
    # costs a gather of volume_rays rays (~5 ms on one core). los_hall (30 x 30 x 3 m)
    # then gets 0.99 m.
    max_volume_nodes: int = 4000
    # Rays per volume node (spread evenly over the sphere), gathered once for all of
    # the node's receiver normals.
    volume_rays: int = 2048
    # m, the outer nodes' distance from the scene box's faces (the room's walls): the
    # fast path's accuracy target holds from 0.1 m off any surface (issue 11).
    volume_margin_m: float = 0.1
    # A cell whose centre trilinear interpolation misses by more than this (relative)
    # gets a brick of 27 nodes at half the spacing (volume.py, step 3).
    volume_refine_tolerance: float = 0.05
    # ... the worst cells first, while the volume's gathers (grid nodes, cell centres,
    # 18 per brick; ~5 ms each on one core) stay within this budget: nlos_env4 (1911
    # nodes, 1440 cells) gets 485 bricks, los_hall (3844 nodes) 303.
    max_volume_gathers: int = 12000
    # Receiver normals per node: a side x side octahedral grid (octahedral.py), odd so
    # that +-x, +-y, +-z (down- and side-facing photodiodes) are samples; 13 x 13 =
    # 169 normals ~0.13 rad apart halve the error of 9 x 9 (measured, los_hall).
    volume_normal_side: int = 13

    def __post_init__(self):
        if self.bounces < 0:
            raise ValueError(f"bounces must be >= 0, got {self.bounces}")
        if self.volume_normal_side < 3 or self.volume_normal_side % 2 == 0:
            raise ValueError("volume_normal_side must be odd and >= 3, got "
                             f"{self.volume_normal_side}")
        for name in ("max_base_patches", "gather_rays", "volume_rays", "max_volume_nodes",
                     "max_volume_gathers"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        for name in ("patch_size_m", "emitter_refinement", "min_patch_m",
                     "shadow_patch_m", "near_factor", "volume_spacing_m",
                     "volume_refine_tolerance", "volume_margin_m"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
