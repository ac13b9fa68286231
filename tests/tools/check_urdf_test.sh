#!/usr/bin/env bash
# The robot's URDF read by readers that are not ours: Debian's check_urdf (liburdfdom-tools) must
# accept it, and python3's xml.etree lists the links: every link needs a <visual> a URDF viewer
# shows (box or cylinder, the kinds the simulator reads), and every link a <collision>, except the
# frame links allowed below with their reason.
#   tests/tools/check_urdf_test.sh [path/to/robot.urdf]   (default: assets/robot/kmr_iiwa.urdf)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
urdf="${1:-$root/assets/robot/kmr_iiwa.urdf}"

if ! command -v check_urdf >/dev/null; then
  echo "check_urdf_test: check_urdf not found (Debian package liburdfdom-tools; scripts/setup)" >&2
  exit 1
fi
if ! output="$(check_urdf "$urdf" 2>&1)"; then
  echo "$output" >&2
  echo "check_urdf_test: check_urdf rejects $urdf" >&2
  exit 1
fi
echo "check_urdf: parsed, root link $(sed -n 's/^root Link: \([^ ]*\).*/\1/p' <<<"$output")"

python3 - "$urdf" <<'PY'
import sys
import xml.etree.ElementTree as ET

# Frame links that have a <visual> but deliberately no <collision>. A collision on a link makes a
# contact collider in the simulator (sim/detail/world_model_builder.cpp, contact_force.cpp) and FCL
# objects plus self-collision pairs in the arm planner (planning/collision_model.cpp), so it would
# change the mission; each part below is already (all but 1-2 mm) inside a neighbour's collision.
ALLOWED_WITHOUT_COLLISION = {
    "laser_front": "the S300 body lies inside base_link's collision box",
    "laser_rear": "the S300 body lies inside base_link's collision box",
    "iiwa_flange": "the mounting face is iiwa_link_7's end, inside its collision cylinder",
    "suction_cup": "the tool point at the cup's lip: vg10_cup's cylinder is the cup, and the planner "
                   "lets only vg10_cup (the tool's parent) touch the part being grasped",
    "camera_optical_frame": "the lens is 2 mm of camera_link's collision box; a bigger camera "
                            "envelope changes which grasps and views the planner accepts",
}
SHOWN = {"box": ("size",), "cylinder": ("radius", "length")}

path = sys.argv[1]
try:
    robot = ET.parse(path).getroot()
except (ET.ParseError, OSError) as error:
    sys.exit(f"urdf: {path}: {error}")
problems = []


def geometry_problem(link, element):
    geometry = element.find("geometry")
    shapes = list(geometry) if geometry is not None else []
    if len(shapes) != 1:
        return f"link {link}: <{element.tag}> needs exactly one geometry, has {len(shapes)}"
    shape = shapes[0]
    if shape.tag not in SHOWN:
        return f"link {link}: <{element.tag}> geometry <{shape.tag}> (only box and cylinder)"
    for attribute in SHOWN[shape.tag]:
        try:
            values = [float(v) for v in shape.get(attribute, "").split()]
        except ValueError:
            values = []
        if len(values) != (3 if attribute == "size" else 1) or min(values) <= 0:
            return f"link {link}: <{element.tag}> <{shape.tag} {attribute}=...> must be positive"
    return None


links = robot.findall("link")
without_visual, without_collision = [], []
for link in links:
    name = link.get("name")
    visuals, collisions = link.findall("visual"), link.findall("collision")
    for element in visuals + collisions:
        problem = geometry_problem(name, element)
        if problem:
            problems.append(problem)
    if not visuals:
        without_visual.append(name)
    if not collisions:
        without_collision.append(name)

print(f"urdf: {len(links)} links, {len(links) - len(without_visual)} with a visual, "
      f"{len(links) - len(without_collision)} with a collision")
if without_visual:
    problems.append("links without a <visual>: " + ", ".join(without_visual))
if without_collision:
    print("frame links without a <collision>:")
    for name in without_collision:
        reason = ALLOWED_WITHOUT_COLLISION.get(name)
        print(f"  {name}: {reason if reason else 'NOT ALLOWED'}")
        if not reason:
            problems.append(f"link {name} has no <collision> and is not in the allow-list of "
                            f"tests/tools/check_urdf_test.sh (add geometry, or a reason)")
names = {link.get("name") for link in links}
for name in sorted(set(ALLOWED_WITHOUT_COLLISION) - set(without_collision)):
    why = "has a <collision> now" if name in names else "is no longer in the URDF"
    problems.append(f"allow-listed link {name} {why}: update the allow-list "
                    f"(a new collision changes the simulator's contacts and the planner's checks)")
for problem in problems:
    print(f"urdf: {problem}", file=sys.stderr)
sys.exit(1 if problems else 0)
PY
