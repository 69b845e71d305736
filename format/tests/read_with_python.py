#!/usr/bin/env python3
"""Reads .glorylut files following format/SPEC.md only.

Usage:
  read_with_python.py TABLE.glorylut EXPECTED.json
      decodes one table and checks it against a JSON side file written by the Rust test;
  read_with_python.py --classify DIR
      decodes every file in DIR and prints one line per file, in name order:
      NAME <tab> CLASS <tab> REASON, where CLASS is `ok` or the name SPEC.md gives the check that
      refused the file (§4's bracketed names; `Invalid/NAME` for §8's checks).

Needs the `msgpack` and `zstandard` packages; everything else is the standard library.
Exit status 0 when every check passes (or every file was classified), 1 on a failed check,
2 when a package is missing.
"""

import hashlib
import json
import math
import os
import re
import struct
import sys

try:
    import msgpack
    import zstandard
except ImportError as e:  # pragma: no cover
    print(f"read_with_python.py: missing Python package: {e.name} (pip install msgpack zstandard)", file=sys.stderr)
    sys.exit(2)

MAGIC = b"GLORYLUT"
SUPPORTED_MAJOR = 1
# The reader's limits (§4 step 6): the Rust reader's defaults.
MAX_BODY = 256 << 20
MAX_POINTS = 1 << 24
MAX_WINDOW = 1 << 24
MAX_DEPTH = 64
MAX_MIXTURE_DEPTH = 8
MAX_ENGINE_VERSION = 256
ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
RANGE_SLACK = 1e-6
# §8.1: |value - expected| <= relative * scale + absolute.
ALLOWANCE = {
    "cabs": {"f64": (1e-10, 0.0), "f32": (2.0**-22, 2.0**-148)},
    "cback": {"f64": (1e-9, 0.0), "f32": (2.0**-22, 2.0**-148)},
}


class Refused(Exception):
    """The file is refused by the check SPEC.md calls `name`."""

    def __init__(self, name, reason):
        super().__init__(f"{name}: {reason}")
        self.name = name
        self.reason = reason


def refuse(name, reason):
    raise Refused(name, reason)


# --- §2-4: the container -----------------------------------------------------------------------

def read_header(data):
    """Steps 1-5."""
    if len(data) < 80:
        refuse("TooShort", f"{len(data)} bytes")
    if data[:8] != MAGIC:
        refuse("BadMagic", "not GLORYLUT")
    major, minor = struct.unpack_from("<HH", data, 8)
    if major > SUPPORTED_MAJOR:
        refuse("UnsupportedVersion", f"file is format {major}.{minor}, newer than this reader, which reads major 1")
    if major == 0:
        refuse("BadHeader", "major 0")
    header_len, flags, nw, na, _reserved, body_len, comp_len = struct.unpack_from("<IIIIIQQ", data, 12)
    if header_len < 48:
        refuse("BadHeader", "header_len < 48")
    total = header_len + comp_len + 32
    if total >= 1 << 64:
        refuse("BadHeader", "declared lengths overflow")
    if len(data) < total:
        refuse("Truncated", f"{len(data)} bytes, the header declares {total}")
    if len(data) > total:
        refuse("TrailingBytes", f"{len(data) - total} bytes after the checksum")
    if hashlib.sha256(data[8:-32]).digest() != data[-32:]:
        refuse("ChecksumMismatch", "SHA-256")
    return dict(major=major, minor=minor, header_len=header_len, flags=flags, n_wavelengths=nw,
                n_angles=na, body_len=body_len, compressed_len=comp_len)


def frame_end(comp, header_size, has_checksum):
    """Where the zstd frame that starts `comp` ends: its blocks (RFC 8878 §3.1.1.2), then the
    optional content checksum."""
    pos = header_size
    while True:
        if len(comp) - pos < 3:
            refuse("Decompress", "zstd frame truncated in a block header")
        h = comp[pos] | comp[pos + 1] << 8 | comp[pos + 2] << 16
        last, block_type, size = h & 1, (h >> 1) & 3, h >> 3
        if block_type == 3:
            refuse("Decompress", "reserved zstd block type")
        n = 1 if block_type == 1 else size
        if 3 + n > len(comp) - pos:
            refuse("Decompress", "zstd frame truncated in a block")
        pos += 3 + n
        if last:
            break
    if has_checksum:
        if len(comp) - pos < 4:
            refuse("Decompress", "zstd frame truncated in its checksum")
        pos += 4
    return pos


def decompress(comp, body_len):
    """Step 7: exactly one standard zstd frame with its content size, equal to body_len."""
    if comp[:4] != ZSTD_MAGIC:
        refuse("Decompress", "the body does not start with a zstd frame")
    try:
        params = zstandard.get_frame_parameters(comp)
        header_size = zstandard.frame_header_size(comp)
    except zstandard.ZstdError as e:
        refuse("Decompress", f"bad zstd frame header: {e}")
    end = frame_end(comp, header_size, params.has_checksum)
    if end < len(comp):
        refuse("DataAfterFrame", f"{len(comp) - end} bytes after the frame")
    if params.content_size == zstandard.CONTENTSIZE_UNKNOWN:
        refuse("NoContentSize", "the frame header has no content size")
    if params.content_size != body_len:
        refuse("BodyLength", f"frame content size {params.content_size}, body_len {body_len}")
    if params.window_size > MAX_WINDOW:
        refuse("Decompress", f"window {params.window_size} > 2^24")
    try:
        raw = zstandard.ZstdDecompressor(max_window_size=MAX_WINDOW).decompress(comp, max_output_size=body_len)
    except zstandard.ZstdError as e:
        refuse("Decompress", str(e))
    if len(raw) != body_len:
        refuse("BodyLength", f"{len(raw)} bytes, body_len {body_len}")
    return raw


# --- §6.3: the body's MessagePack schema -------------------------------------------------------

ANY, STR, NUMBER, COUNT, BIN = "any", "a string", "a number", "a count", "a bin"


def one_of(*names):
    return ("one_of", names)


def list_of(shape):
    return ("list", shape)


def fields(spec, open_):
    """A map of named fields: spec is [(name, shape, required)]."""
    return ("fields", spec, open_)


def kinds(spec, by_kind):
    """A map whose `kind` names the fields it has: all of them required, no others."""
    return ("kinds", dict(spec), by_kind)


MODE = fields([("weight", NUMBER, True), ("rg_um", NUMBER, True), ("sigma_g", NUMBER, True)], False)
COMPONENT_FIELDS = [("weight", NUMBER, True)]  # + distribution, below
COMPONENT = fields(COMPONENT_FIELDS, False)
DISTRIBUTION = kinds(
    [("reff_um", NUMBER), ("veff", NUMBER), ("rc_um", NUMBER), ("alpha", NUMBER), ("gamma", NUMBER),
     ("rmin_um", NUMBER), ("rmax_um", NUMBER), ("modes", list_of(MODE)), ("r_um", NUMBER),
     ("components", list_of(COMPONENT))],
    {
        "gamma": ["reff_um", "veff", "rmin_um", "rmax_um"],
        "modified_gamma": ["rc_um", "alpha", "gamma", "rmin_um", "rmax_um"],
        "log_normal": ["modes", "rmin_um", "rmax_um"],
        "mono": ["r_um"],
        "mixture": ["components"],
    },
)
COMPONENT_FIELDS.append(("distribution", DISTRIBUTION, True))
INDEX = kinds([("re", NUMBER), ("im", NUMBER), ("temperature_c", NUMBER)],
              {"constant": ["re", "im"], "water": ["temperature_c"]})
KEY = fields([
    ("distribution", DISTRIBUTION, True),
    ("wavelengths_nm", list_of(NUMBER), True),
    ("index", INDEX, True),
    ("medium_index", NUMBER, True),
    ("angles_deg", list_of(NUMBER), True),
    ("tolerance", NUMBER, True),
    ("precision", one_of("f32", "f64"), True),
    ("engine_version", STR, True),
], False)
MOMENTS = fields([(n, NUMBER, True) for n in ["mean_radius_um", "reff_um", "veff", "mean_area_um2", "volume_um3"]]
                 + [("water_mass_g", NUMBER, False)], True)
BLOBS = ["wavelengths_nm", "angles_deg", "cext_um2", "csca_um2", "cabs_um2", "ssa", "g", "cback_um2_sr", "p11", "dolp"]
BODY = fields(
    [("format", one_of("glory-lut"), True), ("key", KEY, True), ("id", STR, True),
     ("precision", one_of("f32", "f64"), True), ("n_wavelengths", COUNT, True), ("n_angles", COUNT, True)]
    + [(b, BIN, True) for b in BLOBS]
    + [("moments", MOMENTS, True), ("tolerance", NUMBER, True), ("error_estimate", NUMBER, True)],
    True,
)


def bad(path, msg):
    refuse("Msgpack", f"{path}: {msg}")


def check(v, shape, depth, path):
    if isinstance(v, (msgpack.ExtType, msgpack.Timestamp)):
        bad(path, "extension types are not allowed")
    if isinstance(v, (list, dict)) and depth > MAX_DEPTH:
        bad(path, f"arrays and maps nested deeper than {MAX_DEPTH} levels")
    if shape == ANY:
        if isinstance(v, list):
            for x in v:
                check(x, ANY, depth + 1, path)
        elif isinstance(v, dict):
            for x in v.values():
                check(x, ANY, depth + 1, path)
        return
    if shape == STR:
        if type(v) is not str:
            bad(path, "expected a string")
        return
    if shape == NUMBER:
        if type(v) not in (int, float):
            bad(path, "expected a number")
        return
    if shape == COUNT:
        if type(v) is not int or not 0 <= v < 1 << 32:
            bad(path, "expected an integer from 0 to 2^32 - 1")
        return
    if shape == BIN:
        if type(v) is not bytes:
            bad(path, "expected a bin")
        return
    tag = shape[0]
    if tag == "one_of":
        if type(v) is not str or v not in shape[1]:
            bad(path, f"expected one of {shape[1]}")
    elif tag == "list":
        if type(v) is not list:
            bad(path, "expected an array")
        for i, x in enumerate(v):
            check(x, shape[1], depth + 1, f"{path}[{i}]")
    elif tag == "fields":
        if type(v) is not dict:
            bad(path, "expected a map")
        spec = {name: (s, req) for name, s, req in shape[1]}
        for k, x in v.items():
            if k in spec:
                check(x, spec[k][0], depth + 1, f"{path}.{k}")
            elif shape[2]:
                check(x, ANY, depth + 1, path)
            else:
                bad(path, f"unknown field {k!r}")
        for name, (_, req) in spec.items():
            if req and name not in v:
                bad(path, f"missing field {name!r}")
    elif tag == "kinds":
        if type(v) is not dict:
            bad(path, "expected a map")
        spec, by_kind = shape[1], shape[2]
        for k, x in v.items():
            if k == "kind":
                if type(x) is not str or x not in by_kind:
                    bad(f"{path}.kind", f"expected one of {list(by_kind)}")
            elif k in spec:
                check(x, spec[k], depth + 1, f"{path}.{k}")
            else:
                bad(path, f"unknown field {k!r}")
        if "kind" not in v:
            bad(path, "missing field 'kind'")
        allowed = by_kind[v["kind"]]
        for name in spec:
            if name in v and name not in allowed:
                bad(path, f"kind {v['kind']!r} has no field {name!r}")
            if name not in v and name in allowed:
                bad(path, f"missing field {name!r}")


def pairs(entries):
    """Every map: string keys, each once."""
    keys = [k for k, _ in entries]
    for k in keys:
        if type(k) is not str:
            bad("body", f"map key {k!r} is not a string")
    if len(set(keys)) != len(keys):
        bad("body", "a map has a key twice")
    return dict(entries)


def unpack(raw):
    """Step 8's first part: one map, the schema, nothing after it."""
    extra = 0
    try:
        body = msgpack.unpackb(raw, raw=False, object_pairs_hook=pairs)
    except msgpack.ExtraData as e:
        body, extra = e.unpacked, len(e.extra)
    except Refused:
        raise
    except Exception as e:  # malformed MessagePack, invalid UTF-8, non-string keys
        refuse("Msgpack", f"{type(e).__name__}: {e}")
    check(body, BODY, 1, "body")
    if extra:
        refuse("DataAfterMap", f"{extra} bytes after the map")
    if not re.fullmatch("[0-9a-f]{64}", body["id"]):
        bad("body.id", "not 64 lowercase hex digits")
    return body


def floated(v):
    """The value with every integer converted to a float, as a reader converts key numbers."""
    if isinstance(v, bool) or isinstance(v, str):
        return v
    if isinstance(v, int):
        return float(v)
    if isinstance(v, list):
        return [floated(x) for x in v]
    if isinstance(v, dict):
        return {k: floated(x) for k, x in v.items()}
    return v


def floats(blob, precision, n, name):
    code = {"f32": "f", "f64": "d"}[precision]
    size = struct.calcsize(code)
    if len(blob) != n * size:
        refuse("BlobLength", f"{name}: {len(blob)} bytes, expected {n} x {size}")
    return list(struct.unpack(f"<{n}{code}", blob))


# --- §7: the key and the id --------------------------------------------------------------------

def canon_number(x):
    x = float(x)
    if math.isnan(x):
        return '"NaN"'
    if math.isinf(x):
        return '"Infinity"' if x > 0 else '"-Infinity"'
    if x == 0:
        return "0.00000000000e+00"  # either sign (printf would write -0.00000000000e+00 for -0)
    return "%.11e" % x


def canon_string(s):
    out = ['"']
    for c in s:
        if c == '"':
            out.append('\\"')
        elif c == "\\":
            out.append("\\\\")
        elif ord(c) < 0x20:
            out.append("\\u%04x" % ord(c))
        else:
            out.append(c)
    out.append('"')
    return "".join(out)


def canon(v):
    if isinstance(v, str):
        return canon_string(v)
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return canon_number(v)
    if isinstance(v, list):
        return "[" + ",".join(canon(x) for x in v) + "]"
    if isinstance(v, dict):
        items = sorted(v.items(), key=lambda kv: kv[0].encode("utf-8"))
        return "{" + ",".join(canon_string(k) + ":" + canon(x) for k, x in items) + "}"
    raise AssertionError(f"unexpected value {v!r} in a checked key")


def weighted(entries):
    """Normalise weights to sum 1 (summed in the given order), sort by canonical text."""
    total = 0.0
    for e in entries:
        total += e["weight"]
    out = []
    for e in entries:
        e = dict(e)
        if total > 0 and math.isfinite(total):
            e["weight"] = e["weight"] / total
        out.append(e)
    return sorted(out, key=lambda e: canon(e).encode("utf-8"))


def canon_distribution(d):
    d = dict(d)
    if d["kind"] == "log_normal":
        d["modes"] = weighted(d["modes"])
    elif d["kind"] == "mixture":
        d["components"] = weighted(
            [{"weight": c["weight"], "distribution": canon_distribution(c["distribution"])} for c in d["components"]]
        )
    return d


def key_id(key):
    k = dict(key)
    k["schema"] = "glory-key/1"
    k["distribution"] = canon_distribution(k["distribution"])
    text = canon(k)
    return text, hashlib.sha256(text.encode("utf-8")).hexdigest()


def bad_key(msg):
    refuse("Invalid/Key", msg)


def finite_pos(x, what):
    if not (math.isfinite(x) and x > 0):
        bad_key(f"{what} must be finite and > 0, got {x}")


def increasing(v, what):
    if not v:
        bad_key(f"{what} must not be empty")
    for i, x in enumerate(v):
        if not math.isfinite(x):
            bad_key(f"{what} must be finite")
        if i > 0 and x <= v[i - 1]:
            bad_key(f"{what} must be strictly increasing")


def validate_distribution(d, depth):
    def rng(d):
        finite_pos(d["rmin_um"], "rmin_um")
        finite_pos(d["rmax_um"], "rmax_um")
        if d["rmin_um"] >= d["rmax_um"]:
            bad_key("needs rmin_um < rmax_um")

    def weights(ws):
        total = 0.0
        for w in ws:
            if not (math.isfinite(w) and w >= 0):
                bad_key("weights must be finite and >= 0")
            total += w
        if not ws or not (total > 0 and math.isfinite(total)):
            bad_key("needs at least one entry and weights with a finite positive sum")

    kind = d["kind"]
    if kind == "gamma":
        finite_pos(d["reff_um"], "reff_um")
        finite_pos(d["veff"], "veff")
        rng(d)
    elif kind == "modified_gamma":
        for f in ["rc_um", "alpha", "gamma"]:
            finite_pos(d[f], f)
        rng(d)
    elif kind == "log_normal":
        weights([float(m["weight"]) for m in d["modes"]])
        for m in d["modes"]:
            finite_pos(m["rg_um"], "rg_um")
            if not (math.isfinite(m["sigma_g"]) and m["sigma_g"] > 1):
                bad_key("sigma_g must be finite and > 1")
        rng(d)
    elif kind == "mono":
        finite_pos(d["r_um"], "r_um")
    elif kind == "mixture":
        if depth >= MAX_MIXTURE_DEPTH:
            bad_key("mixtures nested too deeply")
        weights([float(c["weight"]) for c in d["components"]])
        for c in d["components"]:
            validate_distribution(c["distribution"], depth + 1)


def validate_key(k):
    """§7.1's rules, in the Rust reader's order."""
    validate_distribution(k["distribution"], 0)
    increasing(k["wavelengths_nm"], "wavelengths_nm")
    finite_pos(k["wavelengths_nm"][0], "wavelengths_nm")
    increasing(k["angles_deg"], "angles_deg")
    if k["angles_deg"][0] < 0 or k["angles_deg"][-1] > 180:
        bad_key("angles_deg must lie within [0, 180]")
    index = k["index"]
    if index["kind"] == "constant":
        finite_pos(index["re"], "index.re")
        if not math.isfinite(index["im"]):
            bad_key("index.im must be finite")
        if index["im"] < 0:
            bad_key("index.im must be >= 0")
    elif not math.isfinite(index["temperature_c"]):
        bad_key("index.temperature_c must be finite")
    finite_pos(k["medium_index"], "medium_index")
    finite_pos(k["tolerance"], "tolerance")
    if not 1 <= len(k["engine_version"].encode("utf-8")) <= MAX_ENGINE_VERSION:
        bad_key("engine_version must be 1 to 256 bytes")


# --- §8: validation ----------------------------------------------------------------------------

def f64_bytes(values):
    return struct.pack(f"<{len(values)}d", *[float(x) for x in values])


def admits(which, precision, value, expected, scale):
    relative, absolute = ALLOWANCE[which][precision]
    return abs(value - expected) <= relative * scale + absolute


def validate(body, t):
    key = floated(body["key"])
    validate_key(key)
    _, digest = key_id(key)
    if digest != body["id"]:
        refuse("Invalid/IdMismatch", f"stored id {body['id']}, key's {digest}")
    for name in ["wavelengths_nm", "angles_deg"]:
        if body[name] != f64_bytes(key[name]):
            refuse("Invalid/GridMismatch", f"{name} is not bit for bit the key's")
    if body["precision"] != key["precision"]:
        refuse("Invalid/PrecisionMismatch", "body and key precision differ")
    if struct.pack("<d", float(body["tolerance"])) != struct.pack("<d", float(key["tolerance"])):
        refuse("Invalid/ToleranceMismatch", "body and key tolerance differ")
    for name in BLOBS[2:]:
        for i, x in enumerate(t[name]):
            if not math.isfinite(x):
                refuse("Invalid/NonFinite", f"{name}[{i}]")
    m = body["moments"]
    scalars = [(f"moments.{n}", m[n]) for n in ["mean_radius_um", "reff_um", "veff", "mean_area_um2", "volume_um3"]]
    scalars += [("moments.water_mass_g", m.get("water_mass_g", 0.0)), ("error_estimate", body["error_estimate"])]
    for name, x in scalars:
        x = float(x)
        if not math.isfinite(x):
            refuse("Invalid/NonFinite", name)
        if x < 0:
            refuse("Invalid/OutOfRange", name)
    s = RANGE_SLACK

    def in_range(name, ok):
        for i, x in enumerate(t[name]):
            if not ok(x):
                refuse("Invalid/OutOfRange", f"{name}[{i}] = {x}")

    in_range("cext_um2", lambda x: x >= 0)
    in_range("csca_um2", lambda x: x >= 0)
    in_range("cback_um2_sr", lambda x: x >= 0)
    for i, (cabs, cext) in enumerate(zip(t["cabs_um2"], t["cext_um2"])):
        if cabs < -s * cext:
            refuse("Invalid/OutOfRange", f"cabs_um2[{i}]")
    in_range("ssa", lambda x: -s <= x <= 1 + s)
    in_range("g", lambda x: abs(x) <= 1 + s)
    in_range("p11", lambda x: x >= 0)
    in_range("dolp", lambda x: abs(x) <= 1 + s)
    for i, (cabs, cext, csca) in enumerate(zip(t["cabs_um2"], t["cext_um2"], t["csca_um2"])):
        expected = cext - csca
        if not admits("cabs", body["precision"], cabs, expected, cext):
            refuse("Invalid/Definition", f"cabs_um2[{i}] = {cabs}, cext - csca = {expected}")


def backscatter_holds(t, precision):
    """§8.1's check that a reader may report (never a reason to refuse)."""
    angles, na = t["angles_deg"], len(t["angles_deg"])
    if not angles or angles[-1] != 180.0:
        return True
    for i, (cback, csca) in enumerate(zip(t["cback_um2_sr"], t["csca_um2"])):
        expected = csca * t["p11"][i * na + na - 1] / (4.0 * math.pi)
        if not admits("cback", precision, cback, expected, expected):
            return False
    return True


def decode(data):
    """The whole procedure of §4; returns (header, body, arrays) or raises Refused."""
    h = read_header(data)
    points = h["n_wavelengths"] * h["n_angles"]
    if points > MAX_POINTS:
        refuse("TooLarge", f"{points} grid points")
    if h["body_len"] > MAX_BODY:
        refuse("TooLarge", f"body_len {h['body_len']}")
    raw = decompress(data[h["header_len"]:len(data) - 32], h["body_len"])
    body = unpack(raw)
    prec = body["precision"]
    if (h["flags"] & 1) != (prec == "f32"):
        refuse("HeaderMismatch", "precision")
    for name in ["n_wavelengths", "n_angles"]:
        if body[name] != h[name]:
            refuse("HeaderMismatch", name)
    nw, na = h["n_wavelengths"], h["n_angles"]
    counts = {"wavelengths_nm": nw, "angles_deg": na, "p11": nw * na, "dolp": nw * na}
    t = {}
    for name in BLOBS:
        t[name] = floats(body[name], "f64" if name in ("wavelengths_nm", "angles_deg") else prec,
                         counts.get(name, nw), name)
    validate(body, t)
    return h, body, t


# --- the two modes -----------------------------------------------------------------------------

def fail(msg):
    print(f"read_with_python.py: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def same(a, b, what):
    if len(a) != len(b):
        fail(f"{what}: {len(a)} values, expected {len(b)}")
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            fail(f"{what}[{i}] = {x!r}, expected {y!r}")


def check_against(table_path, expected_path):
    with open(table_path, "rb") as f:
        data = f.read()
    with open(expected_path) as f:
        want = json.load(f)
    try:
        _, body, t = decode(data)
    except Refused as e:
        fail(f"refused: {e}")
    prec = body["precision"]
    if prec != want["precision"]:
        fail("precision")
    nw, na = body["n_wavelengths"], body["n_angles"]
    for name in BLOBS:
        same(t[name], want[name], name)
    for name in ["p11", "dolp"]:
        # Row-major [wavelength][angle]: row i is values[i*na:(i+1)*na].
        i, j = nw - 1, na // 2
        if t[name][i * na + j] != want[name + "_rows"][i][j]:
            fail(f"{name} is not row-major")
    for name, v in want["moments"].items():
        if body["moments"].get(name) != v:
            fail(f"moments.{name}")
    if body["tolerance"] != want["tolerance"] or body["error_estimate"] != want["error_estimate"]:
        fail("tolerance / error_estimate")
    text, digest = key_id(floated(body["key"]))
    if text != want["canonical_key"]:
        fail(f"canonical key differs:\n  python: {text[:300]}\n  rust:   {want['canonical_key'][:300]}")
    if digest != body["id"] or digest != want["id"]:
        fail(f"id {digest} differs from stored {body['id']} / expected {want['id']}")
    for x, s in want["number_cases"]:
        if canon_number(x) != s:
            fail(f"canonical number of {x!r}: python {canon_number(x)}, rust {s}")
    if backscatter_holds(t, prec) != want["backscatter_holds"]:
        fail(f"backscatter check: python {backscatter_holds(t, prec)}, rust {want['backscatter_holds']}")
    print(f"read_with_python.py: ok: {nw} x {na} {prec} table, id {digest}")


def classify(directory):
    for name in sorted(os.listdir(directory)):
        with open(os.path.join(directory, name), "rb") as f:
            data = f.read()
        try:
            decode(data)
            cls, reason = "ok", ""
        except Refused as e:
            cls, reason = e.name, e.reason
        print(f"{name}\t{cls}\t{reason}".replace("\n", " "))


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--classify":
        classify(sys.argv[2])
    elif len(sys.argv) == 3:
        check_against(sys.argv[1], sys.argv[2])
    else:
        print(__doc__, file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
