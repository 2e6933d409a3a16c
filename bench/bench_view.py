"""Benchmarks of the viewer page and its server (issue 13): how fast a pose is answered.

- ``linkc serve``: one slider step (1 deg of every moved driver) answered over HTTP by
  continuation from the page's last pose, against the baseline of the same pose solved from
  the model's reference pose (what ``linkc pose --set`` does), measured in the same run; a
  parameter change (re-assembly plus the redrawn scene: glTF and the motion's table).
- ``linkc view``: writing the page in-process; one ``window.linkc.set`` in chromium, closed
  form or Newton in JavaScript (skipped without Playwright and chromium).

    .venv/bin/python bench/bench_view.py
"""

from __future__ import annotations

import http.client
import json
import math
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"
STEPS = 40


def _session(path: Path):
    from linkc.cli.linkage import compile_model
    from linkc.cli.view import page_motion
    from linkc.serve.session import Session

    return Session(str(path), lambda p: compile_model(p, None),
                   lambda lk: page_motion(lk, motion=None, drive=None, keyframe=None,
                                          cycle_time=None))


def serve_steps(name: str, drivers: list[str]) -> tuple[float, float, float]:
    """(median ms of one slider step over HTTP, median ms of the same pose solved from the
    reference pose, ms of one parameter change with its scene)."""
    from linkc.numeric.pose import solve_pose
    from linkc.serve.server import PageServer

    server = PageServer(("127.0.0.1", 0), _session(MODELS / f"{name}.yaml"))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    linkage = server.session.version.linkage
    host, port = server.server_address[:2]

    def post(body: dict) -> dict:
        conn = http.client.HTTPConnection(host, port, timeout=60)
        conn.request("POST", "/api/pose", json.dumps(body).encode())
        answer = json.loads(conn.getresponse().read())
        conn.close()
        return answer

    x = [float(v) for v in linkage.reference.x]
    step, base, targets = [], [], []
    for k in range(1, STEPS + 1):
        values = {d: float(linkage.reference.x[linkage.index[d]]) + math.radians(k)
                  for d in drivers}
        t = time.perf_counter()
        answer = post({"values": values, "from": x})
        step.append(time.perf_counter() - t)
        assert answer["ok"], answer
        x = answer["x"]
        targets.append(values)
    for values in targets:
        t = time.perf_counter()
        solve_pose(linkage, values)
        base.append(time.perf_counter() - t)
    name0 = linkage.parameter_names[0]
    value = linkage.parameter_values()[name0] * 1.05
    t = time.perf_counter()
    answer = post({"values": {}, "parameters": {name0: value}, "from": x, "scene": True})
    change = time.perf_counter() - t
    server.shutdown()
    server.server_close()
    return (1e3 * statistics.median(step), 1e3 * statistics.median(base), 1e3 * change)


def page_times(name: str, numeric: bool) -> tuple[float, float | None]:
    """(ms to write the page in-process, ms of one window.linkc.set in chromium or None)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from typer.testing import CliRunner

    from linkc.cli import app

    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "page.html"
        args = ["view", str(MODELS / f"{name}.yaml"), "-o", str(page)]
        t = time.perf_counter()
        result = CliRunner().invoke(app, args + (["--numeric"] if numeric else []))
        write = time.perf_counter() - t
        assert result.exit_code == 0, result.output
        try:
            from browser import chromium, missing, open_page
        except ImportError:
            return 1e3 * write, None
        if missing() is not None:
            return 1e3 * write, None
        with chromium() as browser:
            p, _ = open_page(browser, page.as_uri())
            driver = p.evaluate("window.linkc.data.drivers[0].name")
            ms = p.evaluate("""async (name) => {
                const t = performance.now();
                for (let k = 1; k <= 200; k++) await window.linkc.set({[name]: 0.01 * k});
                return (performance.now() - t) / 200; }""", driver)
        return 1e3 * write, float(ms)


def main() -> None:
    load = os.getloadavg()[0]
    print("## Viewer page and server (issue 13)\n")
    print(f"Machine: 2 shared cores; load average at start {load:.1f}.\n")
    print("| `linkc serve` model | slider step over HTTP (continuation) | same pose from the "
          "reference (`linkc pose`) | ratio | parameter change + scene |")
    print("| --- | --- | --- | --- | --- |")
    for name, drivers in (("fourbar", ["theta1"]), ("v_engine", ["theta1"]),
                          ("delta_robot", ["q1", "q2", "q3"])):
        step, base, change = serve_steps(name, drivers)
        print(f"| {name} | {step:.2f} ms | {base:.2f} ms | {step / base:.2f} | "
              f"{change:.0f} ms |")
    print("\n| `linkc view` model | solver | write the page | one `set()` in chromium |")
    print("| --- | --- | --- | --- |")
    for name, numeric in (("fourbar", False), ("fourbar", True), ("cardan_shaft", True),
                          ("v_engine", False)):
        write, ms = page_times(name, numeric)
        shown = f"{ms:.3f} ms" if ms is not None else "(no browser)"
        print(f"| {name} | {'numeric' if numeric else 'closed form'} | {write:.0f} ms | "
              f"{shown} |")
    print(f"\nLoad average at end {os.getloadavg()[0]:.1f}.")


if __name__ == "__main__":
    main()
