"""Option values converted without pydantic (:mod:`linkc.cli.coercion`): the same results and
the same messages as typer's own pydantic adapters, input by input; a bad number on the
command line is refused as before; a command imports no pydantic."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import pytest
from conftest import MODELS, ROOT, run_cli

import linkc.cli.app  # noqa: F401 - installs the conversion
from linkc.cli import coercion

typer_coercion = pytest.importorskip("typer._coercion")
from typer._click.exceptions import BadParameter  # noqa: E402
from typer.models import OptionInfo  # noqa: E402

INPUTS = ["12", " 12 ", "1.0", "1.00", "1.", "1.5", "1e3", "1_000", "_1", "1__0", "-3", "+3",
          "0x10", "abc", "", "nan", "inf", "-inf", "Infinity", "１２", "1e400", "0", "-0", "007",
          " -2.50 ", "1,5"]


def _both(annotation, value):
    """(linkc's result, typer's result): a value or ``("error", message)``."""
    descriptor = typer_coercion.resolve_type_descriptor(annotation, OptionInfo())
    ours = typer_coercion.build_runtime_param(descriptor)
    assert type(ours).__name__ == "Plain"
    theirs = typer_coercion.build_runtime_param.original(descriptor)
    out = []
    for param in (ours, theirs):
        try:
            out.append(param._coerce_value(value, param=None, ctx=None))
        except BadParameter as exc:
            out.append(("error", exc.message))
    return out


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("annotation", [int, float, str])
@pytest.mark.parametrize("text", INPUTS)
def test_text_values_convert_as_typer_does(annotation, text) -> None:
    ours, theirs = _both(annotation, text)
    assert _same(ours, theirs), (ours, theirs)


@pytest.mark.parametrize(("annotation", "value"), [
    (int, 7), (float, 2), (float, 2.5), (bool, True), (bool, False), (list[str], ("a", "b")),
    (list[str], ["x"]), (list[str], ()), (bool, "true"), (int, 2.0)])
def test_other_values_convert_as_typer_does(annotation, value) -> None:
    ours, theirs = _both(annotation, value)
    assert _same(ours, theirs), (ours, theirs)


def test_bad_number_on_the_command_line_is_refused_as_before() -> None:
    res = run_cli(["animate", str(MODELS / "fourbar.yaml"), "--frames", "ten", "--json", "-"])
    assert res.exit_code == 2
    assert "Invalid value for '--frames'" in res.stderr
    assert coercion.NOT_INT[:30] in " ".join(res.stderr.split())
    res = run_cli(["animate", str(MODELS / "fourbar.yaml"), "--motion", "crank",
                   "--cycle-time", "1_0.5", "--json", "-"])
    assert res.exit_code == 0, res.stderr


def test_a_command_imports_no_pydantic_for_its_options(tmp_path) -> None:
    """`linkc pose --help` and a pose of a model that is in the compile cache need no
    pydantic (the compile itself validates with it)."""
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path), "LINKC_NO_CACHE": "0",
           "PYTHONPATH": str(ROOT)}
    code = ("import sys, runpy\nsys.argv = ['linkc', 'pose', sys.argv[1], '--set', "
            "'theta1=0.5', '--json']\ntry:\n    runpy.run_module('linkc', run_name='__main__')\n"
            "except SystemExit:\n    pass\nprint('pydantic' in sys.modules, file=sys.stderr)\n")
    model = str(MODELS / "fourbar.yaml")
    runs = [subprocess.run([sys.executable, "-c", code, model], env=env, capture_output=True,
                           text=True, cwd=ROOT, timeout=300) for _ in range(2)]
    assert runs[0].stderr.strip().endswith("True")  # cold: the schema validates the file
    assert runs[1].stderr.strip().endswith("False"), runs[1].stderr
    assert runs[0].stdout == runs[1].stdout and '"theta1": 0.5' in runs[1].stdout
