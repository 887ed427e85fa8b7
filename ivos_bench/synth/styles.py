"""World styles: the appearance settings of the synthetic world (background family,
light, sensor, optics, compression, object materials, clutter, hands, camera shake).

A :class:`WorldStyle` holds *ranges*; every sequence (teaching session, task session,
DAVIS video) draws its own values from them with ``stable_rng(seed, "style", <sequence
key>)`` (a :class:`SequenceLook`), a stream of its own, so the generator's other streams
draw what they always drew. Per-instance choices (a stripe pattern on an object, its size
multiplier) are drawn from ``stable_rng(seed, "style", "object", instance)``, so an
instance keeps them across every session it appears in; the teaching room (one per world:
the robot's camera stands in one lab) from ``stable_rng(seed, "style", "lab")``.

``standard`` is the generator as it always was (the same bytes): a style whose every
field is the default takes the old code path and draws nothing from the style streams.

Held out: ``heldout-tiles`` and ``heldout-dim`` were fixed before any training and must
never be used for training or for choosing settings; :data:`HELD_OUT_FIELDS` names the
fields on which each lies outside ``varied`` (the training distribution), and a test
fails if ``varied`` is widened into them. Every source is procedural project code (no
image data is shipped or downloaded): its licence is the project's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import cv2
import numpy as np

from ivos_bench.synth.shapes import TEX, Appearance, stable_rng

Range = tuple[float, float]

#: Background families a style can weight.
FAMILIES = ("room", "natural", "tiles")
#: Skin tone 0 (darkest) .. 1 (lightest) runs linearly between these RGB values.
SKIN_DARK, SKIN_LIGHT = (100.0, 62.0, 44.0), (246.0, 208.0, 178.0)


def _check_range(name: str, r: object, lo: float, hi: float) -> None:
    if not (isinstance(r, tuple) and len(r) == 2
            and all(isinstance(v, (int, float)) and math.isfinite(v) for v in r)):
        raise ValueError(f"WorldStyle.{name} must be a (low, high) pair of numbers, got {r!r}")
    if r[0] > r[1]:
        raise ValueError(f"WorldStyle.{name}: low {r[0]} is above high {r[1]}")
    if r[0] < lo or r[1] > hi:
        raise ValueError(f"WorldStyle.{name}: {r} is outside [{lo}, {hi}]")


@dataclass(frozen=True)
class WorldStyle:
    """Ranges (low, high) each sequence draws its appearance from (uniformly).

    - ``room``, ``natural``, ``tiles``: weights of the background families (room: the
      wall-and-table room; natural: a 1/f^b texture with exponent ``natural_b``, colours
      from a random per-channel mix, ``natural_blobs`` large soft blobs; tiles: a tiled or
      brick wall with grout lines and per-tile colour jitter, a table below);
    - ``white_balance``: per-channel (red, green, blue) gain ranges; ``exposure``: overall
      gain; ``falloff``: strength of an extra light falloff across the frame (its
      direction is drawn uniformly);
    - ``noise``: sensor noise sigma (grey levels) replacing the illumination's, None: the
      illumination's; ``blur``: Gaussian sigma (px) applied to the lit image before the
      noise; ``jpeg``: JPEG quality, None: the preset's;
    - ``stripes``: probability that an instance's textures carry a stripe/check pattern;
      ``specular``: strength (fraction of full white) of a soft highlight on object parts;
      ``object_size``: size multiplier of every instance;
    - ``clutter``: extra static clutter shapes in the background;
    - ``skin``: skin tone 0 (dark) .. 1 (light), None: the generator's tones; ``sleeve``:
      sleeve channel values, None: the generator's;
    - ``shake``: camera drift/shake amplitude (px), a global image translation of
      everything drawn in a frame before rasterisation (masks stay exact).
    """

    name: str = "standard"
    room: float = 1.0
    natural: float = 0.0
    tiles: float = 0.0
    natural_b: Range = (2.0, 2.0)
    natural_blobs: Range = (0.0, 0.0)
    white_balance: tuple[Range, Range, Range] = ((1.0, 1.0), (1.0, 1.0), (1.0, 1.0))
    exposure: Range = (1.0, 1.0)
    falloff: Range = (0.0, 0.0)
    noise: Range | None = None
    blur: Range = (0.0, 0.0)
    jpeg: Range | None = None
    stripes: float = 0.0
    specular: Range = (0.0, 0.0)
    object_size: Range = (1.0, 1.0)
    clutter: Range = (0.0, 0.0)
    skin: Range | None = None
    sleeve: Range | None = None
    shake: Range = (0.0, 0.0)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError("WorldStyle.name must be a non-empty string")
        for fam in FAMILIES:
            v = getattr(self, fam)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"WorldStyle.{fam}: a weight must be a number >= 0, got {v!r}")
        if self.room + self.natural + self.tiles <= 0:
            raise ValueError("WorldStyle.room/natural/tiles: the weights sum to 0")
        if not (isinstance(self.stripes, (int, float)) and 0 <= self.stripes <= 1):
            raise ValueError(f"WorldStyle.stripes: a probability in [0, 1], got {self.stripes!r}")
        _check_range("natural_b", self.natural_b, 0.5, 4.0)
        _check_range("natural_blobs", self.natural_blobs, 0, 20)
        if not (isinstance(self.white_balance, tuple) and len(self.white_balance) == 3):
            raise ValueError("WorldStyle.white_balance must be three (low, high) pairs")
        for c, r in zip("rgb", self.white_balance, strict=True):
            _check_range(f"white_balance[{c}]", r, 0.2, 3.0)
        _check_range("exposure", self.exposure, 0.1, 3.0)
        _check_range("falloff", self.falloff, 0.0, 0.8)
        if self.noise is not None:
            _check_range("noise", self.noise, 0.0, 40.0)
        _check_range("blur", self.blur, 0.0, 5.0)
        if self.jpeg is not None:
            _check_range("jpeg", self.jpeg, 1, 100)
        _check_range("specular", self.specular, 0.0, 1.0)
        _check_range("object_size", self.object_size, 0.3, 2.0)
        _check_range("clutter", self.clutter, 0, 60)
        if self.skin is not None:
            _check_range("skin", self.skin, 0.0, 1.0)
        if self.sleeve is not None:
            _check_range("sleeve", self.sleeve, 0.0, 255.0)
        _check_range("shake", self.shake, 0.0, 40.0)

    @property
    def is_standard(self) -> bool:
        """Whether every field but the name is the default: the generator's old path."""
        return all(getattr(self, f.name) == f.default for f in fields(self) if f.name != "name")

    @property
    def pad(self) -> int:
        """Pixels of background drawn beyond each frame edge for the camera shake."""
        return math.ceil(self.shake[1]) + 1 if self.shake[1] > 0 else 0

    def as_json(self) -> dict[str, object]:
        """The style's fields (tuples as lists) for dataset metadata."""
        def conv(v: object) -> object:
            return [conv(x) for x in v] if isinstance(v, tuple) else v
        return {f.name: conv(getattr(self, f.name)) for f in fields(self)}

    def draw(self, seed: int, *key: str | int) -> SequenceLook:
        """The values of the sequence ``key`` in the world of ``seed``."""
        rng = stable_rng(seed, "style", *key)
        return _draw(self, seed, rng)


def _u(rng: np.random.Generator, r: Range) -> float:
    return float(rng.uniform(r[0], r[1])) if r[1] > r[0] else float(r[0])


def family(style: WorldStyle, rng: np.random.Generator) -> str:
    """A background family drawn by the style's weights."""
    w = np.array([style.room, style.natural, style.tiles], np.float64)
    return FAMILIES[int(rng.choice(3, p=w / w.sum()))]


@dataclass(frozen=True)
class SequenceLook:
    """One sequence's drawn appearance (see :class:`WorldStyle` for each value)."""

    style: WorldStyle
    seed: int
    family: str
    natural_b: float
    natural_blobs: int
    white_balance: tuple[float, float, float]
    exposure: float
    falloff_angle: float
    falloff: float
    noise: float | None
    blur: float
    jpeg: int | None
    specular: float
    clutter: int
    skin: tuple[float, float, float] | None
    sleeve: tuple[float, float, float] | None
    shake: float
    offsets_seed: int

    def offsets(self, n: int) -> np.ndarray:
        """(n, 2) integer x/y scene shifts (px) of the camera shake over n frames: a slow
        drift plus a faster tremor, at most ``shake`` px from the rest position."""
        if self.shake <= 0:
            return np.zeros((n, 2), np.int64)
        rng = np.random.default_rng(self.offsets_seed)
        t = np.arange(n, dtype=np.float64)[:, None]
        ph = rng.uniform(0, 2 * np.pi, (3, 2))
        fr = rng.uniform([0.02, 0.15, 0.35], [0.08, 0.3, 0.5])[:, None]
        path = (0.55 * np.sin(2 * np.pi * fr[0] * t + ph[0])
                + 0.3 * np.sin(2 * np.pi * fr[1] * t + ph[1])
                + 0.15 * np.sin(2 * np.pi * fr[2] * t + ph[2]))
        return np.clip(np.rint(self.shake * path), -self.shake, self.shake).astype(np.int64)

    def object_look(self, look: Appearance) -> Appearance:
        """``look`` with this style's material: the instance's stripes (drawn per
        instance), its size multiplier, and this sequence's specular highlight."""
        rng = stable_rng(self.seed, "style", "object", look.instance)
        st = self.style
        striped = bool(rng.random() < st.stripes)
        size = _u(rng, st.object_size)
        freq, check, ang = float(rng.uniform(3, 8)), bool(rng.random() < 0.4), rng.uniform(0, 1)
        spot = rng.uniform(0.2, 0.8, 2)
        front, back, top = look.front, look.back, look.top
        if striped:
            front = _pattern(front, freq, check, float(ang))
            back = _pattern(back, freq, check, float(ang))
        if self.specular > 0:
            front = _highlight(front, spot, self.specular)
            back = _highlight(back, spot, self.specular)
            top = _highlight(top, spot[::-1], self.specular)
        return replace(look, front=front, back=back, top=top, size=look.size * size)


_V, _UU = np.mgrid[0:TEX, 0:TEX].astype(np.float32) / (TEX - 1)


def _pattern(tex: np.ndarray, freq: float, check: bool, ang: float) -> np.ndarray:
    a = np.pi * (ang - 0.5) * 0.5
    s = np.sign(np.sin(2 * np.pi * freq * (np.cos(a) * _UU + np.sin(a) * _V)))
    if check:
        s = s * np.sign(np.sin(2 * np.pi * freq * _V))
    out = tex.astype(np.float32) * (1.0 + 0.28 * s)[..., None]
    return np.clip(out, 0, 255).astype(np.uint8)


def _highlight(tex: np.ndarray, spot: np.ndarray, strength: float) -> np.ndarray:
    d2 = (_UU - spot[0]) ** 2 + (_V - spot[1]) ** 2
    g = strength * np.exp(-d2 / (2 * 0.09**2))
    out = tex.astype(np.float32) * (1 - g[..., None]) + 255.0 * g[..., None]
    return np.clip(out, 0, 255).astype(np.uint8)


def _draw(style: WorldStyle, seed: int, rng: np.random.Generator) -> SequenceLook:
    fam = family(style, rng)
    b = _u(rng, style.natural_b)
    blobs = round(_u(rng, style.natural_blobs))
    wr, wg, wb_ = style.white_balance
    wb = (_u(rng, wr), _u(rng, wg), _u(rng, wb_))
    exposure = _u(rng, style.exposure)
    angle = float(rng.uniform(0, 2 * np.pi))
    falloff = _u(rng, style.falloff)
    noise = None if style.noise is None else _u(rng, style.noise)
    blur = _u(rng, style.blur)
    jpeg = None if style.jpeg is None else round(_u(rng, style.jpeg))
    specular = _u(rng, style.specular)
    clutter = round(_u(rng, style.clutter))
    skin: tuple[float, float, float] | None = None
    if style.skin is not None:
        t = _u(rng, style.skin)
        r, g, b3 = (d + t * (light - d) for d, light in zip(SKIN_DARK, SKIN_LIGHT, strict=True))
        skin = (r, g, b3)
    sleeve: tuple[float, float, float] | None = None
    if style.sleeve is not None:
        sleeve = (_u(rng, style.sleeve), _u(rng, style.sleeve), _u(rng, style.sleeve))
    shake = _u(rng, style.shake)
    off = int(rng.integers(2**32))
    return SequenceLook(style, seed, fam, b, blobs, wb, exposure, angle,
                        falloff, noise, blur, jpeg, specular, clutter, skin, sleeve, shake, off)


# -- backgrounds -----------------------------------------------------------------------

def natural_field(rng: np.random.Generator, h: int, w: int, b: float) -> np.ndarray:
    """A zero-mean, unit-std (h, w) float32 field whose power spectrum falls as 1/f^b."""
    fy = np.fft.fftfreq(h)[:, None]
    fx = np.fft.rfftfreq(w)[None, :]
    f = np.sqrt(fx * fx + fy * fy)
    f[0, 0] = 1.0
    amp = f ** (-b / 2.0)
    amp[0, 0] = 0.0
    phase = rng.uniform(0.0, 2.0 * np.pi, amp.shape)
    field = np.fft.irfft2(amp * np.exp(1j * phase), s=(h, w))
    return ((field - field.mean()) / (field.std() + 1e-9)).astype(np.float32)


def natural_texture(rng: np.random.Generator, h: int, w: int, b: float,
                    blobs: int = 0) -> np.ndarray:
    """An (h, w, 3) float32 RGB texture (0..255) with natural-image statistics: two 1/f^b
    fields mixed into the channels by a random per-channel mix around a random mean
    colour, then ``blobs`` large soft blobs of their own colours."""
    f = np.stack([natural_field(rng, h, w, b), natural_field(rng, h, w, b)], axis=-1)
    mean = rng.uniform(60, 190, 3).astype(np.float32)
    mix = rng.normal(0, 1, (2, 3)).astype(np.float32)
    mix[0] = np.abs(mix[0]) * 0.6 + 0.6  # a shared luminance component
    img = mean + float(rng.uniform(14, 30)) * (f @ mix)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    for _ in range(blobs):
        cx, cy = rng.uniform(0, w), rng.uniform(0, h)
        r = float(rng.uniform(0.12, 0.3)) * max(h, w)
        a = float(rng.uniform(0.3, 0.7)) * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2)
                                                  / (2 * r * r))
        img += a[..., None] * (rng.uniform(30, 225, 3).astype(np.float32) - img)
    return np.clip(img, 0, 255)


def tiles_texture(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """An (h, w, 3) float32 tiled (or brick, half-offset rows) wall: grout lines and a
    slight colour jitter per tile, soft shading."""
    brick = bool(rng.random() < 0.5)
    th = float(rng.uniform(0.06, 0.14)) * h
    tw = th * (float(rng.uniform(1.8, 2.6)) if brick else float(rng.uniform(0.9, 1.3)))
    grout = max(1.0, float(rng.uniform(0.08, 0.14)) * th)
    base = rng.uniform(90, 235, 3).astype(np.float32)
    grout_c = base * float(rng.uniform(0.45, 0.8))
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    row = np.floor(yy / th)
    xo = xx + (row % 2) * (0.5 * tw if brick else 0.0)
    col = np.floor(xo / tw)
    jitter = rng.normal(0, 7, (64, 64, 3)).astype(np.float32)
    ids = (row.astype(np.int64) % 64, col.astype(np.int64) % 64)
    img = base + jitter[ids]
    g = ((yy - row * th) < grout) | ((xo - col * tw) < grout)
    img[g] = grout_c
    sh = cv2.resize(rng.normal(0, 8, (3, 4)).astype(np.float32), (w, h),
                    interpolation=cv2.INTER_CUBIC)
    img += sh[..., None]
    return np.clip(img, 0, 255)


# -- the named styles ------------------------------------------------------------------

STYLES: dict[str, WorldStyle] = {
    "standard": WorldStyle(),
    "varied": WorldStyle(
        name="varied", room=0.5, natural=0.5, tiles=0.0, natural_b=(1.6, 2.6),
        natural_blobs=(0, 4),
        white_balance=((0.8, 1.25), (0.8, 1.25), (0.8, 1.25)), exposure=(0.7, 1.3),
        falloff=(0.0, 0.3), noise=(2.0, 9.0), blur=(0.0, 1.2), jpeg=(55, 95), stripes=0.3,
        specular=(0.0, 0.35), object_size=(0.85, 1.15), clutter=(0, 6), skin=(0.0, 1.0),
        sleeve=(20, 220), shake=(0.0, 4.0)),
    "heldout-tiles": WorldStyle(
        name="heldout-tiles", room=0.0, natural=0.0, tiles=1.0,
        white_balance=((0.85, 0.95), (1.3, 1.4), (1.05, 1.2)), exposure=(0.85, 1.1),
        falloff=(0.0, 0.2), noise=(3.0, 6.0), blur=(0.0, 0.6), jpeg=(40, 54), stripes=0.8,
        specular=(0.0, 0.2), object_size=(0.9, 1.1), clutter=(0, 4), skin=(0.1, 0.9),
        sleeve=(30, 200), shake=(4.5, 7.0)),
    "heldout-dim": WorldStyle(
        name="heldout-dim", room=0.0, natural=1.0, tiles=0.0, natural_b=(2.8, 3.3),
        natural_blobs=(1, 4),
        white_balance=((0.9, 1.15), (0.9, 1.1), (0.85, 1.1)), exposure=(0.5, 0.65),
        falloff=(0.1, 0.35), noise=(9.5, 12.0), blur=(1.3, 1.8), jpeg=(60, 90), stripes=0.3,
        specular=(0.5, 0.7), object_size=(0.9, 1.1), clutter=(8, 14), skin=(0.0, 1.0),
        sleeve=(20, 220), shake=(0.0, 3.0)),
}

#: What each held-out style holds out: fields on which its range lies outside ``varied``'s
#: (``white_balance[g]`` is the green gain; ``tiles`` the background family).
HELD_OUT_FIELDS: dict[str, tuple[str, ...]] = {
    "heldout-tiles": ("tiles", "white_balance[g]", "jpeg", "shake"),
    "heldout-dim": ("natural_b", "exposure", "noise", "blur", "specular", "clutter"),
}

#: One line per named style (``ivos-bench synth --help``).
STYLE_HELP: dict[str, str] = {
    "standard": "the generator as always (same bytes)",
    "varied": "the training distribution: room/natural backgrounds, wide light, noise, "
              "blur, JPEG, material, clutter, hand and camera-shake ranges",
    "heldout-tiles": "held out (never train on it): tiled walls, green fluorescent light, "
                     "JPEG 40-54, camera shake 4.5-7 px",
    "heldout-dim": "held out (never train on it): dim (exposure 0.5-0.65), smooth natural "
                   "backgrounds, noise 9.5-12, blur 1.3-1.8, strong highlights, clutter",
}


def get_style(name: str) -> WorldStyle:
    """The style called ``name``; KeyError lists the known ones."""
    if name not in STYLES:
        raise KeyError(f"unknown style {name!r} (known: {', '.join(STYLES)})")
    return STYLES[name]
