"""Compares glory's picture of the `fog` preset at 550 nm with Mitsuba 3's (render/tests/it/mitsuba_fog.py).

    python compare.py input.json mitsuba.json out.png

Prints, per ring of angle from the antisolar point, the mean pi L / E of both, their ratio and the
Monte Carlo standard error of that mean; writes out.png: glory | Mitsuba | (glory - Mitsuba) / sigma
(grey 0, white +3, black -3), one row, each pixel 4 × 4, 8-bit grey, both pictures on glory's
scale (its 99.5th percentile at 83 %).
"""

import json
import struct
import sys
import zlib

import numpy as np


def png(path, a):
    h, w = a.shape
    raw = b"".join(b"\x00" + bytes(row) for row in a.astype(np.uint8))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


def main():
    inp = json.load(open(sys.argv[1]))
    mit = json.load(open(sys.argv[2]))
    w, h = inp["width"], inp["height"]
    g = np.array(inp["glory"]).reshape(h, w)
    m = np.array(mit["mean"]).reshape(h, w)
    e = np.array(mit["stderr"]).reshape(h, w)
    f = w / 2 / np.tan(np.radians(inp["fov_deg"]) / 2)
    y, x = np.mgrid[0:h, 0:w]
    r = np.degrees(np.arctan(np.hypot(x + 0.5 - w / 2, y + 0.5 - h / 2) / f))
    # Pixels whose ray goes above the horizon see glory's Rayleigh sky and Mitsuba's black, and those
    # within 0.3° below it meet the fog more than 2 km away, beyond Mitsuba's slab (6 km wide about
    # the antisolar point) but not glory's (unbounded): left out. The camera looks down at the sun's
    # elevation e; a pixel's ray rises by its height in the image.
    el = np.radians(inp["sun_elevation_deg"])
    yy = (h / 2 - (y + 0.5)) / f
    fog = (-np.sin(el) + yy * np.cos(el)) / np.hypot(1, yy) < -0.005
    print("gamma (deg)   pixels   glory    Mitsuba  ratio   +-(1 sigma)   (fog pixels only)")
    for lo, hi in [(0, 0.6), (0.6, 2), (2, 4), (4, 8), (8, 14), (14, 30)]:
        k = (r >= lo) & (r < hi) & fog
        if k.sum() == 0:
            continue
        gm, mm = g[k].mean(), m[k].mean()
        se = np.sqrt((e[k] ** 2).sum()) / k.sum()
        print(f"{lo:>4}-{hi:<4}    {k.sum():>6}   {gm:.4f}   {mm:.4f}   {gm / mm:.3f}   {se / mm:.3f}")
    top = 1.2 * np.percentile(g, 99.5)
    z = np.clip((g - m) / np.maximum(e, 1e-12), -3, 3)
    row = np.hstack([g / top * 255, np.full((h, 2), 255), m / top * 255, np.full((h, 2), 255), (z + 3) / 6 * 255])
    png(sys.argv[3], np.kron(np.clip(row, 0, 255), np.ones((4, 4))))


if __name__ == "__main__":
    main()
