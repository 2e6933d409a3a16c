"""Ask Pinocchio about a robot description, in a process of its own (its Python bindings'
MJCF loop constraints do not own all their memory: Pinocchio 4.1 leaves the second side's
placement of a site-to-site ``connect`` uninitialised, and the objects may crash a long
test process when destroyed). Reads a JSON request on standard input, prints a JSON answer.

Request: ``{"file": PATH, "format": "mjcf" | "urdf", "configs": [{joint: value}],
"frames": [names]}``; joint values by Pinocchio joint name (angles, lengths as written).
Answer: ``{"nq", "joints", "points", "frames_constraints", "residuals": [per config: max
gap of the file's site-to-site connects, each site placed by Pinocchio's kinematics of its
body (the constraint objects' own placements are not trusted), or null], "placements":
[per config: {frame: 4x4 in the root frame}]}``.
"""

from __future__ import annotations

import json
import sys

import numpy as np


def _q(model, values: dict[str, float]) -> np.ndarray:
    import pinocchio as pin

    q = pin.neutral(model)
    for i in range(1, model.njoints):
        joint = model.joints[i]
        value = values[model.names[i]]
        if joint.nq == 2:  # continuous joint: (cos, sin)
            q[joint.idx_q:joint.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            q[joint.idx_q] = value
    return q


def _site_connects(model, path: str) -> list[tuple[int, int, np.ndarray, np.ndarray]]:
    """(frame of body 1, frame of body 2, site 1 and site 2 positions in their bodies) of
    every ``connect`` between two sites on bodies that move (both bodies are frames of
    ``model``; a site on the world body is left out)."""
    import xml.etree.ElementTree as ET

    import pinocchio as pin

    root = ET.parse(path).getroot()
    sites: dict[str, tuple[str, np.ndarray]] = {}
    for body in root.iter("body"):
        for site in body.findall("site"):
            pos = np.array([float(v) for v in site.get("pos", "0 0 0").split()])
            sites[site.get("name")] = (body.get("name"), pos)
    out = []
    for connect in root.iter("connect"):
        one, two = sites.get(connect.get("site1")), sites.get(connect.get("site2"))
        if one is None or two is None:
            continue
        if not (model.existFrame(one[0], pin.FrameType.BODY)
                and model.existFrame(two[0], pin.FrameType.BODY)):
            continue
        out.append((model.getFrameId(one[0], pin.FrameType.BODY),
                    model.getFrameId(two[0], pin.FrameType.BODY), one[1], two[1]))
    return out


def main() -> None:
    import pinocchio as pin

    request = json.load(sys.stdin)
    if request["format"] == "mjcf":
        model, points, frames = pin.buildModelAndConstraintsFromMJCF(request["file"])
        n_points, n_frames = len(points), len(frames)
        anchors = _site_connects(model, request["file"])
    else:
        model = pin.buildModelFromUrdf(request["file"])
        anchors, n_points, n_frames = [], 0, 0
    data = model.createData()
    residuals, placements = [], []
    for values in request.get("configs", []):
        q = _q(model, values)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        gaps = [float(np.abs(data.oMf[a].homogeneous[:3, :3] @ pa + data.oMf[a].translation
                             - data.oMf[b].homogeneous[:3, :3] @ pb
                             - data.oMf[b].translation).max())
                for a, b, pa, pb in anchors]
        residuals.append(max(gaps) if gaps else None)
        placements.append({f: data.oMf[model.getFrameId(f, pin.FrameType.BODY)].homogeneous.tolist()
                           for f in request.get("frames", [])})
    json.dump({"nq": model.nq, "joints": [model.names[i] for i in range(1, model.njoints)],
               "points": n_points, "frames_constraints": n_frames,
               "residuals": residuals, "placements": placements}, sys.stdout)


if __name__ == "__main__":
    import os

    main()
    # the bindings' constraint objects free memory they do not own when destroyed: leave
    # without running destructors once the answer is out
    sys.stdout.flush()
    os._exit(0)
