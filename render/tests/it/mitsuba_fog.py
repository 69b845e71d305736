"""Mitsuba 3 renders glory's `fog` scene at one wavelength: an independent Monte Carlo check of the
whole picture, shadow included.

Reads JSON from the file named by its argument: {"width", "height", "fov_deg", "spp", "seeds",
"sun_elevation_deg", "sun_azimuth_deg", "top_below_eye_m", "depth_m", "beta_per_m", "ssa",
"angles_deg", "p11" (the phase function over the whole sphere, any grid), "silhouette": null or
{"width_m", "height_m", "centre_below_eye_m"}}. The scene, in glory's frame (z up, azimuth from +y
towards +x): a slab of homogeneous medium (volumetric path tracer `volpath`, the phase function as
`tabphase` on a uniform grid of cos θ, so the glory's fine rings are resampled) under a directional
sun of irradiance 1 (a point sun: Mitsuba's directional emitter has no disk), the camera at the eye
on the antisolar point, and the silhouette as a black ellipse perpendicular to the sun 1 m behind the
eye towards the sun (out of the camera's view; its shadow is the same for parallel light). Writes
JSON: "mean" (pi L / E per pixel, row-major from the top left) and "stderr" (its standard error from
the spread of the independent seeds).
"""

import json
import sys

import numpy as np

import mitsuba as mi

mi.set_variant(__import__("os").environ.get("GLORY_MITSUBA_VARIANT", "llvm_ad_rgb"))


def direction(elev, azim):
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.sin(a), np.cos(e) * np.cos(a), np.sin(e)])


def scene(req, seed):
    sun = direction(req["sun_elevation_deg"], req["sun_azimuth_deg"])
    view = -sun
    # tabphase: values on a uniform grid of cos(theta) from -1 (backscatter) to 1, theta the
    # scattering angle.
    n = int(req.get("phase_nodes", 40001))
    mu = np.linspace(-1.0, 1.0, n)
    theta = np.degrees(np.arccos(np.clip(mu, -1, 1)))
    p = np.interp(theta, req["angles_deg"], req["p11"])
    top, depth = req["top_below_eye_m"], req["depth_m"]
    half = 6000.0
    medium = {
        "type": "homogeneous",
        "sigma_t": float(req["beta_per_m"]),
        "albedo": float(req["ssa"]),
        "phase": {"type": "tabphase", "values": ",".join(f"{x:.6g}" for x in p)},
    }
    # The slab: a cube [-1, 1]^3 scaled to 2 half wide and `depth` deep, its top at z = -top,
    # centred under the antisolar region.
    centre = view * (top / max(-view[2], 1e-3))
    slab = {
        "type": "cube",
        "to_world": mi.ScalarTransform4f()
        .translate([centre[0], centre[1], -top - depth / 2])
        .scale([half, half, depth / 2]),
        "bsdf": {"type": "null"},
        "interior": medium,
    }
    d = {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": -1, "rr_depth": 20},
        "sensor": {
            "type": "perspective",
            "fov": float(req["fov_deg"]),
            "fov_axis": "x",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=[0, 0, 0], target=view.tolist(), up=[0, 0, 1]
            ),
            "sampler": {"type": "independent", "sample_count": int(req["spp"]), "seed": seed},
            "film": {
                "type": "hdrfilm",
                "width": int(req["width"]),
                "height": int(req["height"]),
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
        },
        "sun": {"type": "directional", "direction": (-sun).tolist(), "irradiance": 1.0},
        "slab": slab,
    }
    s = req.get("silhouette")
    if s:
        # The ellipse in the plane perpendicular to the sun: e1 horizontal, e2 up in that plane.
        h = np.hypot(sun[0], sun[1])
        e1 = np.array([sun[1] / h, -sun[0] / h, 0.0])
        e2 = np.cross(sun, e1)
        if e2[2] < 0:
            e2 = -e2
        c = np.array([0.0, 0.0, -s["centre_below_eye_m"]]) + 1.0 * sun
        a = s["width_m"] / 2
        b = s["height_m"] / 2 * h  # foreshortened by cos(elevation) in that plane
        m = np.eye(4)
        m[:3, 0] = e1 * a
        m[:3, 1] = e2 * b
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
    images = []
    for seed in range(int(req["seeds"])):
        img = np.array(mi.render(scene(req, seed)))
        images.append(img[:, :, 1] * np.pi)
    images = np.array(images)
    mean = images.mean(axis=0)
    err = images.std(axis=0, ddof=1) / np.sqrt(len(images)) if len(images) > 1 else 0 * mean
    json.dump({"mean": mean.ravel().tolist(), "stderr": err.ravel().tolist()}, sys.stdout)


if __name__ == "__main__":
    main()
