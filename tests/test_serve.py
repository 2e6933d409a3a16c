"""``linkc serve``: the live page server (poses by continuation, parameter sliders, the
model watched), driven over HTTP and in a real browser; only 127.0.0.1 is ever bound.
"""

from __future__ import annotations

import http.client
import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from browser import chromium, open_page, requires_browser
from conftest import MODELS, run_cli

DELTA = MODELS / "delta_robot.yaml"

#: a slider-crank written for these tests (not the bundled one): the slide is tilted and
#: closes the loop; parameters r (crank) and l (rod)
SLIDER = """\
linkc: 1
name: Slide
parameters: {r: 3, l: 9, tilt: 10deg}
pairs:
  - {type: rotational, variables: [t], lower: Workbench, upper: crank}
  - type: rotational
    variables: [u]
    lower: {link: crank, marker: {translate: [r, 0, 0]}}
    upper: rod
  - type: rotational
    variables: [w]
    lower: {link: rod, marker: {translate: [l, 0, 0]}}
    upper: block
  - type: translational
    variables: [x]
    lower: {link: Workbench, marker: {origin: [0, 0, 0], z: [cos(tilt), sin(tilt), 0]}}
    upper: {link: block, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
    loop_variables: [u, w]
drive: {t: 30deg, u: -27deg, w: 7deg}
motions:
  turn: {keyframes: [{t: 0deg}, {t: 360deg}], resolution: 36}
"""


def _session(path: Path | str):
    from linkc.cli.linkage import compile_model
    from linkc.cli.view import page_motion
    from linkc.serve.session import Session

    return Session(str(path), lambda p: compile_model(p, None),
                   lambda lk: page_motion(lk, motion=None, drive=None, keyframe=None,
                                          cycle_time=None))


class Served:
    """A :class:`PageServer` on 127.0.0.1 (any free port) in a thread."""

    def __init__(self, path: Path | str, watch: bool = False) -> None:
        from linkc.serve.server import PageServer

        self.server = PageServer(("127.0.0.1", 0), _session(path))
        if watch:
            self.server.watch()
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    @property
    def url(self) -> str:
        return self.server.url

    def request(self, method: str, path: str, body: bytes | None = None,
                headers: dict[str, str] | None = None) -> tuple[int, bytes]:
        host, port = self.server.server_address[:2]
        conn = http.client.HTTPConnection(host, port, timeout=60)
        try:
            conn.request(method, path, body=body, headers=headers or {})
            response = conn.getresponse()
            return response.status, response.read()
        finally:
            conn.close()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()
        self.thread.join(timeout=10)


@pytest.fixture(scope="module")
def delta() -> Iterator[Served]:
    served = Served(DELTA)
    yield served
    served.close()


@pytest.fixture(scope="module")
def browser():
    if (why := __import__("browser").missing()) is not None:
        pytest.skip(why)
    with chromium() as b:
        yield b


def _pose_links(model: Path, *args: str) -> dict[str, np.ndarray]:
    res = run_cli(["pose", str(model), "--json", *args])
    assert res.exit_code == 0, res.stderr
    return {k: np.array(v) for k, v in json.loads(res.stdout)["links"].items()}


def _difference(page_pose: dict, expected: dict[str, np.ndarray]) -> float:
    got = {k: np.array(v) for k, v in page_pose["links"].items()}
    assert set(got) == set(expected)
    return max(float(np.abs(got[k] - expected[k]).max()) for k in expected)


def _wait_version(page, version: int, timeout: float = 30.0) -> None:
    """Wait until the page reloaded itself into model ``version`` and is ready (the page's
    CSP forbids the string evaluation of Playwright's wait_for_function)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if page.evaluate("window.linkc ? window.linkc.data.version : 0") == version:
                page.evaluate("window.linkc.ready")
                return
        except Exception:  # the page is navigating: its context went away
            pass
        time.sleep(0.1)
    raise AssertionError(f"the page did not reload into version {version}")


# --------------------------------------------------------------------------- HTTP
def test_serves_only_its_page_and_api(delta: Served) -> None:
    status, body = delta.request("GET", "/")
    assert status == 200 and b"window.LINKC_LOOPS" in body and b"connect-src 'self'" in body
    yaml_text = DELTA.read_bytes()[:200]
    for path in ("/../models/delta_robot.yaml", "/models/delta_robot.yaml",
                 "/%2e%2e/%2e%2e/etc/passwd", "/..%2f..%2fetc%2fpasswd", "//etc/passwd",
                 "/api/../../../etc/passwd", "/index.html/../../tests/conftest.py",
                 "/delta_robot.yaml", "/api/version/../../pyproject.toml", "/linkc/__init__.py"):
        status, body = delta.request("GET", path)
        assert status == 404, path
        assert yaml_text not in body and b"root:" not in body
    status, body = delta.request("POST", "/../api/pose", b"{}",
                                 {"Content-Type": "application/json"})
    assert status == 404
    assert delta.request("DELETE", "/")[0] == 405
    status, body = delta.request("GET", "/", headers={"Host": "attacker.example:80"})
    assert status == 403  # a page of another site may not reach the server (DNS rebinding)
    status, body = delta.request("GET", "/api/version")
    assert status == 200 and json.loads(body) == {"version": 1, "error": None}


def test_pose_api_rejects_bad_requests(delta: Served) -> None:
    for body in (b"not json", b"[1, 2]", b'{"values": {"q1": "x"}}', b'{"values": {"nope": 1}}',
                 b'{"parameters": {"legLength": NaN}}'):
        status, answer = delta.request("POST", "/api/pose", body,
                                       {"Content-Type": "application/json"})
        assert status == 400, body
        assert json.loads(answer)["ok"] is False
    host, port = delta.server.server_address[:2]
    conn = http.client.HTTPConnection(host, port, timeout=60)
    conn.putrequest("POST", "/api/pose")
    conn.putheader("Content-Length", str(2 << 20))  # announced, never sent: refused unread
    conn.endheaders()
    assert conn.getresponse().status == 413
    conn.close()


def test_pose_api_is_linkc_pose(delta: Served) -> None:
    body = json.dumps({"values": {"q1": 0.5, "q2": 0.3, "q3": 0.2}}).encode()
    status, answer = delta.request("POST", "/api/pose", body)
    assert status == 200
    answer = json.loads(answer)
    assert answer["ok"] and answer["residual"] < 1e-10
    expected = _pose_links(DELTA, "--set", "q1=0.5", "--set", "q2=0.3", "--set", "q3=0.2")
    import linkc

    got = dict(zip(linkc.compile_file(DELTA).links, answer["links"], strict=True))
    assert max(float(np.abs(np.array(got[k]) - expected[k]).max()) for k in expected) < 1e-9


# --------------------------------------------------------------------------- browser
@requires_browser
def test_delta_page_poses_as_linkc_pose(browser, delta: Served) -> None:
    page, log = open_page(browser, delta.url)
    assert page.evaluate("window.linkc.data.solver") == "server"
    sliders = page.locator("input[type=range][data-parameter]")
    assert sliders.count() == 9
    assert page.evaluate("window.linkc.set({q1: .5, q2: .3, q3: .2})") == {"ok": True}
    expected = _pose_links(DELTA, "--set", "q1=0.5", "--set", "q2=0.3", "--set", "q3=0.2")
    assert _difference(page.evaluate("window.linkc.pose()"), expected) < 1e-9
    good = page.evaluate("window.linkc.pose()")
    slider = page.locator('input[type=range][data-parameter="legLength"]')
    slider.fill("3")  # legs too short for the loops to close: the page says so
    page.evaluate("window.linkc.idle()")  # wait for the queued request
    message = page.locator("#linkc-message")
    assert message.is_visible() and "cannot close" in message.inner_text()
    assert page.evaluate("window.linkc.pose()") == good
    assert page.evaluate("window.linkc.set({q3: .25})") == {"ok": True}
    assert not message.is_visible()
    assert all(r.startswith(delta.url) for r in log.requests)
    assert log.errors == []
    page.close()


@requires_browser
def test_delta_parameters_reassemble(browser, delta: Served) -> None:
    page, log = open_page(browser, delta.url)
    drawn_before = page.evaluate("window.linkc.data.gltf.length")
    assert page.evaluate("window.linkc.setParameters({legLength: 22})") == {"ok": True}
    expected = _pose_links(DELTA, "--param", "legLength=22")
    assert _difference(page.evaluate("window.linkc.pose()"), expected) < 1e-9
    assert page.evaluate("window.linkc.pose().parameters.legLength") == 22
    # the legs are redrawn at their new length and the drivers move on from there
    assert page.evaluate("window.linkc.set({q2: 0.25})") == {"ok": True}
    expected = _pose_links(DELTA, "--param", "legLength=22", "--set", "q2=0.25")
    assert _difference(page.evaluate("window.linkc.pose()"), expected) < 1e-9
    assert drawn_before > 0
    assert log.errors == []
    page.close()


@requires_browser
def test_fresh_model_is_watched_and_reloads(browser, tmp_path: Path) -> None:
    model = tmp_path / "slide.yaml"
    model.write_text(SLIDER)
    served = Served(model, watch=True)
    try:
        page, log = open_page(browser, served.url)
        assert page.evaluate("window.linkc.data.version") == 1
        assert page.evaluate("window.linkc.set({t: 2.0})") == {"ok": True}
        expected = _pose_links(model, "--set", "t=2")
        assert _difference(page.evaluate("window.linkc.pose()"), expected) < 1e-9
        answer = page.evaluate("window.linkc.setParameters({l: 2})")  # the rod is too short
        assert answer["ok"] is False and page.locator("#linkc-message").is_visible()
        assert _difference(page.evaluate("window.linkc.pose()"), expected) < 1e-9
        time.sleep(0.05)
        model.write_text(SLIDER.replace("l: 9", "l: 11"))
        os.utime(model, None)
        _wait_version(page, 2)
        values = page.evaluate("window.linkc.data.parameters")
        assert {p["name"]: p["value"] for p in values}["l"] == 11
        model.write_text("linkc: 1\nname: [broken\n")  # a save that does not compile
        _wait_version(page, 3)
        assert "error" in page.locator("#linkc-message").inner_text()
        assert page.evaluate("window.linkc.set({t: 1.0})") == {"ok": True}  # last good one
        assert log.errors == []
        page.close()
    finally:
        served.close()


# --------------------------------------------------------------------------- command line
def test_serve_refuses_a_remote_host() -> None:
    for host in ("0.0.0.0", "192.0.2.10", "example.org", "::"):
        res = run_cli(["serve", str(DELTA), "--host", host, "--port", "0"])
        assert res.exit_code == 2, host
        assert "--allow-remote" in res.stderr


def test_serve_command_starts_and_answers(tmp_path: Path) -> None:
    model = tmp_path / "slide.yaml"
    model.write_text(SLIDER)
    proc = subprocess.Popen([sys.executable, "-m", "linkc", "serve", str(model), "--port", "0"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    try:
        line = proc.stderr.readline()
        assert "serving" in line and "http://127.0.0.1:" in line, line
        url = line.split(" at ", 1)[1].split()[0]
        port = int(url.rsplit(":", 1)[1].strip("/"))
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        conn.request("GET", "/")
        response = conn.getresponse()
        assert response.status == 200 and b"linkc-data" in response.read()
        conn.close()
    finally:
        proc.terminate()
        proc.wait(timeout=30)
