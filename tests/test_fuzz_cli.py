"""Seeded fuzzing through the library (``compile_linkage``) and the command line (check,
compile, pose, animate) (issue 15). Every case must end in a model or a LinkcError, the
command line in exit status 0/1/2 with located messages: never a traceback, a raw numpy
warning, a control character or a hang.

``LINKC_FUZZ_CASES`` and ``LINKC_FUZZ_SEED`` set the run (``make fuzz`` runs thousands);
a failure names the seed and the case index, which reproduce it exactly.
"""

from __future__ import annotations

import contextlib
import os
import signal
import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import run_cli
from fuzzing import Case, cases, cli_problems, prepare

from linkc.errors import LinkcError

SEED = int(os.environ.get("LINKC_FUZZ_SEED", "20260315"))
COUNT = int(os.environ.get("LINKC_FUZZ_CASES", "240"))
#: one command-line run in this many cases also compiles, poses and animates
CLI_EVERY = int(os.environ.get("LINKC_FUZZ_CLI_EVERY", "3"))
#: a hang guard for one case (the budgets bound the work; this only turns a hang into a
#: failure that names the case)
HANG_GUARD_SECONDS = 120


@contextlib.contextmanager
def hang_guard(what: str) -> Iterator[None]:
    def expired(signum: int, frame: object) -> None:
        raise TimeoutError(f"hang: {what}")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(HANG_GUARD_SECONDS)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fuzz")
    prepare(path)
    return path


def _library(path: Path) -> object | None:
    """The compiled linkage, or None after a LinkcError; warnings are recorded."""
    from linkc.api import compile_linkage, load

    try:
        return compile_linkage(load(path))
    except LinkcError:
        return None


def _run(case: Case, folder: Path) -> list[str]:
    """Problems of one case (empty when it behaves)."""
    path = folder / f"case{case.index}.yaml"
    path.write_text(case.text, encoding="utf-8", errors="surrogatepass")
    problems: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        linkage = _library(path)
    problems += [f"library warning: {w.message}" for w in caught
                 if issubclass(w.category, RuntimeWarning)]
    runs = [["check", path]]
    if case.index % CLI_EVERY == 0:
        runs += [["compile", path, "-o", folder / "out.json"], ["pose", path, "--json"]]
        doc = getattr(getattr(linkage, "resolved", None), "document", None)
        motions = list(doc.motions) if doc is not None else []
        if motions:
            runs.append(["animate", path, "--motion", motions[0], "--frames", "5",
                         "--gltf", folder / "out.glb", "--json", folder / "frames.json"])
    for args in runs:
        problems += [f"{args[0]}: {p}" for p in cli_problems(run_cli(args))]
    if linkage is not None and run_cli(["check", path]).exit_code == 2:
        problems.append("check: a usage error for a model that compiles")
    return problems


@pytest.mark.parametrize("block", range(4))
def test_fuzz(folder: Path, block: int) -> None:
    failures = []
    for case in cases(SEED + block, COUNT // 4):
        with hang_guard(f"seed {SEED + block} case {case.index} ({case.how})"):
            problems = _run(case, folder)
        if problems:
            failures.append(f"seed {SEED + block} case {case.index} from {case.seed_name} "
                            f"({case.how}): {'; '.join(problems)}")
    assert not failures, "\n".join(failures[:20])


def test_the_cases_are_reproducible() -> None:
    first = [(c.seed_name, c.how, c.text) for c in cases(7, 20)]
    assert first == [(c.seed_name, c.how, c.text) for c in cases(7, 20)]
    assert len({text for _, _, text in first}) > 15


@pytest.mark.parametrize(("model", "variable", "link", "motion"), [
    ("fourbar.yaml", "theta1", "link2", "crank"),
    ("press.yaml", "w", "arm_link", "stroke"),
])
def test_fuzz_options(folder: Path, model: str, variable: str, link: str, motion: str) -> None:
    from fuzzing import FRESH, MODELS, option_runs

    path = folder / model
    path.write_text(FRESH if model == "press.yaml" else (MODELS / model).read_text())
    failures = []
    for k, args in enumerate(option_runs(SEED + len(model), max(COUNT // 8, 10), path,
                                         variable, link, motion)):
        with hang_guard(f"option case {k}: {args}"):
            problems = cli_problems(run_cli(args))
        if problems:
            failures.append(f"seed {SEED + len(model)} option case {k} {args[2:]}: "
                            f"{'; '.join(problems)}")
    assert not failures, "\n".join(failures[:20])
