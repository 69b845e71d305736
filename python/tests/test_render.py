"""glory.render: the picture as linear floats and as sRGB, the same pixels as `glory render`'s
PNG, and the renderer's errors with the CLI's messages."""

import struct
import subprocess
import zlib

import numpy as np
import pytest

import glory

SCENE = dict(width=48, height=32, wavelengths_nm="400:700:7", tolerance=1e-2)


def read_png_rgb8(path):
    """The pixels of an 8-bit RGB PNG, non-interlaced (what the renderer writes), by PNG's spec."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        (length,), kind = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (8, 2)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = 3 * width
    out = np.zeros((height, stride), dtype=np.int32)
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        cur = np.zeros(stride, dtype=np.int32)
        for i in range(stride):
            a = cur[i - 3] if i >= 3 else 0
            b = prev[i]
            c = prev[i - 3] if i >= 3 else 0
            if f == 0:
                pred = 0
            elif f == 1:
                pred = a
            elif f == 2:
                pred = b
            elif f == 3:
                pred = (a + b) // 2
            else:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            cur[i] = (line[i] + pred) & 0xFF
        out[y] = cur
        prev = cur
    return out.reshape(height, width, 3).astype(np.uint8)


def srgb_encode(v):
    v = np.clip(v.astype(np.float64), 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def test_render_returns_linear_and_srgb_like_the_cli(glory_cli, tmp_path, cache_dir):
    pic = glory.render("fog", sun_elevation_deg=20, **SCENE, cache=cache_dir)
    assert pic.linear.shape == (32, 48, 3) and pic.linear.dtype == np.float32
    assert pic.srgb.shape == (32, 48, 3) and pic.srgb.dtype == np.uint8
    assert np.all(np.isfinite(pic.linear)) and pic.linear.max() > 0
    assert pic.exposure_scale > 0 and pic.sun_elevation_deg == 20
    assert pic.table.origin == "built" and pic.second_table is None
    # tone="clip": each channel clipped at 1, so the bytes are the sRGB encoding of `linear`.
    clip = glory.render("fog", sun_elevation_deg=20, tone="clip", **SCENE, cache=cache_dir)
    np.testing.assert_array_equal(clip.linear, pic.linear)
    np.testing.assert_array_equal(clip.srgb, np.round(srgb_encode(clip.linear) * 255).astype(np.uint8))
    # The default tone compresses highlights only: colours whose largest channel is at most 0.8
    # are left as they are.
    low = pic.linear.max(axis=2) <= 0.8
    assert low.any()
    np.testing.assert_array_equal(pic.srgb[low], clip.srgb[low])
    png = tmp_path / "fog.png"
    subprocess.run(
        [glory_cli, "render", "--preset", "fog", "--sun-elevation-deg", "20", "--width", "48",
         "--height", "32", "--wavelengths-nm", "400:700:7", "--tolerance", "1e-2",
         "--cache-dir", str(cache_dir), "--out", str(png)],
        check=True, capture_output=True,
    )
    np.testing.assert_array_equal(read_png_rgb8(png), pic.srgb)
    sixteen = glory.render("fog", sun_elevation_deg=20, bits=16, **SCENE, cache=cache_dir)
    assert sixteen.srgb.dtype == np.uint16 and sixteen.table.origin == "cache"
    np.testing.assert_array_equal(sixteen.linear, pic.linear)


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        (dict(width=0), ["--width", "0"]),
        (dict(sun_elevation_deg=95.0), ["--sun-elevation-deg", "95"]),
        (dict(preset="nowhere"), ["--preset", "nowhere"]),
    ],
)
def test_render_errors_are_the_cli_messages(glory_cli, kwargs, flags, tmp_path):
    with pytest.raises(glory.InvalidInputError) as e:
        glory.render(**kwargs, cache=False)
    p = subprocess.run([glory_cli, "render", *flags, "--no-cache", "--out", str(tmp_path / "x.png")],
                       capture_output=True, text=True)
    assert p.returncode == 2
    want = p.stderr.strip()[len("glory: "):]
    flag = flags[0]
    assert str(e.value) == want.replace(flag, flag[2:].replace("-", "_"), 1)
    with pytest.raises(glory.InvalidInputError, match="^width: -3 is out of range"):
        glory.render(width=-3, cache=False)
