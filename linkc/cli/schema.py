"""``linkc schema``: the JSON Schema of format v1."""

from __future__ import annotations

import sys

from linkc.cli.app import app
from linkc.cli.run import run


@app.command("schema")
def schema_command() -> None:
    """Print the JSON Schema of format v1 (draft-07)."""

    def action() -> int:
        from linkc.schema import json_schema_text

        sys.stdout.write(json_schema_text())
        return 0

    run(action)
