"""In-process command-line runs leave nothing behind: module state (``--debug``), the
environment (GITHUB_ACTIONS) and the working directory are reset around every test by the
autouse fixture of conftest.py. The tests come in pairs: the first changes something, the
second (run after it, in file order) sees the default again."""

from __future__ import annotations

import os

import pytest
from conftest import MODELS, ROOT, cli_states, run_cli

from linkc.errors import ArgumentError

FOURBAR = MODELS / "fourbar.yaml"


def test_debug_reraises_in_process_and_sets_the_state() -> None:
    with pytest.raises(ArgumentError, match="'theta2' is a loop variable"):
        run_cli(["--debug", "pose", FOURBAR, "--set", "theta2=1"])
    states = cli_states()
    if not states:
        pytest.skip("the command line keeps no module-level debug state")
    assert any(state["debug"] for state in states)


def test_debug_state_is_back_to_default() -> None:
    assert all(state["debug"] is False for state in cli_states())
    result = run_cli(["pose", FOURBAR, "--set", "theta2=1"])
    assert result.exit_code == 2 and "Traceback" not in result.stderr


def test_no_cache_sets_the_state() -> None:
    assert run_cli(["--no-cache", "check", FOURBAR]).exit_code == 0
    assert any(state["no_cache"] for state in cli_states())


def test_no_cache_state_is_back_to_default() -> None:
    import linkc.cli.run  # noqa: F401 - where the state lives (another worker may not have it)

    assert cli_states() and all(state["no_cache"] is False for state in cli_states())


BAD = "linkc: 1\nname: Bad\npairs:\n  - {type: hinge, lower: Workbench, upper: a}\n"


def test_github_actions_set_by_a_test(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "bad.yaml").write_text(BAD)
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    result = run_cli(["check", tmp_path / "bad.yaml"])
    assert result.exit_code == 1 and result.stdout.startswith("::error file=")


def test_environment_is_neutral_again(tmp_path) -> None:
    assert "GITHUB_ACTIONS" not in os.environ
    (tmp_path / "bad.yaml").write_text(BAD)
    result = run_cli(["check", tmp_path / "bad.yaml"])
    assert result.exit_code == 1 and result.stdout == "1 file checked, 1 with errors\n"
    assert result.stderr.startswith(f"{tmp_path / 'bad.yaml'}:4:12: error: ")


def test_working_directory_changed_by_a_test(tmp_path) -> None:
    os.chdir(tmp_path)  # without monkeypatch: the fixture still restores it
    assert run_cli(["check", FOURBAR]).exit_code == 0


def test_working_directory_is_the_repository_again() -> None:
    assert os.getcwd() == str(ROOT)
    assert run_cli(["check", "models/fourbar.yaml"]).exit_code == 0
