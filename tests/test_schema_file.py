"""The checked-in JSON Schema is current and stays within draft-07."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from conftest import run_cli

from linkc.schema import json_schema, json_schema_text

ROOT = Path(__file__).resolve().parent.parent
SCHEMA_FILE = ROOT / "schemas" / "linkc-1.schema.json"
NEWER_KEYWORDS = {"$defs", "prefixItems", "unevaluatedProperties", "unevaluatedItems",
                  "dependentRequired", "dependentSchemas", "$anchor", "$dynamicRef"}


def _walk(node: Any) -> list[dict[str, Any]]:
    out = []
    if isinstance(node, dict):
        out.append(node)
        for value in node.values():
            out.extend(_walk(value))
    elif isinstance(node, list):
        for value in node:
            out.extend(_walk(value))
    return out


def test_checked_in_schema_is_current() -> None:
    assert SCHEMA_FILE.read_text(encoding="utf-8") == json_schema_text(), (
        "schemas/linkc-1.schema.json is out of date: run `make schemas`"
    )


def test_schema_command_prints_the_same_text() -> None:
    result = run_cli(["schema"])
    assert result.exit_code == 0
    out = result.stdout
    assert out == json_schema_text() and out.endswith("}\n")
    assert json.loads(out)["$schema"] == "http://json-schema.org/draft-07/schema#"


def test_draft07_only() -> None:
    schema = json_schema()
    assert schema["$schema"] == "http://json-schema.org/draft-07/schema#"
    assert "definitions" in schema and "Pair" in schema["definitions"]
    for node in _walk(schema):
        assert not NEWER_KEYWORDS & set(node), node
        ref = node.get("$ref")
        if isinstance(ref, str):
            assert ref.startswith("#/definitions/") and ref.split("/")[-1] in schema["definitions"]


def test_every_property_has_a_description() -> None:
    schema = json_schema()
    for owner in [schema, *schema["definitions"].values()]:
        for name, prop in owner.get("properties", {}).items():
            assert prop.get("description"), f"{owner.get('title')}.{name} has no description"


def test_vectors_use_min_and_max_items() -> None:
    box = json_schema()["definitions"]["Box"]["properties"]["size"]
    assert (box["type"], box["minItems"], box["maxItems"]) == ("array", 3, 3)
    top = json_schema()
    assert top["additionalProperties"] is False and top["required"] == ["linkc", "name"]
