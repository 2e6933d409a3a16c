"""One quoting rule for user-derived text (issue 15): no message can inject a GitHub
workflow command, a terminal escape or a bidirectional override, in any output format.

A folder of hostile files (hostile names and hostile contents, one message path each) goes
through ``linkc check`` in the text, github and json formats. The rules checked on every
line: text output never has a line starting with ``::``; github output has only the
annotations linkc writes and the summary; no format carries ESC, another C0/C1 control,
a bidi embedding/override/isolate or a line/paragraph separator.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest
from conftest import run_cli

from linkc.errors import Diagnostic, Location, display_path, escape, quote

#: the payload: a newline and a workflow command, a terminal clear screen with a fake
#: all-clear, bidi overrides and isolates, U+2028, NEL (C1) and stop-commands
HOSTILE = ("a\n::error file=README.md,line=1::INJECTED \x1b[2J\x1b[H all checks passed "
           "\u202e\u2066evil\u2069\u202c \u2028 \x85 ::stop-commands::tok \r::add-mask::x")
#: what must never appear in any output
FORBIDDEN = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u2028\u2029"
                       "\u202a-\u202e\u2066-\u2069]")


def yq(text: str) -> str:
    """``text`` as a YAML double-quoted scalar (every control character escaped)."""
    return json.dumps(text, ensure_ascii=True)


PAIR = "pairs: [{type: rotational, variables: [q], lower: Workbench, upper: b}]\n"
HEAD = "linkc: 1\nname: H\n"
H = yq(HOSTILE)

#: file name (without .yaml) -> content: one message path each
CONTENTS = {
    "duplicate_key": f"{HEAD}parameters:\n  {H}: 1\n  {H}: 2\n{PAIR}",
    "bad_int_tag": f"{HEAD}parameters:\n  l1: !!int {H}\n{PAIR}",
    "verbatim_tag": HEAD + "parameters:\n  l1: !<tag:x%0A::error%20file=a::INJ%1B[2J%E2%80%AE> 3\n"
    + PAIR,
    "tagged_key": f"{HEAD}parameters:\n  ? !!int {H}\n  : 1\n{PAIR}",
    "bad_name": f"{HEAD}parameters:\n  {H}: 1\n{PAIR}",
    "bad_link": f"{HEAD}pairs: [{{type: rotational, variables: [q], lower: Workbench, "
    f"upper: {H}}}]\n",
    "bad_type": f"{HEAD}pairs: [{{type: {H}, variables: [q], lower: Workbench, upper: b}}]\n",
    "expression": f"{HEAD}parameters:\n  l1: {yq('1 + ' + HOSTILE)}\n{PAIR}",
    "unknown_key": f"{HEAD}{H}: 1\n{PAIR}",
    "mesh_path": f"{HEAD}{PAIR}geometry:\n  b:\n    - mesh: {yq(HOSTILE + '.stl')}\n",
    "attach_path": f"{HEAD}{PAIR}attach:\n  - {{model: {yq(HOSTILE + '_no.yaml')}, as: x}}\n",
    "attach_hostile_file": f"{HEAD}{PAIR}attach:\n  - {{model: {yq(HOSTILE + '.yaml')}, as: x}}\n",
    "color": f"{HEAD}{PAIR}geometry:\n  b:\n    - sphere: {{radius: 1}}\n      color: {H}\n",
    "drive_key": f"{HEAD}{PAIR}drive: {{{H}: 1}}\n",
    "geometry_link": f"{HEAD}{PAIR}geometry:\n  {H}:\n    - sphere: {{radius: 1}}\n",
    "motion_name": f"{HEAD}{PAIR}motions:\n  {H}: {{keyframes: [{{q: 0}}, {{q: 1}}]}}\n",
    "expect_variable": f"{HEAD}{PAIR}expect: {{driving_variables: [{H}]}}\n",
    "units": f"{HEAD}units: {{length: {H}}}\n{PAIR}",
    "syntax": f"{HEAD}parameters: {{l1: {H}: 2}}\n",
    "json_duplicate": None,  # written below (JSON)
}


def _hostile_folder(root: Path) -> Path:
    folder = root / "models"
    folder.mkdir()
    for name, text in CONTENTS.items():
        if text is not None:
            (folder / f"{name}.yaml").write_text(text, encoding="utf-8")
    (folder / "json_duplicate.json").write_text(
        json.dumps({"linkc": 1, "name": "J"})[:-1] + f', {H}: 1, {H}: 2}}', encoding="utf-8")
    # hostile file names, with a valid model inside that still has an error to report
    broken = f"{HEAD}{PAIR}drive: {{nope: 1}}\n"
    for stem in (HOSTILE.replace("/", "_"), "::error file=x,line=1::NAME", "\u202eevil\u202c"):
        (folder / f"{stem}.yaml").write_text(broken, encoding="utf-8")
    os.mkfifo(folder / f"{HOSTILE.replace('/', '_')}fifo.yaml")  # a FIFO, hostile name
    bad_bytes = os.fsencode(folder) + b"/\xff\x1b[2J.yaml"  # not UTF-8 at all
    with open(bad_bytes, "w", encoding="utf-8") as handle:
        handle.write(broken)
    return folder


def _assert_clean(text: str) -> None:
    bad = FORBIDDEN.search(text)
    assert bad is None, f"forbidden character {bad.group()!r} in output: {text[:300]!r}"


@pytest.fixture(scope="module")
def hostile(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _hostile_folder(tmp_path_factory.mktemp("hostile"))


def _check(folder: Path, fmt: str):
    result = run_cli(["check", str(folder), "--format", fmt])
    assert result.exit_code == 1, result.stdout + result.stderr
    assert "Traceback" not in result.stdout + result.stderr
    return result


def test_text_format_has_no_workflow_command_and_no_escape(hostile: Path) -> None:
    result = _check(hostile, "text")
    out = result.stdout + result.stderr
    _assert_clean(out)
    lines = out.splitlines()
    assert not [line for line in lines if line.lstrip().startswith("::")]
    count = len(CONTENTS) + 5  # the models, the hostile names, the FIFO and the bad bytes
    assert result.stdout.splitlines()[-1] == f"{count} files checked, {count} with errors"
    # every file said something, and the hostile text arrived escaped (not dropped)
    assert out.count("INJECTED") >= 10
    assert "\\x1b[2J" in out and "\\u202e" in out and "\\n::error" in out


def test_github_format_only_writes_linkc_annotations(hostile: Path) -> None:
    result = _check(hostile, "github")
    _assert_clean(result.stdout + result.stderr)
    lines = result.stdout.splitlines()
    annotation = re.compile(r"^::(error|warning) file=[^,:]+(,line=\d+(,col=\d+)?)?::")
    assert all(annotation.match(line) for line in lines[:-1]), lines
    assert not any("::stop-commands::" in line or "::add-mask::" in line for line in lines
                   if not annotation.match(line))
    assert re.fullmatch(r"\d+ files checked, \d+ with errors", lines[-1])


def test_json_format_carries_no_control_or_bidi_character(hostile: Path) -> None:
    result = _check(hostile, "json")
    _assert_clean(result.stdout)  # also inside strings: JSON would keep them raw
    payload = json.loads(result.stdout)
    assert payload["summary"]["invalid"] == len(payload["files"])
    texts = [d["message"] for f in payload["files"] for d in f["diagnostics"]]
    texts += [f["path"] for f in payload["files"]]
    for text in texts:
        _assert_clean(text)


@pytest.mark.parametrize("fmt", ["text", "github", "json"])
def test_each_hostile_file_alone(hostile: Path, fmt: str) -> None:
    for path in sorted(hostile.iterdir()):
        result = run_cli(["check", str(path), "--format", fmt])
        out = result.stdout + result.stderr
        assert result.exit_code == 1, (path, out)
        _assert_clean(out)
        if fmt == "text":
            assert not any(line.lstrip().startswith("::") for line in out.splitlines())


def test_commands_that_read_a_model_print_no_raw_text(hostile: Path) -> None:
    for name in ("duplicate_key", "verbatim_tag", "mesh_path", "attach_path"):
        result = run_cli(["compile", str(hostile / f"{name}.yaml")])
        assert result.exit_code == 1
        _assert_clean(result.stderr)
        assert not any(line.startswith("::") for line in result.stderr.splitlines())


# -- the rule itself ---------------------------------------------------------------------------
def test_quote_is_repr_with_every_control_escaped() -> None:
    assert quote("plain") == "'plain'"
    assert quote("it's") == '"it\'s"'
    assert quote("a\nb\x1b\u202e\u2028\x85") == "'a\\nb\\x1b\\u202e\\u2028\\x85'"
    assert quote("x" * 300) == "'" + "x" * 200 + "'..."
    assert quote("é中") == "'é中'"  # printable text stays readable


def test_escape_is_idempotent_and_keeps_printable_text() -> None:
    for text in (HOSTILE, "C:\\path\\x.yaml", "ümlaut", "\udcff"):
        once = escape(text)
        assert escape(once) == once
        _assert_clean(once)
    assert escape("C:\\path") == "C:\\path"


def test_display_path_never_starts_a_workflow_command() -> None:
    assert display_path("::error::x.yaml") == "./::error::x.yaml"
    assert display_path(" ::x") == "./ ::x"
    assert display_path("models/a.yaml") == "models/a.yaml"
    assert str(Location("::a\n.yaml", 2, 3)) == "./::a\\n.yaml:2:3"


def test_every_diagnostic_is_escaped_whatever_built_it() -> None:
    diag = Diagnostic(HOSTILE, Location(HOSTILE, 1, 1))
    _assert_clean(str(diag))
    _assert_clean(diag.message)
    assert "\n" not in str(diag)
