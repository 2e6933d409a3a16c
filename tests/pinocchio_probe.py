"""Ask Pinocchio about a robot description, in a process of its own (its Python bindings'
MJCF loop constraints do not own their memory: read in a long test process they may hold
garbage, or crash it). Reads a JSON request on standard input, prints a JSON answer.

Request: ``{"file": PATH, "format": "mjcf" | "urdf", "configs": [{joint: value}],
"frames": [names]}``; joint values by Pinocchio joint name (angles, lengths as written).
Answer: ``{"nq", "joints", "points", "frames_constraints", "residuals": [per config: max
point-constraint gap where both sides move, or null], "placements": [per config: {frame:
4x4 in the root frame}]}``.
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


def main() -> None:
    import pinocchio as pin

    request = json.load(sys.stdin)
    if request["format"] == "mjcf":
        model, points, frames = pin.buildModelAndConstraintsFromMJCF(request["file"])
        anchors = [(c.joint1_id, c.joint2_id, np.array(c.joint1_placement.homogeneous),
                    np.array(c.joint2_placement.homogeneous)) for c in points]
        n_frames = len(frames)
    else:
        model = pin.buildModelFromUrdf(request["file"])
        anchors, n_frames = [], 0
    data = model.createData()
    residuals, placements = [], []
    for values in request.get("configs", []):
        q = _q(model, values)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        gaps = [float(np.abs((data.oMi[a].homogeneous @ pa)[:3, 3]
                             - (data.oMi[b].homogeneous @ pb)[:3, 3]).max())
                for a, b, pa, pb in anchors if a and b]
        residuals.append(max(gaps) if gaps else None)
        placements.append({f: data.oMf[model.getFrameId(f, pin.FrameType.BODY)].homogeneous.tolist()
                           for f in request.get("frames", [])})
    json.dump({"nq": model.nq, "joints": [model.names[i] for i in range(1, model.njoints)],
               "points": len(anchors), "frames_constraints": n_frames,
               "residuals": residuals, "placements": placements}, sys.stdout)


if __name__ == "__main__":
    main()
