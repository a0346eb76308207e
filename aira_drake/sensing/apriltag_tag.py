"""The AprilTag printed on the landing pad: its image, built from the family's code.

The tag is tag36h11 id 0, the family the AprilTag authors recommend and the detector's
default. Its image is built here from the code word and bit layout that the detector's
own C library holds (pupil_apriltags loads libapriltag; its family struct has the codes
and where each bit sits), the way apriltag's apriltag_to_image draws it, so the texture
is exactly what the detector decodes and nothing is downloaded.

Size: the square tag spans the pad's shorter side (20 cm of the 20 x 25 cm glass,
aira_drake.scene.schema.Station), white quiet border included. A tag36h11 image is 10 cells
wide with the black border 8 cells wide, so the black square, the size the detector's
pose estimate takes, is 8/10 of the pad's short side: 16 cm.
"""

import functools
import os
import tempfile
from pathlib import Path

import numpy as np

FAMILY = "tag36h11"
TAG_ID = 0
# px per code cell of the texture: nearest-neighbour blocks, so the renderer's texture
# filtering blurs only a cell's edge, not the code.
TEXTURE_CELL_PX = 24


@functools.lru_cache(maxsize=4)
def tag_cells(family: str = FAMILY, tag_id: int = TAG_ID) -> np.ndarray:
    """(W, W) uint8 cells of the tag, 0 black and 255 white, W the family's total width."""
    from pupil_apriltags import Detector

    detector = Detector(families=family)
    fam = detector.tag_families[family].contents
    if not 0 <= tag_id < fam.ncodes:
        raise ValueError(f"{family} has ids 0..{fam.ncodes - 1}, got {tag_id}")
    code = int(fam.codes[tag_id])
    total, at_border = int(fam.total_width), int(fam.width_at_border)
    white, black = (0, 255) if fam.reversed_border else (255, 0)
    cells = np.full((total, total), black, np.uint8)
    start = (total - at_border) // 2
    if start > 0:  # the quiet zone outside the border
        cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = white
    end = start + at_border - 1
    cells[start, start:end + 1] = cells[end, start:end + 1] = black
    cells[start:end + 1, start] = cells[start:end + 1, end] = black
    for i in range(int(fam.nbits)):
        if code >> (int(fam.nbits) - 1 - i) & 1:
            cells[int(fam.bit_y[i]) + start, int(fam.bit_x[i]) + start] = white
    return cells


def black_square_fraction(family: str = FAMILY) -> float:
    """The black border's width as a fraction of the whole tag image's width."""
    from pupil_apriltags import Detector

    fam = Detector(families=family).tag_families[family].contents
    return fam.width_at_border / fam.total_width


def tag_image(cell_px: int = TEXTURE_CELL_PX, family: str = FAMILY,
              tag_id: int = TAG_ID) -> np.ndarray:
    """The tag as an (W * cell_px, W * cell_px) uint8 grey image, row 0 at the top."""
    return np.kron(tag_cells(family, tag_id), np.ones((cell_px, cell_px), np.uint8))


def tag_texture_path(cell_px: int = TEXTURE_CELL_PX, family: str = FAMILY,
                     tag_id: int = TAG_ID, directory: str | Path | None = None) -> Path:
    """A PNG of the tag (RGB), written once to `directory` (default: the temp dir).

    The renderer reads textures from files; the image is a pure function of its
    arguments, so a file of that name already there is reused.
    """
    from PIL import Image

    folder = Path(directory) if directory is not None else (
        Path(tempfile.gettempdir()) / "aira_drake_textures")
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{family}_{tag_id}_{cell_px}px.png"
    if not path.exists():
        grey = tag_image(cell_px, family, tag_id)
        # Write then rename: parallel test workers never read a half-written file.
        fd, tmp = tempfile.mkstemp(suffix=".png", dir=folder)
        os.close(fd)
        Image.fromarray(np.stack([grey] * 3, axis=-1)).save(tmp)
        os.replace(tmp, path)
    return path


def tag_side_m(pad_size_m) -> float:
    """m, side of the whole square tag image on a pad of `pad_size_m` [x, y]."""
    return float(min(pad_size_m))


def black_square_side_m(pad_size_m, family: str = FAMILY) -> float:
    """m, side of the black square (the detector's tag_size) on that pad."""
    return tag_side_m(pad_size_m) * black_square_fraction(family)
