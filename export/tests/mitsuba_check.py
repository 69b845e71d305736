"""glory's Mitsuba 3 export, loaded by Mitsuba (scalar_rgb).

argv: INPUT.json: the XML fragment's and the Python dict module's paths, the table's angles and
P11, and the export's stated interpolation errors. Checks that Mitsuba's tabphase eval, times 4 pi,
is the table's P11 at the table's angles (to the stated error plus float rounding), that the XML
fragment loads with the same sigma_t, and renders a small fog slab lit by the sun.
"""
import json
import math
import runpy
import sys

import numpy as np
import mitsuba as mi

mi.set_variant("scalar_rgb")
inp = json.load(open(sys.argv[1]))
bad = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        bad.append(what)


media = runpy.run_path(inp["dict"])["MEDIA"]
(name, spec), = media.items()
medium = mi.load_dict(spec)
phase = medium.phase_function()
ctx = mi.PhaseFunctionContext()
mei = mi.MediumInteraction3f()
mei.wi = mi.Vector3f(0, 0, 1)  # towards where the light came from; forward is -wi
mei.sh_frame = mi.Frame3f(mei.wi)
worst_in, worst_all = 0.0, 0.0
for a, p in zip(inp["angles_deg"], inp["p11"]):
    t = math.radians(a)
    wo = mi.Vector3f(math.sin(t), 0.0, -math.cos(t))
    v, _pdf = phase.eval_pdf(ctx, mei, wo)
    e = abs(4 * math.pi * float(v[0]) / p - 1)
    worst_all = max(worst_all, e)
    if 1.0 <= a <= 179.0:
        worst_in = max(worst_in, e)
check(worst_in <= inp["error_inside"] + 1e-4, f"eval vs table at its angles in 1-179 deg: {worst_in:.2e} (stated {inp['error_inside']:.2e})")
check(worst_all <= inp["error_all"] + 1e-4, f"eval vs table at all its angles: {worst_all:.2e} (stated {inp['error_all']:.2e})")

scene_media = mi.load_file(inp["xml"])
check(scene_media is not None, "the XML fragment loads")
import xml.etree.ElementTree as ET

m = ET.parse(inp["xml"]).getroot().find("medium")
vals = {f.get("name"): float(f.get("value")) for f in m.findall("float")}
check(abs(vals["sigma_t"] / inp["sigma_t"] - 1) < 1e-6 and abs(vals["albedo"] - inp["albedo"]) < 1e-6,
      f"the fragment carries sigma_t {vals['sigma_t']:.6e} and albedo {vals['albedo']:.6f}")

# A fog slab 200 m x 200 m x 100 m (sigma_t ~ 0.02/m: optical depth ~ 2), the sun behind the camera.
slab = {
    "type": "scene",
    "integrator": {"type": "volpath", "max_depth": 16},
    "sensor": {
        "type": "perspective", "fov": 30,
        "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 400], target=[0, 0, 0], up=[0, 1, 0]),
        "film": {"type": "hdrfilm", "width": 24, "height": 24, "rfilter": {"type": "box"}},
        "sampler": {"type": "independent", "sample_count": 16},
    },
    "sun": {"type": "directional", "direction": [0.2, 0.0, -1.0], "irradiance": 1.0},
    "fog": {
        "type": "cube",
        "to_world": mi.ScalarTransform4f().scale([100, 100, 50]),
        "bsdf": {"type": "null"},
        "interior": dict(spec, sigma_t=spec["sigma_t"] * 60),
    },
}
img = np.array(mi.render(mi.load_dict(slab)))
check(np.all(np.isfinite(img)) and img.mean() > 0, f"fog slab renders: mean {img.mean():.3e}")
sys.exit(1 if bad else 0)
