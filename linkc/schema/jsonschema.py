"""The JSON Schema of format v1, generated from the pydantic models, in draft-07 form
(``definitions`` and ``#/definitions/...`` references; no 2019+ keywords) for editors."""

from __future__ import annotations

import json
from typing import Any

SCHEMA_ID = "https://linkc.dev/schemas/linkc-1.schema.json"
DRAFT_07 = "http://json-schema.org/draft-07/schema#"


def json_schema() -> dict[str, Any]:
    """The draft-07 JSON Schema of format v1 as a dict."""
    from linkc.schema.models import Document

    schema = Document.model_json_schema(ref_template="#/definitions/{model}", mode="validation")
    definitions = schema.pop("$defs", {})
    out: dict[str, Any] = {"$schema": DRAFT_07, "$id": SCHEMA_ID}
    out.update(schema)
    out["definitions"] = definitions
    return out


def json_schema_text() -> str:
    """The schema as text: sorted keys, 2-space indent, trailing newline."""
    return json.dumps(json_schema(), indent=2, sort_keys=True, ensure_ascii=False) + "\n"
