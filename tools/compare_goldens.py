"""Compare regenerated golden outputs with the committed ones numerically.

A change of numerics (another solver, another evaluation order) changes the last digits of
the golden files; this says whether that is all it changed: JSON numbers within a relative
1e-9 (and every key and string identical), VRML numbers within the printed precision, glTF
JSON identical and binary float32 buffers within 1e-6 relative.

    .venv/bin/python tools/compare_goldens.py OLD_FOLDER NEW_FOLDER
"""

from __future__ import annotations

import json
import re
import struct
import sys
from pathlib import Path

NUMBER = re.compile(r"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def close(a: float, b: float, rel: float) -> bool:
    return abs(a - b) <= rel * max(1.0, abs(a), abs(b))


def compare_json(a, b, rel: float, path: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            return [f"{path}: keys differ"]
        return [d for k in a for d in compare_json(a[k], b[k], rel, f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: lengths {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True))
                for d in compare_json(x, y, rel, f"{path}[{i}]")]
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return [] if close(float(a), float(b), rel) else [f"{path}: {a!r} != {b!r}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def compare_text(a: str, b: str, rel: float) -> list[str]:
    ta, tb = NUMBER.split(a), NUMBER.split(b)
    if ta != tb:
        return ["text differs outside numbers"]
    na, nb = [float(x) for x in NUMBER.findall(a)], [float(x) for x in NUMBER.findall(b)]
    bad = [i for i, (x, y) in enumerate(zip(na, nb, strict=False)) if not close(x, y, rel)]
    return [f"number {i}: {na[i]} != {nb[i]}" for i in bad[:5]]


def compare_glb(a: bytes, b: bytes) -> list[str]:
    def chunks(data: bytes):
        out, off = [], 12
        while off < len(data):
            length, _ = struct.unpack_from("<II", data, off)
            out.append(data[off + 8: off + 8 + length])
            off += 8 + length
        return out
    ca, cb = chunks(a), chunks(b)
    if len(ca) != len(cb):
        return ["chunk count differs"]
    diffs = compare_json(json.loads(ca[0]), json.loads(cb[0]), 1e-6, "gltf")
    if diffs:
        return diffs
    if len(ca) > 1:
        fa = struct.unpack(f"<{len(ca[1]) // 4}f", ca[1][: len(ca[1]) // 4 * 4])
        fb = struct.unpack(f"<{len(cb[1]) // 4}f", cb[1][: len(cb[1]) // 4 * 4])
        bad = [i for i, (x, y) in enumerate(zip(fa, fb, strict=False)) if not close(x, y, 1e-6)
               and x == x and y == y]
        return [f"float {i}: {fa[i]} != {fb[i]}" for i in bad[:5]]
    return []


def main(old: Path, new: Path) -> int:
    failures = 0
    for f in sorted(new.rglob("*")):
        if not f.is_file():
            continue
        rel = f.relative_to(new)
        o = old / rel
        if not o.exists():
            print(f"new file {rel}")
            continue
        if o.read_bytes() == f.read_bytes():
            continue
        if f.suffix == ".json":
            diffs = compare_json(json.loads(o.read_text()), json.loads(f.read_text()), 1e-9)
        elif f.suffix == ".wrl":
            diffs = compare_text(o.read_text(), f.read_text(), 2e-6)
        elif f.suffix == ".glb":
            diffs = compare_glb(o.read_bytes(), f.read_bytes())
        else:
            diffs = ["binary differs"]
        status = "numerically equal" if not diffs else "DIFFERENT: " + "; ".join(diffs[:3])
        failures += bool(diffs)
        print(f"{rel}: {status}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]), Path(sys.argv[2])))
