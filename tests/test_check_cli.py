"""`linkc check` and `linkc schema`: file discovery, output formats, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import run_cli

from linkc import check
from linkc.errors import Diagnostic, Location

GOOD = (
    "linkc: 1\nname: Good\n"
    "pairs: [{type: rotational, variables: [q1], lower: Workbench, upper: a}]\n"
)
BAD = "linkc: 1\nname: Bad\npairs:\n  - {type: hinge, lower: Workbench, upper: a}\n"


def invoke(*args: str, env: dict[str, str] | None = None):
    environment = {"GITHUB_ACTIONS": "false", **(env or {})}
    return run_cli(list(args), env=environment)


@pytest.fixture()
def tree(tmp_path: Path) -> Path:
    (tmp_path / "good.yaml").write_text(GOOD)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "bad.yml").write_text(BAD)
    (tmp_path / "sub" / "other.yaml").write_text("key: value\n")  # not a model: skipped
    (tmp_path / "sub" / "notes.txt").write_text("linkc: 1\n")  # wrong suffix: skipped
    data = {"linkc": 1, "name": "J", "pairs": [
        {"type": "rotational", "variables": ["q"], "lower": "Workbench", "upper": "b"}]}
    (tmp_path / "z.json").write_text(json.dumps(data, indent=2))
    return tmp_path


def test_valid_file_exit_0() -> None:
    result = invoke("check", "models/fourbar.yaml")
    assert result.exit_code == 0
    assert result.stdout == "1 file checked, 0 with errors\n"


def test_folder_recursion_text_format(tree: Path) -> None:
    result = invoke("check", str(tree))
    assert result.exit_code == 1
    assert result.stdout == "3 files checked, 1 with errors\n"
    bad = tree / "sub" / "bad.yml"
    assert result.stderr.splitlines() == [
        f"{bad}:4:12: error: 'type' must be one of rotational, translational, "
        "universal, planar, cylindrical, spherical, fixed, revolute or prismatic"
    ]


def test_find_model_files_order_and_filtering(tree: Path) -> None:
    found = check.find_model_files([tree])
    assert [Path(f).relative_to(tree).as_posix() for f in found] == [
        "good.yaml", "z.json", "sub/bad.yml"
    ]


def test_json_format(tree: Path) -> None:
    result = invoke("check", "--format", "json", str(tree))
    assert result.exit_code == 1
    payload = json.loads(result.stdout)
    assert payload["summary"] == {"errors": 1, "files": 3, "invalid": 1, "warnings": 0}
    files = {Path(f["path"]).name: f for f in payload["files"]}
    assert files["good.yaml"] == {"path": str(tree / "good.yaml"), "ok": True, "diagnostics": []}
    assert files["z.json"]["ok"] is True
    (diag,) = files["bad.yml"]["diagnostics"]
    assert diag["file"] == str(tree / "sub" / "bad.yml")
    assert (diag["line"], diag["column"], diag["severity"]) == (4, 12, "error")
    assert diag["message"].startswith("'type' must be one of")


def test_github_format_explicit_and_automatic(tree: Path) -> None:
    bad = tree / "sub" / "bad.yml"
    for result in (invoke("check", "--format", "github", str(bad)),
                   invoke("check", str(bad), env={"GITHUB_ACTIONS": "true"})):
        assert result.exit_code == 1
        lines = result.stdout.splitlines()
        assert lines[0].startswith(f"::error file={bad},line=4,col=12::'type' must be one of")
        assert lines[-1] == "1 file checked, 1 with errors"


def test_github_escaping() -> None:
    result = check.FileResult("a,b.yaml", [Diagnostic("50% bad\nline", Location("a:b,c", 2, 3))])
    assert check.format_github([result]).splitlines()[0] == (
        "::error file=a%3Ab%2Cc,line=2,col=3::50%25 bad\\nline"
    )  # a newline in a message is escaped for every format before GitHub's own escaping


def test_json_input_errors_are_located(tmp_path: Path) -> None:
    path = tmp_path / "m.json"
    path.write_text('{\n  "linkc": 1,\n  "name": "J",\n  "drive": {"q": 1}\n}\n')
    result = invoke("check", str(path))
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        f"{path}:1:1: error: the workbench 'Workbench' is used by no pair and no attachment",
        f"{path}:4:14: error: drive: 'q' is not a joint variable",
    ]


def test_explicit_non_model_file_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "x.yaml"
    path.write_text("key: value\n")
    result = invoke("check", str(path))
    assert result.exit_code == 1
    assert result.stderr == f"{path}:1:1: error: not a linkc model: no top-level 'linkc: 1' key\n"


def test_syntax_error_is_reported(tmp_path: Path) -> None:
    path = tmp_path / "x.yaml"
    path.write_text("linkc: 1\nname: [a\n")
    result = invoke("check", str(path))
    assert result.exit_code == 1 and result.stderr.startswith(f"{path}:")


def test_usage_errors_exit_2(tmp_path: Path) -> None:
    assert invoke("check").exit_code == 2
    missing = invoke("check", str(tmp_path / "nope.yaml"))
    assert missing.exit_code == 2
    assert missing.stderr == f"{tmp_path / 'nope.yaml'}: error: no such file or folder: " \
                             f"'{tmp_path / 'nope.yaml'}'\n"
    wrong = invoke("check", "--format", "xml", "models/fourbar.yaml")
    assert wrong.exit_code == 2
    assert wrong.stderr == "--format: error: unknown format 'xml' (choose text, json or github)\n"


def test_compile_step_hook(tmp_path: Path) -> None:
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    seen = []

    def step(model):
        seen.append(model.name)
        return [Diagnostic("mobility is 1, expected 2", model.location_of("name"))]

    diags = check.check_file(path, step)
    assert seen == ["Good"]
    assert [(d.location.line, d.location.column, d.message) for d in diags] == [
        (2, 7, "mobility is 1, expected 2")
    ]
    assert check.check_file(path) == []


def test_schema_command() -> None:
    result = invoke("schema")
    assert result.exit_code == 0
    assert json.loads(result.stdout)["title"] == "linkc model, format v1"


def test_pre_commit_hook_file() -> None:
    import yaml

    root = Path(__file__).resolve().parent.parent
    (hook,) = yaml.safe_load((root / ".pre-commit-hooks.yaml").read_text())
    assert (hook["id"], hook["entry"], hook["language"]) == ("linkc-check", "linkc check",
                                                             "python")
    assert hook["files"] == r"\.(ya?ml|json)$"
