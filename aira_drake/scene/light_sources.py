"""Swapping the landing light of a scene for one of the AIRA paper's light sources.

The paper compares four light fields at the same station (``PAPER_SOURCE_NAMES``): the
IR bulb and a VCSEL without a lens or behind one of two lenses. A sweep's light-source
axis, the paper's light-field experiment and ``scripts/light_field.py
--compare-sources`` all fly or map the same scene with only that pattern changed.
"""

import dataclasses

from aira_drake.scene.schema import PAPER_SOURCE_NAMES, PaperSource, Scene


def scene_with_paper_source(scene: Scene, name: str) -> Scene:
    """A copy of ``scene`` whose landing light radiates as paper source ``name``.

    The landing light is the scene's first emitter (the pad's bulb, index 0 as in
    aira_drake.faults); its position, direction, power and spectrum stay, and any
    further emitter (a lamp) keeps its own pattern. The input is not changed.
    """
    if name not in PAPER_SOURCE_NAMES:
        raise ValueError(f"unknown light source '{name}'; expected one of "
                         + ", ".join(PAPER_SOURCE_NAMES))
    if not scene.emitters:
        raise ValueError("the scene has no emitter to radiate as a paper light source")
    landing_light = dataclasses.replace(scene.emitters[0], pattern=PaperSource(name=name))
    return dataclasses.replace(scene, emitters=[landing_light, *scene.emitters[1:]])
