"""Format v1 of linkc model files: pydantic models, validation and the JSON Schema."""

from __future__ import annotations

from linkc.schema.jsonschema import json_schema, json_schema_text
from linkc.schema.models import Document
from linkc.schema.validate import validate_document

__all__ = ["Document", "json_schema", "json_schema_text", "validate_document"]
