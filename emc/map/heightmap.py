"""The course simulator's heightmaps: a grayscale image (or a ROS map_server YAML beside one)
read into solid / door / free pixels, and traced into wall outlines and doorways.

Pixel frame: `uv` coordinates are pixel EDGES, u to the right and v down from the image's
top-left corner, so pixel (col, row) covers [col, col + 1] x [row, row + 1] and its centre
is (col + 0.5, row + 0.5). `PixelFrame` maps uv to the world as map_server does: the origin
is the world pose of the image's lower-left corner, x along the bottom row, y up the image.
A bare image takes course_maps/README.md's convention, pixel (col, row) at world
((col - 1) * res, (rows - row - 1) * res): that is the pixel's lower-left corner (so a map
drawn on the 0.025 m grid rasterises exactly), i.e. map_server with origin (-res, 0, 0).

Classification is map_server's trinary rule: p = (255 - value) / 255 (value / 255 when
`negate`), solid when p > occupied_thresh, free when p < free_thresh, else grey: a door.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from emc.global_map import WorldFileError

COURSE_RESOLUTION = 0.025          # m a pixel: the course simulator's heightmaps
DEFAULT_OCCUPIED_THRESH = 0.65     # map_server's customary thresholds (its documentation's example),
DEFAULT_FREE_THRESH = 0.196        # which put black 0 / grey 127 / white 255 where the README does
YAML_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
YAML_MODES = ("trinary", "scale")  # both classify by the thresholds; "raw" has no such meaning
SPECK_PX = 2                       # connected regions this small (pixels) are noise, not walls or gaps
TRACE_UPSAMPLE = 4                 # trace on a 4x nearest-neighbour copy: cv2 contours run through pixel
                                   # centres, so the traced edge sits 0.5/4 px inside the true one
APPROX_EPS_PX = 1.0                # outlines are simplified to within one pixel
MIN_EPS_PX = 0.125                 # thin features get a finer simplification, down to this
DOOR_SNAP_PX = 2.0                 # a door's end moves onto the nearest wall face within this


class MapImportError(WorldFileError):
    """A heightmap, its YAML or its import options cannot be used; the message names which."""


@dataclass(frozen=True)
class PixelFrame:
    """Pixel-edge coordinates (u right, v down) <-> world metres, as map_server places an image."""
    resolution: float
    origin: tuple[float, float, float]     # world pose (x, y, yaw) of the image's lower-left corner
    rows: int
    cols: int

    def _rotation(self) -> np.ndarray:
        c, s = math.cos(self.origin[2]), math.sin(self.origin[2])
        return np.array([[c, -s], [s, c]])

    def to_world(self, uv: np.ndarray) -> np.ndarray:
        uv = np.asarray(uv, dtype=float)
        local = np.stack((uv[..., 0], self.rows - uv[..., 1]), axis=-1) * self.resolution
        return local @ self._rotation().T + np.array(self.origin[:2])

    def to_pixel(self, xy: np.ndarray) -> np.ndarray:
        local = (np.asarray(xy, dtype=float) - np.array(self.origin[:2])) @ self._rotation() / self.resolution
        return np.stack((local[..., 0], self.rows - local[..., 1]), axis=-1)

    def pixel_of(self, xy: np.ndarray) -> tuple[int, int]:
        """(col, row) of the pixel holding world point xy (may lie outside the image)."""
        u, v = self.to_pixel(np.asarray(xy, dtype=float))
        return int(math.floor(u)), int(math.floor(v))

    def inside(self, col: int, row: int) -> bool:
        return 0 <= col < self.cols and 0 <= row < self.rows


@dataclass(frozen=True, eq=False)
class Heightmap:
    source: str
    solid: np.ndarray                      # (rows, cols) bool: black, walls and any solid
    door: np.ndarray                       # (rows, cols) bool: grey, doors shut at the start
    frame: PixelFrame

    @property
    def free(self) -> np.ndarray:
        return ~self.solid & ~self.door


@dataclass(frozen=True, eq=False)
class Outline:
    """One closed outline of a solid region, simplified; its vertices in uv."""
    uv: np.ndarray                         # (k, 2) float, k >= 3
    outer: bool                            # the region's outside boundary (False: a hole in it)
    has_holes: bool                        # outer outlines only: the region has holes


# ---------------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------------

def read_heightmap(path: str | Path) -> Heightmap:
    """A grayscale image at COURSE_RESOLUTION in the README's convention, or a map_server YAML."""
    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        return _read_yaml(path)
    image = _read_image(path, str(path))
    rows, cols = image.shape
    frame = PixelFrame(COURSE_RESOLUTION, (-COURSE_RESOLUTION, 0.0, 0.0), rows, cols)
    return classify(image, frame, str(path))


def classify(image: np.ndarray, frame: PixelFrame, source: str, negate: bool = False,
             occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
             free_thresh: float = DEFAULT_FREE_THRESH) -> Heightmap:
    """map_server's trinary rule, then specks dropped (see drop_specks)."""
    value = image.astype(float) / 255.0
    p = value if negate else 1.0 - value
    solid = p > occupied_thresh
    door = ~solid & ~(p < free_thresh)
    solid, door = drop_specks(solid, door)
    return Heightmap(source, solid, door, frame)


def drop_specks(solid: np.ndarray, door: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Black specks become floor, enclosed floor or door specks become solid, grey specks floor."""
    solid = solid & ~_small_regions(solid, connectivity=8)
    solid = solid | _small_regions(~solid, connectivity=4)
    door = door & ~solid
    door = door & ~_small_regions(door, connectivity=8)
    return solid, door


def _small_regions(mask: np.ndarray, connectivity: int) -> np.ndarray:
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=connectivity)
    small = stats[:, cv2.CC_STAT_AREA] <= SPECK_PX
    small[0] = False                               # label 0 is the mask's background
    return small[labels]


def _read_image(path: Path, source: str) -> np.ndarray:
    if not path.is_file():
        raise MapImportError(f"{source}: no such file")
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None or image.size == 0:
        raise MapImportError(f"{source}: not an image OpenCV can read")
    return image


def _read_yaml(path: Path) -> Heightmap:
    import yaml  # only YAML maps need it

    source = str(path)
    try:
        meta = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise MapImportError(f"{source}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise MapImportError(f"{source}: cannot read: {e}") from None
    except yaml.YAMLError as e:
        raise MapImportError(f"{source}: invalid YAML: {str(e).splitlines()[0]}") from None
    if not isinstance(meta, dict):
        raise MapImportError(f"{source}: expected a YAML mapping with image, resolution and origin")
    for key in meta:
        if key not in YAML_KEYS:
            raise MapImportError(f"{source}: {key}: unknown key (known: {', '.join(YAML_KEYS)})")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise MapImportError(f"{source}: {key}: required key is missing")
    if not isinstance(meta["image"], str) or not meta["image"]:
        raise MapImportError(f"{source}: image: expected a file name, got {meta['image']!r}")
    resolution = _yaml_number(meta["resolution"], source, "resolution")
    if resolution <= 0:
        raise MapImportError(f"{source}: resolution: must be > 0, got {resolution:g}")
    origin = meta["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise MapImportError(f"{source}: origin: expected [x, y, yaw], got {origin!r}")
    origin = tuple(_yaml_number(v, source, f"origin[{k}]") for k, v in enumerate(origin))
    negate = meta.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise MapImportError(f"{source}: negate: expected 0 or 1, got {negate!r}")
    occupied = _yaml_number(meta.get("occupied_thresh", DEFAULT_OCCUPIED_THRESH), source, "occupied_thresh")
    free = _yaml_number(meta.get("free_thresh", DEFAULT_FREE_THRESH), source, "free_thresh")
    if not 0.0 <= free < occupied <= 1.0:
        raise MapImportError(f"{source}: free_thresh {free:g} and occupied_thresh {occupied:g}: "
                             "need 0 <= free_thresh < occupied_thresh <= 1")
    if meta.get("mode", "trinary") not in YAML_MODES:
        raise MapImportError(f"{source}: mode: {meta['mode']!r} is not supported (known: {', '.join(YAML_MODES)})")
    image_path = Path(meta["image"])
    if not image_path.is_absolute():
        image_path = path.parent / image_path        # map_server: relative to the YAML's folder
    image = _read_image(image_path, f"{source}: image {meta['image']}")
    rows, cols = image.shape
    frame = PixelFrame(resolution, origin, rows, cols)
    return classify(image, frame, source, bool(negate), occupied, free)


def _yaml_number(value, source: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MapImportError(f"{source}: {key}: expected a number, got {value!r}")
    return float(value)


# ---------------------------------------------------------------------------------------------
# Floor regions
# ---------------------------------------------------------------------------------------------

def floor_regions(hm: Heightmap) -> np.ndarray:
    """(rows, cols) int labels of the floor (free and door pixels, 4-connected: a robot cannot
    squeeze through a diagonal pinch); 0 on solid."""
    _, labels = cv2.connectedComponents((~hm.solid).astype(np.uint8), connectivity=4)
    return labels


def touches_edge(labels: np.ndarray, label: int) -> bool:
    return bool(np.any(labels[0] == label) or np.any(labels[-1] == label)
                or np.any(labels[:, 0] == label) or np.any(labels[:, -1] == label))


# ---------------------------------------------------------------------------------------------
# Walls
# ---------------------------------------------------------------------------------------------

def trace_outlines(solid: np.ndarray, close_border: bool) -> list[Outline]:
    """Every outline of the solid regions, holes included, each simplified to within a pixel.

    close_border: the image's border becomes a wall face (the map is open at a side): the image
    is framed by one solid pixel before tracing, and the frame's own outer outline is dropped, so
    what remains runs along the border, merged with the solid regions that touch it."""
    k = TRACE_UPSAMPLE
    pad = 1 if close_border else 0
    mask = solid.astype(np.uint8)
    if pad:
        mask = cv2.copyMakeBorder(mask, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=1)
    up = np.repeat(np.repeat(mask, k, axis=0), k, axis=1)
    up = cv2.copyMakeBorder(up, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)   # cv2 ignores the edge row
    contours, hierarchy = cv2.findContours(up, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return []
    hierarchy = hierarchy[0]
    outlines = []
    for contour, (_, _, child, parent) in zip(contours, hierarchy):
        outer = parent < 0
        x, y, w, h = cv2.boundingRect(contour)
        if pad and outer and w == up.shape[1] - 2 and h == up.shape[0] - 2:
            continue                                  # the frame's outside: beyond the image
        simple = _simplify(_four_connected(contour.reshape(-1, 2), up))
        if simple is None:
            continue
        # sub-pixel centres -> uv pixel edges of the original image
        uv = (simple.astype(float) - 1 + 0.5) / k - pad
        outlines.append(Outline(uv=uv, outer=outer, has_holes=outer and child >= 0))
    return outlines


def _four_connected(contour: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The contour with the solid pixel put back at every diagonal step: cv2 follows 8-connected
    boundaries, so it cuts each concave corner of a region (a room's corner, seen from its walls)
    by a diagonal; with the corner pixel in, axis-aligned walls come out axis-aligned."""
    step = np.roll(contour, -1, axis=0) - contour
    diagonal = np.flatnonzero((np.abs(step[:, 0]) == 1) & (np.abs(step[:, 1]) == 1))
    if len(diagonal) == 0:
        return contour
    here = contour[diagonal]
    across = here + np.column_stack((step[diagonal, 0], np.zeros(len(diagonal), int)))   # x first
    along = here + np.column_stack((np.zeros(len(diagonal), int), step[diagonal, 1]))    # y first
    across_solid = mask[across[:, 1], across[:, 0]] > 0
    along_solid = mask[along[:, 1], along[:, 0]] > 0
    corner = np.where(across_solid[:, None], across, along)
    pinch = ~across_solid & ~along_solid              # two regions touching at a corner: keep the cut
    return np.insert(contour, diagonal[~pinch] + 1, corner[~pinch], axis=0)


def _simplify(contour: np.ndarray) -> np.ndarray | None:
    """approxPolyDP to within APPROX_EPS_PX; a thin feature that would collapse to a line (or lose
    most of its area) gets a finer epsilon. None for a contour with no area (never a wall)."""
    raw_area = abs(cv2.contourArea(contour))
    if raw_area <= 0:
        return None
    eps = APPROX_EPS_PX * TRACE_UPSAMPLE
    while True:
        simple = cv2.approxPolyDP(contour, eps, True).reshape(-1, 2)
        if len(simple) >= 3 and abs(cv2.contourArea(simple.astype(np.float32))) >= raw_area / 2:
            return simple
        if eps <= MIN_EPS_PX * TRACE_UPSAMPLE:
            return simple if len(simple) >= 3 else None
        eps /= 2


def outline_segments(outlines: list[Outline], frame: PixelFrame) -> np.ndarray:
    """(W, 2, 2) world wall faces of the outlines, each closed chain in order."""
    segs = [np.stack((p, np.roll(p, -1, axis=0)), axis=1) for p in (frame.to_world(o.uv) for o in outlines)]
    return np.concatenate(segs).reshape(-1, 2, 2) if segs else np.zeros((0, 2, 2))


# ---------------------------------------------------------------------------------------------
# Doors
# ---------------------------------------------------------------------------------------------

def find_doors(hm: Heightmap, walls: np.ndarray) -> np.ndarray:
    """(D, 2, 2) world doorways, one per grey region: a segment through the region's middle along
    the axis whose two ends meet solid (the long one when both or neither do), from the solid on
    one side to the solid on the other; each end moved onto the nearest wall face within
    DOOR_SNAP_PX, so doors touch the traced walls."""
    n, labels = cv2.connectedComponents(hm.door.astype(np.uint8), connectivity=8)
    doors = []
    for label in range(1, n):
        rows, cols = np.nonzero(labels == label)
        centres = np.column_stack((cols + 0.5, rows + 0.5)).astype(np.float32)
        rect = cv2.minAreaRect(centres)
        centre, axes = _rect_axes(rect, grow=1.0)     # pixel centres -> pixel edges
        candidates = [centre + np.outer((-length / 2, length / 2), d) for d, length in axes]
        ends_solid = [_meets_solid(hm.solid, c, d) for c, (d, _) in zip(candidates, axes)]
        uv = candidates[1] if ends_solid[1] and not ends_solid[0] else candidates[0]
        doors.append(_snap(hm.frame.to_world(uv), walls, DOOR_SNAP_PX * hm.frame.resolution))
    doors = np.array(doors, dtype=float).reshape(-1, 2, 2)
    mids = doors.mean(axis=1)
    order = np.lexsort((np.round(mids[:, 0], 3), np.round(mids[:, 1], 3)))  # by y, then x
    return doors[order]


def _rect_axes(rect, grow: float = 0.0) -> tuple[np.ndarray, list[tuple[np.ndarray, float]]]:
    """A cv2 rotated rect as its centre and its two axes (unit direction, side length + grow),
    the long one first; read off cv2.boxPoints so no angle convention is assumed."""
    corners = cv2.boxPoints(rect).astype(float)
    e0, e1 = corners[1] - corners[0], corners[2] - corners[1]
    l0, l1 = float(np.linalg.norm(e0)), float(np.linalg.norm(e1))
    if l0 > 0:
        d0 = e0 / l0
    else:                                             # a one-pixel line: its rect has no width
        d0 = np.array([e1[1], -e1[0]]) / l1 if l1 > 0 else np.array([1.0, 0.0])
    axes = [(d0, l0 + grow), (np.array([-d0[1], d0[0]]), l1 + grow)]
    axes.sort(key=lambda ax: -ax[1])
    return corners.mean(axis=0), axes


def _meets_solid(solid: np.ndarray, ends: np.ndarray, direction: np.ndarray) -> bool:
    """Both ends of a candidate door (uv) have a solid pixel just beyond them."""
    rows, cols = solid.shape
    for end, sign in ((ends[0], -1.0), (ends[1], 1.0)):
        col, row = np.floor(end + sign * 0.5 * direction).astype(int)
        if not (0 <= row < rows and 0 <= col < cols and solid[row, col]):
            return False
    return True


def _snap(door: np.ndarray, walls: np.ndarray, reach: float) -> np.ndarray:
    if len(walls) == 0:
        return door
    out = door.copy()
    a, b = walls[:, 0], walls[:, 1]
    ab = b - a
    length2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    for k, p in enumerate(door):
        t = np.clip(((p - a) * ab).sum(axis=1) / length2, 0.0, 1.0)
        foot = a + t[:, None] * ab
        d = np.linalg.norm(foot - p, axis=1)
        if d.min() <= reach:
            out[k] = foot[int(np.argmin(d))]
    return out
