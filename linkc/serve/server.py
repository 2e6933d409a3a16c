"""The HTTP server of ``linkc serve`` (standard library ``ThreadingHTTPServer``).

It serves exactly three things and nothing else (no file is ever read from a request's
path): ``GET /`` (also ``/index.html``) the viewer page, ``GET /api/version`` the model's
version (the page reloads when it changes: the file is watched by polling its modification
time) and ``POST /api/pose`` a pose by continuation (JSON in and out, see
:meth:`linkc.serve.session.Session.pose`). Requests naming another host than the one
served are refused (DNS rebinding), bodies are limited to :data:`MAX_BODY` bytes.
"""

from __future__ import annotations

import ipaddress
import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from linkc.serve.session import RequestError, Session

#: Largest request body accepted (bytes).
MAX_BODY = 1 << 20
#: Seconds between two looks at the model file's modification time.
WATCH_INTERVAL = 0.4
LOCAL_NAMES = ("localhost", "127.0.0.1", "::1")


def is_local(host: str) -> bool:
    """Whether ``host`` names this machine only (a loopback address or localhost)."""
    if host in LOCAL_NAMES:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


class PageServer(ThreadingHTTPServer):
    """A threading HTTP server of one :class:`Session`; ``allowed_hosts``: the Host header
    values accepted (None: any, with ``--allow-remote``)."""

    daemon_threads = True

    def __init__(self, address: tuple[str, int], session: Session, *, remote: bool = False,
                 log: Any = None) -> None:
        super().__init__(address, PageHandler)
        self.session = session
        self.remote = remote
        self.log = log
        self._stop = threading.Event()
        self._watcher: threading.Thread | None = None

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        shown = f"[{host}]" if ":" in str(host) else host
        return f"http://{shown}:{port}/"

    def host_allowed(self, header: str | None) -> bool:
        """The Host header must name this server (any name under ``--allow-remote``)."""
        if self.remote:
            return True
        if not header:
            return False
        host = header.rsplit(":", 1)[0] if not header.endswith("]") else header
        return is_local(host.strip("[]"))

    def watch(self) -> None:
        """Start polling the model file (a daemon thread); a change makes a new version."""
        def run() -> None:
            while not self._stop.wait(WATCH_INTERVAL):
                if self.session.changed():
                    self.session.reload()
                    if self.log is not None:
                        v = self.session.version
                        self.log(f"reloaded {self.session.path} (version {v.number}"
                                 f"{': ' + v.error.splitlines()[0] if v.error else ''})")

        self._watcher = threading.Thread(target=run, name="linkc-watch", daemon=True)
        self._watcher.start()

    def server_close(self) -> None:
        self._stop.set()
        if self._watcher is not None:
            self._watcher.join(timeout=5)
        super().server_close()


class PageHandler(BaseHTTPRequestHandler):
    """The page, the version and the pose API; everything else is 404."""

    server: PageServer
    server_version = "linkc-serve"
    sys_version = ""

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - the base's name
        return  # quiet: the command prints what matters

    def _send(self, status: int, body: bytes, kind: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, status: int, value: Any) -> None:
        self._send(status, json.dumps(value, allow_nan=False).encode(), "application/json")

    def _refuse(self) -> bool:
        if self.server.host_allowed(self.headers.get("Host")):
            return False
        self._json(403, {"ok": False, "message": "this server answers localhost only"})
        return True

    def do_GET(self) -> None:  # noqa: N802 - the base's name
        if self._refuse():
            return
        path = self.path.split("?", 1)[0]
        version = self.server.session.version
        if path in ("/", "/index.html"):
            self._send(200, version.page.encode("utf-8"), "text/html; charset=utf-8")
        elif path == "/api/version":
            self._json(200, {"version": version.number, "error": version.error})
        else:
            self._json(404, {"ok": False, "message": "not found"})

    do_HEAD = do_GET

    def do_POST(self) -> None:  # noqa: N802 - the base's name
        if self._refuse():
            return
        if self.path.split("?", 1)[0] != "/api/pose":
            self._json(404, {"ok": False, "message": "not found"})
            return
        try:
            length = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            length = -1
        if not 0 < length <= MAX_BODY:
            self._json(413 if length > MAX_BODY else 400,
                       {"ok": False, "message": f"a body of 1 to {MAX_BODY} bytes is needed"})
            return
        try:
            request = json.loads(self.rfile.read(length))
            answer = self.server.session.pose(request)
        except (ValueError, RequestError) as error:  # JSON errors are ValueErrors
            self._json(400, {"ok": False, "message": str(error)})
            return
        self._json(200, answer)

    def _not_allowed(self) -> None:
        self._json(405, {"ok": False, "message": "method not allowed"})

    do_PUT = do_DELETE = do_PATCH = do_OPTIONS = _not_allowed
