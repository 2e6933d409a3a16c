"""Start-up and writer overheads of the command line against bare peers (issue 11).

Run with ``.venv/bin/python bench/bench_startup.py`` (``--write`` replaces the section
"## Start-up and writers against peers (issue 11)" of ``bench/RESULTS.md``). Every figure is
the best wall time of several runs of a whole process, measured side by side in one run (the
``pose`` rows interleaved with their peer),
and reported as a ratio to its peer: ``linkc --help`` to ``python -c "import typer"``,
``linkc pose`` to ``python -c "import numpy, yaml"`` (without the compile cache, and with it
warm: a second call in a temporary ``XDG_CACHE_HOME``), a 3,600-frame ``animate --json`` to
a 2-frame one (the writer's cost per frame).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEADING = "## Start-up and writers against peers (issue 11)"
PY = [sys.executable]
LINKC = [sys.executable, "-m", "linkc"]


def best(cmd: list[str], repeat: int = 5, env: dict[str, str] | None = None) -> float:
    out = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, capture_output=True, check=True, cwd=ROOT,
                       env={**os.environ, **(env or {})})
        out = min(out, time.perf_counter() - t)
    return out


def interleaved(cmds: dict[str, tuple[list[str], dict[str, str]]], repeat: int = 7
                ) -> dict[str, float]:
    """Best wall time of each command, the commands run in turn ``repeat`` times (so that
    a change of the machine's load hits them alike)."""
    out = dict.fromkeys(cmds, math.inf)
    for _ in range(repeat):
        for name, (cmd, env) in cmds.items():
            out[name] = min(out[name], best(cmd, 1, env))
    return out


def pose_rows() -> list[tuple[str, float, str, float, float | None]]:
    """``linkc pose --json`` of the four-bar and the Delta robot: without the compile cache
    and warm (a first call fills a fresh cache folder; the best of the next calls), each
    interleaved with its peer."""
    rows = []
    peer_name = "`python -c \"import numpy, yaml\"`"
    with tempfile.TemporaryDirectory() as cache_home:
        warm_env = {"XDG_CACHE_HOME": cache_home, "LINKC_NO_CACHE": "0"}
        for model in ("fourbar", "delta_robot"):
            cmd = LINKC + ["pose", f"models/{model}.yaml", "--json"]
            best(cmd, 1, warm_env)  # fills the cache
            # the same warm call with sympy imported first: what deferring the sympy parts buys
            with_sympy = PY + ["-c", "import sympy, sys, runpy; sys.argv = ['linkc', "
                               f"'pose', 'models/{model}.yaml', '--json']; "
                               "runpy.run_module('linkc', run_name='__main__')"]
            t = interleaved({"peer": (PY + ["-c", "import numpy, yaml"], {}),
                             "cold": (cmd, {"LINKC_NO_CACHE": "1"}), "warm": (cmd, warm_env),
                             "sympy": (with_sympy, warm_env)})
            rows.append((f"`linkc pose {model}` (no cache)", t["cold"], peer_name, t["peer"],
                         3.0))
            rows.append((f"`linkc pose {model}` (cache warm)", t["warm"], peer_name,
                         t["peer"], 3.0))
            rows.append((f"`linkc pose {model}` (cache warm, sympy imported first)",
                         t["sympy"], peer_name, t["peer"], None))
    return rows


def export_rows() -> list[tuple[str, float, str, float, float | None]]:
    """Warm-cache ``animate`` (JSON; VRML + glTF) and ``pose`` exports of the four-bar,
    interleaved with the same peer: none of them imports sympy (the cache entry carries the
    motions, geometry and joint markers evaluated); and commands whose derivation is read
    back from the cache (``compile --closed-form``, ``ik``, ``view``, ``export``)."""
    peer_name = "`python -c \"import numpy, yaml\"`"
    rows = []
    with tempfile.TemporaryDirectory() as cache_home, tempfile.TemporaryDirectory() as out:
        env = {"XDG_CACHE_HOME": cache_home, "LINKC_NO_CACHE": "0"}
        cmds = {
            "`linkc animate fourbar --motion crank --json F`": [
                "animate", "models/fourbar.yaml", "--motion", "crank", "--json",
                f"{out}/m.json"],
            "`linkc animate fourbar --motion crank --vrml F --gltf F`": [
                "animate", "models/fourbar.yaml", "--motion", "crank", "--vrml",
                f"{out}/m.wrl", "--gltf", f"{out}/m.glb"],
            "`linkc pose fourbar --vrml F --gltf F`": [
                "pose", "models/fourbar.yaml", "--vrml", f"{out}/p.wrl", "--gltf",
                f"{out}/p.glb"],
            # derived values read back (README "Compile cache")
            "`linkc compile jansen_leg --closed-form`": [
                "compile", "models/jansen_leg.yaml", "--closed-form", "-o", f"{out}/c.json"],
            "`linkc ik puma560 --target ...`": [
                "ik", "models/puma560.yaml", "--base", "link0", "--end", "link6", "--target",
                "400,175,825,0,90deg,0"],
            "`linkc view fourbar -o F`": ["view", "models/fourbar.yaml", "-o", f"{out}/v.html"],
            "`linkc export jansen_leg -o F.urdf`": [
                "export", "models/jansen_leg.yaml", "-o", f"{out}/leg.urdf"],
            "`linkc check models/` (25 files)": ["check", "models/"],
        }
        for args in cmds.values():
            best(LINKC + args, 1, env)  # fills the cache
        t = interleaved({"peer": (PY + ["-c", "import numpy, yaml"], {}),
                         **{k: (LINKC + a, env) for k, a in cmds.items()}})
        for what in cmds:
            rows.append((f"{what} (cache warm)", t[what], peer_name, t["peer"], None))
    return rows


PROSE = (
    "The compile cache (`$XDG_CACHE_HOME/linkc`, README \"Compile cache\") stores the compiled "
    "linkage; a warm `pose` unpickles it (kernels as generated source and code, the sympy "
    "parts deferred until something symbolic is asked) and imports neither sympy nor "
    "linkc's schema: what is left is Python, numpy, typer and rich. The rows \"sympy imported "
    "first\" are the same warm call with sympy loaded as a cached linkage that kept its "
    "sympy parts would load it: deferring them is most of the gain over the uncached call "
    "after the compile itself. typer 0.29 would import pydantic to convert the options of "
    "any command (a `TypeAdapter` per option; `import typer, typer._adapters` alone is about "
    "0.12 s against 0.07 s for `import typer`); linkc converts its option types itself, as "
    "those adapters do (`linkc/cli/coercion.py`), so a warm command imports no pydantic "
    "either. Derived values are cached too (README \"Compile cache\": `compile`, `ik`, "
    "`view`, `export`, `check`; a warm `ik` reads the derivation's summary with its branches "
    "as generated numpy code, no sympy). `PYTHONDONTWRITEBYTECODE` is set on this machine, "
    "so `make install` byte-compiles `linkc/` (else every start compiles its modules from "
    "source again). Without the cache every `pose` pays the imports (sympy, pydantic, numpy) "
    "and the compile."
)


def best_pair(first: list[str], second: list[str], repeat: int = 15) -> tuple[float, float]:
    """Best wall times of two commands run alternately (the load changes by the second)."""
    a = b = math.inf
    for _ in range(repeat):
        a, b = min(a, best(first, 1)), min(b, best(second, 1))
    return a, b


def help_prose() -> str:
    """``linkc --version`` and ``linkc CMD --help``, each against ``import typer`` run
    alternately with it."""
    typer_cmd = PY + ["-c", "import typer"]
    times = []
    for args in (["--version"], ["schema", "--help"], ["pose", "--help"],
                 ["sweep", "--help"]):
        peer, t = best_pair(typer_cmd, LINKC + args, 9)
        times.append(f"`linkc {' '.join(args)}` {t:.3f} s ({t / peer:.1f}x)")
    return ("`--help` lists the commands from a table without importing any command module "
            "or rich, and every command's `--help` is drawn in typer's rich layout without "
            "rich (`linkc/cli/plain_help.py`; what it cannot draw exactly, such as emoji codes, "
            "is left to typer); a command's module is imported when it runs or shows its "
            "help. Against `import typer` run alternately: " + ", ".join(times) + ".")


def main() -> str:
    load0 = os.getloadavg()[0]
    rows = []
    typer_s, help_s = best_pair(PY + ["-c", "import typer"], LINKC + ["--help"])
    rows.append(("`linkc --help`", help_s, "`python -c \"import typer\"`", typer_s, 1.5))
    help_note = help_prose()
    rows += pose_rows()
    rows += export_rows()
    with tempfile.TemporaryDirectory() as tmp, tempfile.TemporaryDirectory() as cache_home:
        env = {"XDG_CACHE_HOME": cache_home, "LINKC_NO_CACHE": "0"}  # warm: the frames' cost

        def animate(frames: int) -> list[str]:
            return LINKC + ["animate", "models/fourbar.yaml", "--drive", "theta1=0..360deg",
                            "--frames", str(frames), "--json", str(Path(tmp) / f"m{frames}.json")]
        best(animate(2), 1, env)  # fills the cache
        t = interleaved({"two": (animate(2), env), "many": (animate(3600), env)}, 9)
        two, many = t["two"], t["many"]
    lines = [HEADING, "",
             "`bench/bench_startup.py`: best wall time of whole processes, side by side. "
             f"Load average {load0:.1f} at start, {os.getloadavg()[0]:.1f} at end "
             "(2 shared cores).", "",
             "| command | time | peer | peer time | ratio | goal |", "|---|---|---|---|---|---|"]
    for what, t, peer_name, peer_t, goal in rows:
        ratio = t / peer_t
        verdict = "met" if goal is not None and ratio <= goal else "missed"
        target = f"<= {goal:g} ({verdict})" if goal is not None else "(for comparison)"
        lines.append(f"| {what} | {t:.3f} s | {peer_name} | {peer_t:.3f} s | {ratio:.1f} | "
                     f"{target} |")
    lines += ["", help_note]
    extra = many - two
    lines += ["", f"`animate --json` of the four-bar (cache warm, run alternately): 3,600 frames "
              f"{many:.3f} s, 2 frames "
              f"{two:.3f} s: the 3,598 more frames add {extra:.3f} s (goal <= 0.25 s: "
              f"{'met' if extra <= 0.25 else 'missed'}; JSON written by orjson from numpy "
              "arrays).", "",
              PROSE, ""]
    return "\n".join(lines)


if __name__ == "__main__":
    from results import publish

    publish(HEADING, main())
