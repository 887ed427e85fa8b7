"""Training-time variety for the MotAdapt networks (``ivos-bench train --augment variety``):
what real cameras and labs vary and one synthetic generator does not.

Each transform draws its parameters from the batch's generator (``numpy.random.Generator``
seeded by ``[seed, step]``), so a training run stays reproducible. On a float32 RGB crop
(0..255) with its labels (0 background, 1 object, 255 ignored), in this order:

- **background** (students only, probability 0.3): the background pixels (label 0)
  replaced by a procedural texture with natural-image statistics — a power spectrum
  falling as 1/f^b with b in [1.6, 2.6] (photographs of natural scenes have b about 2),
  random phases, its own mean and contrast per channel — blended at 0.6-1.0 over the
  original;
- **white balance**: a gain per channel, log-uniform in [0.8, 1.25];
- **exposure and gamma**: a gain in [0.7, 1.3] and a gamma in [0.75, 1.35];
- **blur** (probability 0.4): a Gaussian of sigma in [0.4, 1.6] px (focus, motion);
- **sensor noise**: Gaussian, std in [0, 8] grey levels;
- **compression** (probability 0.5): JPEG at quality 35-90.

Labels and motion are never changed: these are appearance changes only. Every source is
procedural (no image data is shipped or downloaded).
"""

from __future__ import annotations

import cv2
import numpy as np

#: Probability of each optional transform.
P_BACKGROUND, P_BLUR, P_JPEG = 0.3, 0.4, 0.5
BACKGROUND_LABEL = 0


def natural_texture(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """An (h, w, 3) float32 texture in 0..255 with a 1/f^b power spectrum (b in
    [1.6, 2.6], one draw for all channels); each channel has its own random phases, mean
    (40..215) and contrast (std 10..60 grey levels)."""
    b = float(rng.uniform(1.6, 2.6))
    fy = np.fft.fftfreq(h)[:, None]
    fx = np.fft.rfftfreq(w)[None, :]
    f = np.sqrt(fx * fx + fy * fy)
    f[0, 0] = 1.0
    amplitude = f ** (-b / 2.0)  # power = amplitude^2 ~ 1/f^b
    amplitude[0, 0] = 0.0
    out = np.empty((h, w, 3), np.float32)
    for c in range(3):
        phase = rng.uniform(0.0, 2.0 * np.pi, amplitude.shape)
        field = np.fft.irfft2(amplitude * np.exp(1j * phase), s=(h, w))
        field = (field - field.mean()) / (field.std() + 1e-9)
        out[..., c] = float(rng.uniform(40, 215)) + float(rng.uniform(10, 60)) * field
    return np.clip(out, 0, 255)


def replace_background(img: np.ndarray, labels: np.ndarray,
                       rng: np.random.Generator) -> np.ndarray:
    """A copy of ``img`` whose background pixels (label 0) are blended (0.6-1.0) with a
    :func:`natural_texture`; object and ignored pixels are kept exactly."""
    out = np.array(img, dtype=np.float32, copy=True)
    tex = natural_texture(rng, *out.shape[:2])
    alpha = float(rng.uniform(0.6, 1.0))
    bg = labels == BACKGROUND_LABEL
    out[bg] = alpha * tex[bg] + (1.0 - alpha) * out[bg]
    return out


def vary(img: np.ndarray, labels: np.ndarray, rng: np.random.Generator, *,
         background: bool) -> np.ndarray:
    """``img`` (float32 (H, W, 3), 0..255) with the transforms above; ``background``
    allows the background replacement. Returns a new float32 array in 0..255."""
    out = np.array(img, dtype=np.float32, copy=True)
    if background and rng.random() < P_BACKGROUND:
        out = replace_background(out, labels, rng)
    out *= np.exp(rng.uniform(np.log(0.8), np.log(1.25), 3)).astype(np.float32)
    gain, gamma = float(rng.uniform(0.7, 1.3)), float(rng.uniform(0.75, 1.35))
    out = 255.0 * np.clip(out * gain / 255.0, 0.0, 1.0) ** gamma
    if rng.random() < P_BLUR:
        out = cv2.GaussianBlur(out, (0, 0), float(rng.uniform(0.4, 1.6)))
    std = float(rng.uniform(0.0, 8.0))
    out = out + rng.normal(0.0, std, out.shape).astype(np.float32)
    out = np.clip(out, 0, 255)
    if rng.random() < P_JPEG:
        quality = int(rng.integers(35, 91))
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(out.astype(np.uint8), cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_JPEG_QUALITY, quality])
        decoded = cv2.imdecode(buf, cv2.IMREAD_COLOR) if ok else None
        if decoded is not None:
            out = cv2.cvtColor(decoded, cv2.COLOR_BGR2RGB).astype(np.float32)
    return out.astype(np.float32)
