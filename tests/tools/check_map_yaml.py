#!/usr/bin/env python3
"""Reads an occupancy map written by `evbsort map` with readers that are not ours: PyYAML for the
map_server YAML and Pillow for the PGM, and decodes the cells with map_server's trinary rule.

    check_map_yaml.py MAP.yaml [--summary "…occupied N, free N, unknown N"]
                      [--scenario SCENARIO.json] [--slice-height M]

Checks: the YAML's keys and types as map_server reads them (image, resolution, origin [x, y, yaw],
negate, occupied_thresh, free_thresh, optional mode); the image found relative to the YAML's folder;
an 8-bit greyscale PGM with only the values our writer uses (0, 205, 254); all three classes
present; with --summary, the class counts equal the ones `evbsort map` printed (our own reader);
with --scenario, the start pose's cell is free and the centre cell of every static box crossing the
slice height is occupied. Exits 1 listing every problem.
"""
import argparse
import math
import os
import re
import sys

try:
    import PIL
    import yaml
    from PIL import Image
except ImportError as error:
    sys.exit(f"check_map_yaml: {error} (Debian packages python3-yaml and python3-pil; "
             "scripts/setup installs them)")

OCCUPIED, FREE, UNKNOWN = 100, 0, -1
NAMES = {OCCUPIED: "occupied", FREE: "free", UNKNOWN: "unknown"}
WRITER_VALUES = {0, 205, 254}  # sim/occupancy_map_io.cpp: occupied, unknown, free


def is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_yaml(doc, problems):
    """The keys map_server (ROS 1 map_server, nav2_map_server) reads, with the types it expects."""
    if not isinstance(doc, dict):
        problems.append(f"the YAML is a {type(doc).__name__}, not a mapping")
        return None
    meta = {}
    image = doc.get("image")
    if not isinstance(image, str) or not image:
        problems.append(f"image: expected a file name (string), got {image!r}")
    meta["image"] = image
    resolution = doc.get("resolution")
    if not is_number(resolution) or resolution <= 0:
        problems.append(f"resolution: expected a positive number (m/cell), got {resolution!r}")
    meta["resolution"] = resolution
    origin = doc.get("origin")
    if not (isinstance(origin, list) and len(origin) == 3 and all(map(is_number, origin))):
        problems.append(f"origin: expected a list of three numbers [x, y, yaw], got {origin!r}")
    meta["origin"] = origin
    negate = doc.get("negate")
    if isinstance(negate, bool) or negate not in (0, 1):
        problems.append(f"negate: expected the integer 0 or 1, got {negate!r}")
    meta["negate"] = negate
    for key in ("occupied_thresh", "free_thresh"):
        value = doc.get(key)
        if not is_number(value) or not 0.0 <= value <= 1.0:
            problems.append(f"{key}: expected a number in [0, 1], got {value!r}")
        meta[key] = value
    if (is_number(meta["free_thresh"]) and is_number(meta["occupied_thresh"])
            and not meta["free_thresh"] < meta["occupied_thresh"]):
        problems.append("expected free_thresh < occupied_thresh")
    mode = doc.get("mode", "trinary")
    if mode != "trinary":
        problems.append(f"mode: expected trinary (what evbsort writes and reads), got {mode!r}")
    return meta


def classify(pixel, meta):
    """map_server's trinary rule: occ = (255 - p) / 255 after negate; > occupied_thresh is
    occupied, < free_thresh free, anything between unknown."""
    p = 255 - pixel if meta["negate"] else pixel
    occ = (255 - p) / 255.0
    if occ > meta["occupied_thresh"]:
        return OCCUPIED
    if occ < meta["free_thresh"]:
        return FREE
    return UNKNOWN


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("yaml_path")
    parser.add_argument("--summary", help="the line `evbsort map` printed (its own cell counts)")
    parser.add_argument("--scenario", help="the scenario JSON the map was built from")
    parser.add_argument("--slice-height", type=float, default=0.117,
                        help="the height of the map slice (evbsort map --height), m")
    args = parser.parse_args()
    problems = []

    try:
        with open(args.yaml_path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as error:
        sys.exit(f"map yaml: {args.yaml_path}: {error}")
    meta = check_yaml(doc, problems)
    if problems:
        for problem in problems:
            print(f"map yaml: {problem}", file=sys.stderr)
        return 1
    print(f"map yaml: PyYAML {yaml.__version__} reads {args.yaml_path}: image {meta['image']!r}, "
          f"resolution {meta['resolution']}, origin {meta['origin']}, negate {meta['negate']}, "
          f"thresholds {meta['free_thresh']} / {meta['occupied_thresh']}")

    # map_server opens a relative image name from the YAML's folder, not the working directory.
    image_path = meta["image"]
    if not os.path.isabs(image_path):
        image_path = os.path.join(os.path.dirname(os.path.abspath(args.yaml_path)), image_path)
    try:
        image = Image.open(image_path)
        image.load()
    except OSError as error:
        sys.exit(f"map pgm: Pillow cannot read {image_path} (image: {meta['image']!r} relative "
                 f"to the YAML's folder): {error}")
    width, height = image.size
    if image.format != "PPM" or image.mode != "L":  # Pillow names the PGM/PPM family "PPM"
        problems.append(f"expected an 8-bit greyscale PGM, Pillow reads format {image.format} "
                        f"mode {image.mode}")
    if width <= 0 or height <= 0:
        problems.append(f"empty image {width} x {height}")
    pixels = list(image.getdata())
    values = set(pixels)
    if not values <= WRITER_VALUES:
        problems.append(f"pixel values {sorted(values - WRITER_VALUES)} besides the writer's "
                        f"{sorted(WRITER_VALUES)}")
    cells = [classify(p, meta) for p in pixels]
    counts = {c: cells.count(c) for c in NAMES}
    print(f"map pgm: Pillow {PIL.__version__} reads "
          f"{os.path.basename(image_path)}: {width} x {height}, values {sorted(values)}; "
          f"trinary: " + ", ".join(f"{NAMES[c]} {counts[c]}" for c in NAMES))
    for c in NAMES:
        if counts[c] == 0:
            problems.append(f"no {NAMES[c]} cells")

    if args.summary is not None:
        match = re.search(r"occupied (\d+), free (\d+), unknown (\d+)", args.summary)
        if not match:
            problems.append(f"no cell counts in the summary {args.summary!r}")
        else:
            ours = dict(zip((OCCUPIED, FREE, UNKNOWN), map(int, match.groups())))
            if ours != counts:
                problems.append("map_server's reading differs from evbsort's counts: " + ", ".join(
                    f"{NAMES[c]} {counts[c]} vs {ours[c]}" for c in NAMES))
            else:
                print("map pgm: the counts equal the ones evbsort map printed")

    if args.scenario is not None:
        import json
        with open(args.scenario, encoding="utf-8") as f:
            scenario = json.load(f)
        ox, oy, _ = meta["origin"]
        resolution = meta["resolution"]

        def cell(x, y):
            # Row 0 of the image is the map's top edge (largest y), as map_server reads it.
            ix = math.floor((x - ox) / resolution)
            iy = math.floor((y - oy) / resolution)
            if not (0 <= ix < width and 0 <= iy < height):
                return None
            return cells[(height - 1 - iy) * width + ix]

        probes = []
        start = scenario["start_pose"]
        probes.append(("the start pose", start["x"], start["y"], FREE))
        for body in scenario.get("static_bodies", []):
            for box in body.get("boxes", []):
                (cx, cy, cz), (_, _, sz) = box["center_m"], box["size_m"]
                if cz - sz / 2 < args.slice_height < cz + sz / 2:
                    probes.append((f"the centre of {body['name']}", cx, cy, OCCUPIED))
        for what, x, y, expected in probes:
            got = cell(x, y)
            if got != expected:
                problems.append(f"{what} ({x}, {y}) reads {NAMES.get(got, 'off the map')}, "
                                f"expected {NAMES[expected]}")
        print(f"map pgm: {len(probes)} probe cells of {os.path.basename(args.scenario)} checked "
              "(start free, static boxes occupied)")

    for problem in problems:
        print(f"map: {problem}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
