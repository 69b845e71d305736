"""Mitsuba 3 renders glory's fog scene from glory's Mitsuba export: an independent Monte Carlo check
of the whole picture, multiple scattering and the observer's shadow included.

    python mitsuba_scene.py INPUT.json > OUTPUT.json

INPUT: {"media": the Python module `glory lut export --to mitsuba-py` writes (glory-export's
`mitsuba::to_python`: a `homogeneous` medium with its `tabphase`, sigma_t per metre and albedo per
wavelength band), "bands": the ids of MEDIA to render (default all), "width", "height", "fov_deg",
"spp", "seeds", "sun_elevation_deg", "sun_azimuth_deg", "sun_diameter_deg" (0: a point sun),
"sun_points" (directional emitters over the disk), "top_below_eye_m", "depth_m", "silhouette": null
or {"width_m", "height_m", "centre_below_eye_m"}}.

The scene, in glory's frame (z up, azimuth from +y towards +x): a slab of the exported medium
(`volpath`, no depth limit) 12 km wide, centred under the antisolar point of the fog's top; the
camera at the eye looking at the antisolar point; the observer a black ellipse perpendicular to the
sun 1 m behind the eye towards the sun (out of the camera's view; its shadow is that of glory's
silhouette in parallel light). The sun: Mitsuba's `directional` emitter has no disk, so a disk of
angular diameter D is `sun_points` directional emitters of irradiance 1/K each at the points of a
sunflower (Vogel) pattern over the disk, r_k = (D/2) sqrt((k + 1/2)/K), phi_k = k * 137.508 deg:
equal-area, a uniform disk (no limb darkening), as glory's disk blur and shadow take it. Total
irradiance 1 on a surface facing the sun, so pi L is pi L / E.

Variant: $GLORY_MITSUBA_VARIANT, else llvm_ad_mono when Dr.Jit finds a libLLVM it supports
($DRJIT_LIBLLVM_PATH, else Debian's libllvm19 where installed; LLVM 19 works, Debian's 14 does
not), else scalar_rgb (at this size as fast: 5.4 CPU s against 4.8 for 48 × 36 × 512 paths).

OUTPUT: {"variant", "bands": {id: [per seed: pi L / E per pixel, row-major from the top left]}}.
"""

import json
import math
import os
import runpy
import sys

import numpy as np

# Dr.Jit's LLVM backend needs a libLLVM it supports: Debian's libllvm19 where no path is given.
_LLVM19 = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"
if not os.environ.get("DRJIT_LIBLLVM_PATH") and os.path.exists(_LLVM19):
    os.environ["DRJIT_LIBLLVM_PATH"] = _LLVM19

import mitsuba as mi  # noqa: E402


def pick_variant():
    want = os.environ.get("GLORY_MITSUBA_VARIANT")
    if want:
        mi.set_variant(want)
        return want
    try:
        mi.set_variant("llvm_ad_mono")
        # Dr.Jit loads libLLVM on first use: fail here, not mid-render.
        mi.Float(1.0) + 1.0
        return "llvm_ad_mono"
    except Exception as e:  # no usable libLLVM
        print(f"mitsuba_scene: no LLVM variant ({e}); scalar_rgb", file=sys.stderr)
        mi.set_variant("scalar_rgb")
        return "scalar_rgb"


def direction(elev, azim):
    e, a = math.radians(elev), math.radians(azim)
    return np.array([math.cos(e) * math.sin(a), math.cos(e) * math.cos(a), math.sin(e)])


def frame(sun):
    """e1 horizontal and perpendicular to the sun, e2 = sun x e1, upward (glory's shadow.rs)."""
    h = math.hypot(sun[0], sun[1])
    e1 = np.array([sun[1] / h, -sun[0] / h, 0.0])
    e2 = np.cross(sun, e1)
    if e2[2] < 0:
        e2 = -e2
    return e1, e2, h


def sun_emitters(req, sun):
    diameter = math.radians(float(req.get("sun_diameter_deg", 0.0)))
    k = int(req.get("sun_points", 1)) if diameter > 0 else 1
    e1, e2, _ = frame(sun)
    out = {}
    golden = math.pi * (3.0 - math.sqrt(5.0))
    for i in range(k):
        r = diameter / 2 * math.sqrt((i + 0.5) / k) if k > 1 else 0.0
        p = i * golden
        d = sun + r * (math.cos(p) * e1 + math.sin(p) * e2)
        d /= np.linalg.norm(d)
        out[f"sun{i}"] = {"type": "directional", "direction": (-d).tolist(), "irradiance": 1.0 / k}
    return out


def scene(req, medium, seed):
    sun = direction(req["sun_elevation_deg"], req["sun_azimuth_deg"])
    view = -sun
    top, depth = req["top_below_eye_m"], req["depth_m"]
    half = 6000.0
    centre = view * (top / max(-view[2], 1e-3))
    d = {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": -1, "rr_depth": 20},
        "sensor": {
            "type": "perspective",
            "fov": float(req["fov_deg"]),
            "fov_axis": "x",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=view.tolist(), up=[0, 0, 1]),
            "sampler": {"type": "independent", "sample_count": int(req["spp"]), "seed": seed},
            "film": {
                "type": "hdrfilm",
                "width": int(req["width"]),
                "height": int(req["height"]),
                "rfilter": {"type": "box"},
                "pixel_format": "luminance",
            },
        },
        "slab": {
            "type": "cube",
            "to_world": mi.ScalarTransform4f()
            .translate([centre[0], centre[1], -top - depth / 2])
            .scale([half, half, depth / 2]),
            "bsdf": {"type": "null"},
            "interior": medium,
        },
    }
    d.update(sun_emitters(req, sun))
    s = req.get("silhouette")
    if s:
        e1, e2, h = frame(sun)
        c = np.array([0.0, 0.0, -s["centre_below_eye_m"]]) + 1.0 * sun
        m = np.eye(4)
        m[:3, 0] = e1 * s["width_m"] / 2
        m[:3, 1] = e2 * s["height_m"] / 2 * h  # foreshortened by cos(elevation) in that plane
        m[:3, 2] = sun
        m[:3, 3] = c
        d["body"] = {
            "type": "disk",
            "to_world": mi.ScalarTransform4f(m.tolist()),
            "bsdf": {"type": "diffuse", "reflectance": 0.0},
        }
    return mi.load_dict(d)


def main():
    with open(sys.argv[1]) as f:
        req = json.load(f)
    variant = pick_variant()
    media = runpy.run_path(req["media"])["MEDIA"]
    out = {"variant": variant, "bands": {}}
    for band in req.get("bands") or list(media):
        images = []
        for seed in range(int(req["seeds"])):
            img = np.array(mi.render(scene(req, media[band], seed)))
            images.append((img.reshape(img.shape[0], img.shape[1], -1)[:, :, 0] * np.pi).ravel().tolist())
        out["bands"][band] = images
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
