#!/usr/bin/env python3
"""Writes case_a.json, case_b.json and mini.json (the layouts of docs/scenario.md).

The JSON files are the source of truth; this script records how their numbers were chosen and
regenerates them after a layout change: python3 assets/scenarios/generate_scenarios.py
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))

# --- the workstation (docs/scenario.md, "The workstation") -----------------------------------
TRAY_OUTER = (2.2, 1.2)  # lengthened from 1.6 m along x so 23 parts fit with gaps (docs/scenario.md)
WALL_T = 0.02
INNER = (TRAY_OUTER[0] / 2 - WALL_T, TRAY_OUTER[1] / 2 - WALL_T)  # 1.08, 0.58
BASE_HALF = (0.54, 0.315)
SHOULDER_B = (0.363, -0.184)  # the arm's shoulder in base_link (from the URDF)
CLEARANCE = 0.10
SIDE_Y = TRAY_OUTER[1] / 2 + CLEARANCE + BASE_HALF[1]  # 1.015: base centre beside a long side
BIN_SIZE = (0.7, 0.5, 0.5)  # 0.1 m over the reference 0.6 x 0.4 bin: a 0.50 x 0.35 plate fits
BINS_XY = {"bottom_left": (-1.6, -2.2), "bottom_right": (1.6, -2.2),
           "top_left": (-1.6, 2.2), "top_right": (1.6, 2.2)}
# Camera straight down over its side's half of the tray, image x along the table: numerical IK of
# the URDF for the camera optical frame at (0.363, -0.745, 1.39) m in base_link, tilted 1.5 deg
# towards the table's centre line, collision-free
# (the wrist less bent than at 1.45 m, where link 5 meets link 7). From 0.84 m above the tray
# floor the image covers 0.87 x 0.65 m (y -0.08 .. 0.58 on its side): four view points per side,
# 0.5 m apart, see every part whole, including the modules that reach 3 cm past the centre line.
LOOK_AT_TABLE = [0.1568, 0.2235, -0.2098, -1.1263, 0.0484, 1.7701, 1.5337]
VIEW_SHOULDER_X = [-0.75, -0.25, 0.25, 0.75]


def pose(x, y, yaw_deg):
    return {"x": round(x, 4), "y": round(y, 4), "yaw_deg": round(yaw_deg, 3)}


def side_pose(side, shoulder_x):
    """Base pose beside a long side with the shoulder at shoulder_x (-y side faces the table)."""
    if side == "top":
        return pose(shoulder_x - SHOULDER_B[0], SIDE_Y, 0.0)
    return pose(shoulder_x + SHOULDER_B[0], -SIDE_Y, 180.0)


def place_pose(bx, by):
    """Base pose beside a bin, its -y side facing the bin along x, shoulder level with the bin."""
    gap = BIN_SIZE[0] / 2 + CLEARANCE + BASE_HALF[1]
    if bx > 0:  # robot on the bin's -x side, yaw +90 deg: body -y points to world +x
        return pose(bx - gap, by - SHOULDER_B[0], 90.0)
    return pose(bx + gap, by + SHOULDER_B[0], -90.0)


def common(name, description, bins, parts, order, obstacle_policy=None):
    static = [
        {"name": "kr500_left", "color": [0.95, 0.55, 0.05],
         "boxes": [{"center_m": [-(TRAY_OUTER[0] / 2 + 0.25 + 0.5), 0.0, 1.0], "size_m": [1.0, 1.0, 2.0]}]},
        {"name": "kr500_right", "color": [0.95, 0.55, 0.05],
         "boxes": [{"center_m": [TRAY_OUTER[0] / 2 + 0.25 + 0.5, 0.0, 1.0], "size_m": [1.0, 1.0, 2.0]}]},
    ]
    candidates = {}
    for side in ("top", "bottom"):
        for i, sx in enumerate([-1.0 + 0.25 * k for k in range(9)]):
            candidates[f"{side}_{i + 1}"] = {"pose": side_pose(side, sx), "side": side}
    bin_list = []
    colors = {"cover_plate_a": [0.75, 0.75, 0.80], "cover_plate_b": [0.45, 0.62, 0.85],
              "battery_module": [0.25, 0.55, 0.30], "l_bracket": [0.80, 0.35, 0.30]}
    for cls, corner in bins.items():
        bx, by = BINS_XY[corner]
        pid = f"place_{cls}"
        candidates[pid] = {"pose": place_pose(bx, by), "side": "top" if by > 0 else "bottom"}
        bin_list.append({"id": f"bin_{cls}", "class": cls, "pose": pose(bx, by, 0.0),
                         "size_m": list(BIN_SIZE), "wall_thickness_m": 0.02, "floor_thickness_m": 0.02,
                         "place_pose": pid, "color": colors[cls]})
    doc = {
        "name": name,
        "description": description,
        "robot": "robot/kmr_iiwa.json",
        "catalog": "parts/catalog.json",
        "tree": "trees/sort_battery.xml",
        "workspace": {"min_m": [-4.5, -3.5], "max_m": [4.5, 3.5], "wall_height_m": 2.0,
                      "wall_thickness_m": 0.1},
        "tray": {"center_m": [0.0, 0.0], "outer_size_m": list(TRAY_OUTER), "floor_top_z_m": 0.55,
                 "floor_thickness_m": 0.01, "wall_height_m": 0.05, "wall_thickness_m": WALL_T,
                 "table_size_m": list(TRAY_OUTER), "tray_color": [0.30, 0.32, 0.36],
                 "table_color": [0.55, 0.45, 0.35]},
        "static_bodies": static,
        "bins": bin_list,
        "parts": parts,
        "view_points": {f"{side}_view_{i + 1}": {"pose": side_pose(side, sx), "side": side}
                        for side in ("top", "bottom") for i, sx in enumerate(VIEW_SHOULDER_X)},
        "look_at_table_rad": LOOK_AT_TABLE,
        "candidate_base_poses": candidates,
        "collection_order": [{"class": c, "n_attempts": 3} for c in order],
        "start_pose": pose(-3.6, -2.9, 0.0),
    }
    if obstacle_policy:
        doc["obstacle_policy"] = obstacle_policy
    return doc


class Parts:
    def __init__(self):
        self.items = []
        self.count = {}

    def add(self, cls, x, y, yaw_deg):
        n = self.count.get(cls, 0) + 1
        self.count[cls] = n
        self.items.append({"id": f"{cls}_{n}", "class": cls, "pose": pose(x, y, yaw_deg)})


ORDER = ["cover_plate_a", "cover_plate_b", "battery_module", "l_bracket"]


def case_a():
    """Classes clustered on one side (paper's case A), battery modules on both sides."""
    p = Parts()
    # Bottom: 5 plates A across (0.35 m along x, 0.50 m along y), one module at the end.
    for x in (-0.88, -0.505, -0.13, 0.245, 0.62):
        p.add("cover_plate_a", x, -0.30, 90.0)
    p.add("battery_module", 0.9365, -0.30, 90.0)
    # Top, inner row: 7 modules (0.223 m along x), grasp points at y = 0.12.
    for k in range(7):
        p.add("battery_module", -0.759 + 0.253 * k, 0.12, 90.0)
    # Top, outer row: 3 plates B then 7 brackets (long axis along y).
    for x in (-0.875, -0.455, -0.035):
        p.add("cover_plate_b", x, 0.425, 0.0)
    for k in range(7):
        p.add("l_bracket", 0.24 + 0.13 * k, 0.425, 90.0)
    bins = {"cover_plate_a": "bottom_left", "battery_module": "bottom_right",
            "cover_plate_b": "top_left", "l_bracket": "top_right"}
    return common("case_a", "Paper case A: each class clustered on one long side (battery modules on "
                  "both), static scene only.", bins, p.items, ORDER)


def columns(p, side, layout, x0):
    """Lays columns along x from x0 on one side; s = +1 top, -1 bottom."""
    s = 1.0 if side == "top" else -1.0
    x = x0
    for kind, width in layout:
        c = x + width / 2
        if kind == "A":
            p.add("cover_plate_a", c, s * 0.30, 90.0)
        elif kind == "B+M":
            p.add("cover_plate_b", c, s * 0.425, 0.0)
            p.add("battery_module", c, s * 0.155, 0.0)
        elif kind == "MM":
            p.add("battery_module", c, s * 0.4385, 0.0)
            p.add("battery_module", c, s * 0.155, 0.0)
        elif kind == "M+4L":
            p.add("battery_module", c, s * 0.4385, 0.0)
            for yy in (0.27, 0.18):
                for dx in (-0.08, 0.08):
                    p.add("l_bracket", c + dx, s * yy, 0.0)
        elif kind == "3L":
            for yy in (0.50, 0.40, 0.30):
                p.add("l_bracket", c, s * yy, 0.0)
        x += width + GAP_B


GAP_B = 0.017


def case_b():
    """Every class split across both long sides (paper's case B), plus the obstacle policy."""
    p = Parts()
    columns(p, "bottom", [("A", 0.35), ("A", 0.35), ("A", 0.35), ("B+M", 0.35), ("MM", 0.303),
                          ("M+4L", 0.31)], -1.049)
    columns(p, "top", [("B+M", 0.35), ("MM", 0.303), ("A", 0.35), ("3L", 0.15), ("A", 0.35),
                       ("B+M", 0.35)], -1.0)
    bins = {"cover_plate_a": "bottom_left", "battery_module": "bottom_right",
            "cover_plate_b": "top_left", "l_bracket": "top_right"}
    policy = {"enabled": True, "on_drive_to_bin": True, "on_drive_to_other_side": True,
              "ahead_min_m": 1.5, "ahead_max_m": 3.0, "lateral_max_m": 0.1, "lifetime_s": 25.0,
              "probability": 1.0,
              "shapes": [{"kind": "cylinder", "radius_m": 0.25, "height_m": 1.8},
                         {"kind": "box", "size_m": [0.5, 0.4, 1.8]}]}
    return common("case_b", "Paper case B: every class split across both long sides; a primitive "
                  "obstacle appears on the robot's path when it drives to a bin or to the other side.",
                  bins, p.items, ORDER, policy)


def mini():
    p = Parts()
    p.add("cover_plate_a", -0.505, -0.30, 90.0)
    p.add("cover_plate_b", -0.455, 0.425, 0.0)
    p.add("battery_module", 0.0, 0.12, 90.0)
    p.add("l_bracket", 0.37, 0.425, 90.0)
    bins = {"cover_plate_a": "bottom_left", "battery_module": "bottom_right",
            "cover_plate_b": "top_left", "l_bracket": "top_right"}
    return common("mini", "One part per class (case A's layout) for fast end-to-end tests.", bins,
                  p.items, ORDER)


if __name__ == "__main__":
    for name, doc in (("case_a", case_a()), ("case_b", case_b()), ("mini", mini())):
        with open(os.path.join(HERE, name + ".json"), "w") as f:
            json.dump(doc, f, indent=1)
            f.write("\n")
        counts = {}
        for part in doc["parts"]:
            counts[part["class"]] = counts.get(part["class"], 0) + 1
        print(name, counts)
