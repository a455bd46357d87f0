"""Colour and shape words of feature descriptions, and their meaning for the offline backends.

A description such as "vertical thin red pin" or "little metal door handle" is read as one
colour (the first colour word) and one shape class (the first shape noun that is not a
modifier of the next shape noun: "door handle" is a handle, "whiteboard brush" a brush).
Colours are OpenCV HSV ranges (H in [0, 180), S and V in [0, 255]); shape classes are what the
3D points of a segment look like (see :mod:`~tref6_ros.perception.grounding.shapes`).

Under light the HSV ranges were not set for (dim, coloured), :func:`chroma_mask` reads a
chromatic colour word as a hue in CIELAB with the lightness left out: the image's colour cast
(the median a*, b* of its least chromatic half, grey-world on the neutral surfaces) removed,
a pixel has the colour whose hue (the HSV range's centre, in Lab) is nearest to its own, if
its chroma stands out of the neutral pixels' chroma noise (median + 6 x 1.4826 MAD); below
that it is neutral (grey, white and black alike).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

# Shape classes.
ROD = "rod"  # thin elongated part standing out of its surroundings (pin, peg, post)
STRIP = "strip"  # thin elongated mark flush with a surface (seam, tape, edge)
OBJECT = "object"  # compact part standing out (cube, cap, ring, brush)
HANDLE = "handle"  # small part standing out of a larger surface (handle, knob)
STAIN = "stain"  # compact mark flush with a surface (stain, ink, spot)
PLANE = "plane"  # large flat part (board, panel, door)
SHAPE_CLASSES = (ROD, STRIP, OBJECT, HANDLE, STAIN, PLANE)

#: Shape nouns -> shape class.
SHAPE_WORDS: dict[str, str] = {
    **dict.fromkeys(
        ("pin", "rod", "peg", "post", "pole", "stick", "cylinder", "dowel", "shaft", "spike"), ROD
    ),
    **dict.fromkeys(
        ("seam", "strip", "tape", "edge", "gap", "line", "hinge", "joint", "crack"), STRIP
    ),
    **dict.fromkeys(
        (
            "cube",
            "block",
            "box",
            "cap",
            "ring",
            "object",
            "lid",
            "bottle",
            "brush",
            "eraser",
            "sponge",
            "tool",
            "torus",
            "cuboid",
            "item",
        ),
        OBJECT,
    ),
    **dict.fromkeys(("handle", "knob", "pull", "grip"), HANDLE),
    **dict.fromkeys(
        (
            "stain",
            "mark",
            "marking",
            "ink",
            "spot",
            "smudge",
            "dirt",
            "scribble",
            "blot",
            "smear",
            "splotch",
        ),
        STAIN,
    ),
    **dict.fromkeys(
        (
            "board",
            "whiteboard",
            "surface",
            "panel",
            "door",
            "plane",
            "wall",
            "table",
            "cabinet",
            "frame",
            "plate",
            "face",
        ),
        PLANE,
    ),
}

#: Colour name -> list of (lower, upper) HSV bounds (inclusive, cv2.inRange convention).
COLOUR_RANGES: dict[str, list[tuple[tuple[int, int, int], tuple[int, int, int]]]] = {
    "red": [((0, 110, 50), (8, 255, 255)), ((168, 110, 50), (179, 255, 255))],
    "orange": [((9, 110, 80), (19, 255, 255))],
    "yellow": [((20, 90, 80), (34, 255, 255))],
    "green": [((35, 80, 40), (85, 255, 255))],
    "cyan": [((86, 80, 40), (97, 255, 255))],
    "blue": [((98, 110, 40), (128, 255, 255))],
    "purple": [((129, 70, 40), (160, 255, 255))],
    "pink": [((161, 50, 80), (167, 255, 255))],
    "brown": [((5, 60, 20), (20, 200, 120))],
    "white": [((0, 0, 185), (179, 45, 255))],
    "grey": [((0, 0, 60), (179, 45, 184))],
    "black": [((0, 0, 0), (179, 255, 45))],
}

#: The colours without a hue (neutral tones); the others are chromatic.
ACHROMATIC = ("grey", "white", "black")
#: Chromatic colours told apart by lightness, not hue (brown is a dark orange): no Lab hue.
BY_LIGHTNESS = ("brown",)
#: A chroma (Lab units) this small is neutral whatever the measured noise.
MIN_CHROMA = 8.0

#: Words that mean one of the colours above.
COLOUR_ALIASES: dict[str, str] = {
    **{name: name for name in COLOUR_RANGES},
    "gray": "grey",
    "metal": "grey",
    "metallic": "grey",
    "silver": "grey",
    "steel": "grey",
    "chrome": "grey",
    "aluminium": "grey",
    "aluminum": "grey",
    "violet": "purple",
    "magenta": "pink",
    "turquoise": "cyan",
    "teal": "cyan",
    "navy": "blue",
    "crimson": "red",
    "golden": "yellow",
    "gold": "yellow",
}

_WORD = re.compile(r"[a-z]+")


@dataclass(frozen=True)
class FeatureQuery:
    """What the offline backends read in a description: a colour and a shape class."""

    text: str
    colour: str | None
    shape: str | None
    noun: str | None


def _singular(word: str) -> str:
    if word.endswith("es") and word[:-2] in SHAPE_WORDS:
        return word[:-2]
    if word.endswith("s") and word[:-1] in SHAPE_WORDS:
        return word[:-1]
    return word


def parse_description(text: str) -> FeatureQuery:
    """Colour and shape class of a description (either may be None when no word matches)."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError("feature description must be a non-empty string")
    words = [_singular(w) for w in _WORD.findall(text.lower())]
    colour = next((COLOUR_ALIASES[w] for w in words if w in COLOUR_ALIASES), None)
    noun = None
    for i, word in enumerate(words):
        if word not in SHAPE_WORDS:
            continue
        modifier = i + 1 < len(words) and words[i + 1] in SHAPE_WORDS
        if not modifier:
            noun = word
            break
    if noun is None:  # only modifiers: take the last shape word
        noun = next((w for w in reversed(words) if w in SHAPE_WORDS), None)
    return FeatureQuery(text, colour, SHAPE_WORDS.get(noun) if noun else None, noun)


def colour_mask(hsv: np.ndarray, colour: str) -> np.ndarray:
    """(H, W) bool mask of the pixels of ``colour`` in an OpenCV HSV image."""
    import cv2

    if colour not in COLOUR_RANGES:
        raise ValueError(f"unknown colour {colour!r}; known: {sorted(COLOUR_RANGES)}")
    mask = np.zeros(hsv.shape[:2], dtype=np.uint8)
    for lo, hi in COLOUR_RANGES[colour]:
        mask |= cv2.inRange(hsv, np.array(lo, np.uint8), np.array(hi, np.uint8))
    return mask.astype(bool)


def same_family(colour: str, other: str | None) -> bool:
    """Whether both colours are chromatic or both achromatic (red and green; grey and black)."""
    return (colour in ACHROMATIC) == (other in ACHROMATIC)


def colour_of(hsv_pixels: np.ndarray) -> str:
    """The colour name most of the (N, 3) HSV pixels fall in ('grey' if none)."""
    pix = np.asarray(hsv_pixels, dtype=np.int32).reshape(-1, 3)
    counts = {}
    for name, ranges in COLOUR_RANGES.items():
        inside = np.zeros(len(pix), dtype=bool)
        for lo, hi in ranges:
            inside |= np.all((pix >= lo) & (pix <= hi), axis=1)
        counts[name] = int(inside.sum())
    best = max(counts, key=counts.get)
    return best if counts[best] > 0 else "grey"


def _hue_centre(colour: str) -> float:
    """Circular mean (OpenCV hue units) of the centres of a colour's HSV hue ranges."""
    angles = [np.pi * (lo[0] + hi[0]) / 180.0 for lo, hi in COLOUR_RANGES[colour]]
    if len(angles) > 1 and max(angles) - min(angles) > np.pi:  # red wraps around 0
        angles = [a - 2 * np.pi if a > np.pi else a for a in angles]
    return float(np.mean(angles) * 90.0 / np.pi) % 180.0


@lru_cache(maxsize=1)
def lab_hues() -> dict[str, float]:
    """Lab hue angle (rad) of each chromatic colour's HSV centre (saturated, bright)."""
    import cv2

    out = {}
    for name in COLOUR_RANGES:
        if name in ACHROMATIC or name in BY_LIGHTNESS:
            continue
        hsv = np.array([[[round(_hue_centre(name)), 255, 220]]], np.uint8)
        rgb = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB).astype(np.float32) / 255.0
        lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab)[0, 0]
        out[name] = float(np.arctan2(lab[2], lab[1]))
    return out


def hue_chroma(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(hue angle rad, chroma, chroma threshold) of an RGB image in cast-corrected CIELAB.

    The cast is the median (a*, b*) of the least chromatic half of the pixels; the threshold
    is their chroma's median + 6 robust standard deviations (at least :data:`MIN_CHROMA`).
    """
    import cv2

    lab = cv2.cvtColor(np.asarray(rgb, np.float32) / 255.0, cv2.COLOR_RGB2Lab)
    a, b = lab[..., 1], lab[..., 2]
    chroma = np.hypot(a, b)
    neutral = chroma <= np.median(chroma)
    a = a - np.median(a[neutral])
    b = b - np.median(b[neutral])
    chroma = np.hypot(a, b)
    base = chroma[neutral]
    centre = float(np.median(base))
    spread = 1.4826 * float(np.median(np.abs(base - centre)))
    return np.arctan2(b, a), chroma, max(MIN_CHROMA, centre + 6.0 * spread)


def chroma_mask(hue: np.ndarray, chroma: np.ndarray, threshold: float, colour: str) -> np.ndarray:
    """(H, W) bool: pixels chromatic enough whose Lab hue is nearest ``colour``'s.

    A neutral tone (grey, white, black) is every pixel below the chroma threshold: under
    coloured light, lightness does not tell a metal handle from a white wall, depth does.

    Raises
    ------
    ValueError
        If ``colour`` has no hue of its own (neutral tones, brown).
    """
    if colour in ACHROMATIC:  # lightness left out: one neutral class for grey, white, black
        return chroma < threshold
    hues = lab_hues()
    if colour not in hues:
        raise ValueError(f"colour {colour!r} has no Lab hue; hue colours: {sorted(hues)}")
    names = list(hues)
    gaps = np.stack([np.abs((hue - hues[n] + np.pi) % (2.0 * np.pi) - np.pi) for n in names])
    return (chroma >= threshold) & (np.argmin(gaps, axis=0) == names.index(colour))


def has_hue(colour: str) -> bool:
    """Whether :func:`chroma_mask` can read ``colour`` (a chromatic colour told by hue, or
    a neutral tone).
    """
    return colour in lab_hues() or colour in ACHROMATIC
