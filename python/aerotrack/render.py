"""``render()`` pictures drawn with numpy alone: a top-down map and the camera frame.

The top-down map (left) is centred on the vehicle, north up: the vehicle (red, with its
heading), the UAV (blue), the camera's ground footprint (green) and the optical axis
(grey). The camera frame (right) is the image as the detector sees it: the vehicle's
projected box (white when detected, red when not), the image centre (crosshair), darkened
during a signal cut.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from ._aerotrack import Env

SIZE = 240  # pixels of each panel (square)

Image = NDArray[np.uint8]
Point = tuple[float, float]
Colour = tuple[int, int, int]


def _line(img: Image, p0: Point, p1: Point, colour: Colour) -> None:
    (x0, y0), (x1, y1) = p0, p1
    n = int(max(abs(x1 - x0), abs(y1 - y0), 1)) + 1
    xs = np.linspace(x0, x1, n).round().astype(int)
    ys = np.linspace(y0, y1, n).round().astype(int)
    ok = (xs >= 0) & (xs < img.shape[1]) & (ys >= 0) & (ys < img.shape[0])
    img[ys[ok], xs[ok]] = colour


def _disc(img: Image, centre: Point, radius: float, colour: Colour) -> None:
    h, w = img.shape[:2]
    yy, xx = np.ogrid[:h, :w]
    mask = (xx - centre[0]) ** 2 + (yy - centre[1]) ** 2 <= radius**2
    img[mask] = colour


def top_down(env: Env) -> Image:
    """The top-down map of the Rust environment ``env`` as a SIZE x SIZE x 3 uint8 array."""
    info = env.info()
    img = np.full((SIZE, SIZE, 3), 235, dtype=np.uint8)
    vehicle = info["vehicle_position"][:2]
    uav = info["uav_position"][:2]
    fp = env.footprint()
    extent = max(float(np.abs(uav - vehicle).max()), 50.0)
    if fp is not None:
        extent = max(extent, float(np.abs(fp - vehicle).max()))
    scale = 0.45 * SIZE / extent  # pixels per metre

    def px(p: NDArray[np.float64]) -> Point:
        return (SIZE / 2 + (p[0] - vehicle[0]) * scale, SIZE / 2 - (p[1] - vehicle[1]) * scale)

    if fp is not None:
        for k in range(4):
            _line(img, px(fp[k]), px(fp[(k + 1) % 4]), (40, 160, 40))
        aim = fp.mean(axis=0)
        _line(img, px(uav), px(aim), (150, 150, 150))
    heading = info["vehicle_heading_rad"]
    tip = vehicle + 15.0 / scale * np.array([np.cos(heading), np.sin(heading)])
    _disc(img, px(vehicle), 4, (200, 30, 30))
    _line(img, px(vehicle), px(tip), (200, 30, 30))
    _disc(img, px(uav), 4, (30, 60, 200))
    return img


def camera_frame(env: Env) -> Image:
    """The camera frame of ``env`` (the image scaled to SIZE wide, padded to SIZE high)."""
    info = env.info()
    width, height = env.image_size
    s = SIZE / width
    h = max(1, round(height * s))
    frame = np.full((h, SIZE, 3), 90, dtype=np.uint8)
    c = info["centre_px"]
    if c is not None and info["area_px"] > 0:
        half = max(1.0, 0.5 * np.sqrt(info["area_px"]) * s)
        cx, cy = SIZE / 2 + c[0] * s, h / 2 + c[1] * s
        x0, x1 = int(max(0, cx - half)), int(min(SIZE, cx + half + 1))
        y0, y1 = int(max(0, cy - half)), int(min(h, cy + half + 1))
        if x0 < x1 and y0 < y1:
            frame[y0:y1, x0:x1] = (240, 240, 240) if info["detected"] else (220, 60, 60)
    _line(frame, (SIZE / 2 - 8, h / 2), (SIZE / 2 + 8, h / 2), (255, 220, 0))
    _line(frame, (SIZE / 2, h / 2 - 8), (SIZE / 2, h / 2 + 8), (255, 220, 0))
    if info["signal_cut"]:
        frame //= 2
    out = np.zeros((SIZE, SIZE, 3), dtype=np.uint8)
    top = (SIZE - h) // 2
    out[top : top + h] = frame[: SIZE - top]
    return out


def draw_frame(env: Env) -> Image:
    """Both panels side by side: a SIZE x 2*SIZE x 3 uint8 RGB array."""
    return np.concatenate([top_down(env), camera_frame(env)], axis=1)
