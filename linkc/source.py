"""Loading model files (YAML or JSON) into plain Python data with the position of every node.

The YAML text goes through PyYAML's *safe* event parser only; this module builds the Python
data itself from the event stream, so that

- every node's start (1-based line and column) is recorded under its :data:`Path`
  (for a quoted scalar, the column of the first character inside the quotes, so that a column
  inside an expression string maps straight onto the file);
- duplicate mapping keys, non-string keys, merge keys and any tag other than the standard safe
  ones (str, int, float, bool, null, seq, map) are located :class:`SourceError` s;
- nothing is ever constructed from a tag (``!!python/object/apply:...`` never runs);
- limits on file size, nesting depth and the number of nodes (counted while expanding aliases,
  so an alias bomb fails after at most :data:`MAX_NODES` steps) hold.

JSON files are validated with :func:`json.loads` first (its syntax errors are located) and take
their marks from the same YAML event walk (JSON is YAML).
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import yaml

from linkc.errors import Location, SourceError, quote
from linkc.files import NotRegularFile, read_regular

Path = tuple[str | int, ...]
"""A path into the document, e.g. ``("pairs", 3, "lower", "link")``."""

MAX_FILE_BYTES = 4 * 1024 * 1024
MAX_DEPTH = 64
MAX_NODES = 200_000
#: integers with more digits are refused (Python converts at most 4300 digits at all)
MAX_INT_DIGITS = 1000

_TAG = "tag:yaml.org,2002:"
_STR, _INT, _FLOAT, _BOOL, _NULL = (_TAG + t for t in ("str", "int", "float", "bool", "null"))
_SEQ, _MAP = _TAG + "seq", _TAG + "map"
_SCALAR_TAGS = {_STR, _INT, _FLOAT, _BOOL, _NULL}
_QUOTES = ("'", '"')
_BLOCK = ("|", ">")


@dataclass
class SourceDocument:
    """A loaded model file: its plain data and the position of each node.

    ``data`` holds dicts (insertion-ordered), lists, str, int, float, bool and None only.
    """

    path: str
    data: Any
    text: str
    value_marks: dict[Path, tuple[int, int]] = field(default_factory=dict, repr=False)
    key_marks: dict[Path, tuple[int, int]] = field(default_factory=dict, repr=False)

    def locate(self, path: Path) -> Location:
        """Location of the value at ``path``.

        Path elements that do not exist in the data (for instance a pydantic union tag) are
        skipped; then the nearest recorded ancestor is used, and finally line 1 column 1.
        """
        resolved = self._resolve(path)
        for end in range(len(resolved), -1, -1):
            mark = self.value_marks.get(resolved[:end])
            if mark is not None:
                return Location(self.path, *mark)
        return Location(self.path, 1, 1)

    def locate_key(self, path: Path) -> Location:
        """Location of the mapping key of the last element of ``path`` (else :meth:`locate`)."""
        resolved = self._resolve(path)
        if path and resolved and resolved[-1] == path[-1]:
            mark = self.key_marks.get(resolved)
            if mark is not None:
                return Location(self.path, *mark)
        return self.locate(path)

    def _resolve(self, path: Path) -> Path:
        """The longest walk along ``path`` through ``data``, skipping elements that miss."""
        node = self.data
        out: list[str | int] = []
        for element in path:
            if isinstance(node, dict) and isinstance(element, str) and element in node:
                node = node[element]
            elif (
                isinstance(node, list)
                and isinstance(element, int)
                and not isinstance(element, bool)
                and -len(node) <= element < len(node)
            ):
                element = element % len(node)
                node = node[element]
            else:
                continue
            out.append(element)
        return tuple(out)


def load_source(path: str | os.PathLike[str]) -> SourceDocument:
    """Read and parse a ``.yaml``/``.yml``/``.json`` file (JSON is recognised by content too)."""
    name = os.fspath(path)
    raw = read_regular_file(name, MAX_FILE_BYTES + 1, "model file")
    if len(raw) > MAX_FILE_BYTES:
        raise SourceError(_too_big_message(), Location(name, 1, 1))
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        start = exc.start
        line = raw.count(b"\n", 0, start) + 1
        column = start - (raw.rfind(b"\n", 0, start) + 1) + 1
        raise SourceError(
            f"file is not valid UTF-8 (byte 0x{raw[start]:02x})", Location(name, line, column)
        ) from None
    return _load(text, name, as_json=name.lower().endswith(".json"))


def read_regular_file(
    name: str | os.PathLike[str], limit: int, what: str = "file", location: Location | None = None
) -> bytes:
    """At most ``limit`` bytes of the *regular* file ``name`` (:func:`linkc.files.read_regular`:
    never blocks); directories, FIFOs, devices, sockets and unreadable paths are located
    :class:`SourceError` s (``location`` defaults to the file itself)."""
    path = os.fspath(name)
    where = location if location is not None else Location(str(path))
    shown = quote(path)
    try:
        return read_regular(path, limit)
    except NotRegularFile as exc:
        raise SourceError(f"{shown} is {exc.kind}, not a {what}", where) from None
    except FileNotFoundError:
        raise SourceError(f"file not found: {shown}", where) from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the name
        reason = getattr(exc, "strerror", None) or str(exc)
        raise SourceError(f"cannot read {shown}: {reason}", where) from None


def load_text(text: str, name: str = "<input>", *, fragment: str | None = None) -> SourceDocument:
    """Parse YAML or JSON ``text`` (JSON recognised by content); ``name`` is the display path.

    ``fragment`` names what a piece of a model given on its own holds (``"a transform"`` for
    ``--placement``): its top level may then be any value, and an empty text says so."""
    if not isinstance(text, str):
        raise SourceError("model text must be a string", Location(name, 1, 1))
    try:
        size = len(text.encode("utf-8"))
    except UnicodeEncodeError as exc:
        line, column = _line_column(text, exc.start)
        raise SourceError("text is not valid Unicode", Location(name, line, column)) from None
    if size > MAX_FILE_BYTES:
        raise SourceError(_too_big_message(), Location(name, 1, 1))
    if text.startswith("\ufeff"):
        text = text[1:]
    if fragment is not None and not text.strip(" \t\r\n"):
        raise SourceError(f"the value is empty (expected {fragment})", Location(name, 1, 1))
    return _load(text, name, as_json=name.lower().endswith(".json"), fragment=fragment is not None)


def _too_big_message() -> str:
    return f"file is larger than the limit of {MAX_FILE_BYTES // (1024 * 1024)} MiB"


def _line_column(text: str, index: int) -> tuple[int, int]:
    """1-based line and column of character ``index`` of ``text``."""
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def _load(text: str, name: str, *, as_json: bool, fragment: bool = False) -> SourceDocument:
    if as_json and not text.strip(" \t\r\n"):
        raise SourceError("the file is empty (expected a model mapping)", Location(name, 1, 1))
    looks_like_json = text.lstrip(" \t\r\n")[:1] in ("{", "[")
    if as_json or looks_like_json:
        try:
            json_data, duplicate = _json_loads(text, name)
        except SourceError:
            if as_json:
                raise
        else:
            return _load_json(text, name, json_data, duplicate, fragment)
    builder = _Builder(text, name, json_mode=False, fragment=fragment)
    data = builder.build()
    return SourceDocument(name, data, text, builder.value_marks, builder.key_marks)


def _json_loads(text: str, name: str) -> tuple[Any, str | None]:
    """JSON data and the first duplicated key, if any (the YAML walk locates it)."""
    duplicates: list[str] = []

    def keep_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in pairs:
            if key in out:
                duplicates.append(key)
            out[key] = value
        return out

    def no_constant(word: str) -> Any:
        raise SourceError(f"{quote(word)} is not a JSON number", _find(text, name, word))

    def integer(digits: str) -> int:
        if len(digits.lstrip("-")) > MAX_INT_DIGITS:
            raise SourceError(_long_int_message(digits), _find(text, name, digits))
        return int(digits)

    try:
        data = json.loads(text, object_pairs_hook=keep_pairs, parse_constant=no_constant,
                          parse_int=integer)
    except json.JSONDecodeError as exc:
        location = Location(name, exc.lineno, exc.colno)
        raise SourceError(f"JSON syntax error: {exc.msg}", location) from None
    except RecursionError:
        raise SourceError(_depth_message(), Location(name, 1, 1)) from None
    except ValueError as exc:  # pragma: no cover - integers are checked by parse_int
        raise SourceError(f"JSON value not accepted: {exc}", Location(name, 1, 1)) from None
    return data, (duplicates[0] if duplicates else None)


def _find(text: str, name: str, word: str) -> Location:
    """Location of the first occurrence of ``word`` in ``text`` (else line 1, column 1)."""
    index = text.find(word)
    return Location(name, *_line_column(text, index)) if index >= 0 else Location(name, 1, 1)


def _long_int_message(digits: str) -> str:
    count = len(digits.lstrip("+-"))
    return f"integer too long ({count} digits; at most {MAX_INT_DIGITS})"


def _load_json(text: str, name: str, json_data: Any, duplicate: str | None,
               fragment: bool = False) -> SourceDocument:
    """JSON data with marks from the YAML walk; marks only at line 1 if YAML disagrees."""
    builder = _Builder(text, name, json_mode=True, fragment=fragment)
    try:
        yaml_data = builder.build()
    except _Disagreement:
        yaml_data = _Disagreement
    if yaml_data is not _Disagreement and _same(yaml_data, json_data):
        return SourceDocument(name, json_data, text, builder.value_marks, builder.key_marks)
    if duplicate is not None:
        raise SourceError(f"duplicate key {quote(duplicate)}", _find(text, name, duplicate))
    _check_plain(json_data, name, fragment)
    return SourceDocument(name, json_data, text, {(): (1, 1)}, {})


def _same(a: Any, b: Any) -> bool:
    """Structural equality that also tells ``1`` from ``1.0`` and ``True`` from ``1``."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float):
        return repr(a) == repr(b)
    return bool(a == b)


def _check_plain(data: Any, name: str, fragment: bool = False) -> None:
    """Apply the depth, node-count and top-level rules to data that has no YAML marks."""
    where = Location(name, 1, 1)
    if not isinstance(data, dict) and not fragment:
        raise SourceError(_top_level_message(data), where)
    count = 0
    stack: list[tuple[Any, int]] = [(data, 1)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise SourceError(_nodes_message(), where)
        if isinstance(node, dict | list):
            if depth > MAX_DEPTH:
                raise SourceError(_depth_message(), where)
            children = node.values() if isinstance(node, dict) else node
            stack.extend((child, depth + 1) for child in children)
        elif isinstance(node, float) and not math.isfinite(node):
            raise SourceError("numbers must be finite", where)


def _depth_message() -> str:
    return f"document nested too deeply (more than {MAX_DEPTH} levels)"


def _nodes_message() -> str:
    return f"document has too many nodes (more than {MAX_NODES}, counting expanded aliases)"


def _top_level_message(data: Any) -> str:
    return f"the top level of a model file must be a mapping, not {_kind(data)}"


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    return "a mapping"


class _Disagreement(Exception):
    """The YAML reading of a JSON text differs from JSON's own; use JSON data unmarked."""


@dataclass
class _Collection:
    """An open mapping or sequence while walking the event stream."""

    value: dict[str, Any] | list[Any]
    path: Path
    anchor: str | None
    size: int = 1
    key: str | None = None
    key_lines: dict[str, int] = field(default_factory=dict)

    def child_path(self) -> Path:
        if isinstance(self.value, dict):
            assert self.key is not None
            return (*self.path, self.key)
        return (*self.path, len(self.value))


class _Builder:
    """Builds plain data and marks from PyYAML's safe event stream, enforcing all limits."""

    def __init__(self, text: str, name: str, *, json_mode: bool, fragment: bool = False) -> None:
        self.text = text
        self.fragment = fragment
        self.name = name
        self.json_mode = json_mode
        self.value_marks: dict[Path, tuple[int, int]] = {}
        self.key_marks: dict[Path, tuple[int, int]] = {}
        self.anchors: dict[str, tuple[Any, int]] = {}
        self.open_anchors: set[str] = set()
        self.nodes = 0
        self._lines: list[str] | None = None
        self._root_value: Any = None
        self._plain: dict[str, Any] = {}
        self._constructor = yaml.constructor.SafeConstructor()

    # -- errors -----------------------------------------------------------------------------
    def _error(self, message: str, mark: Any) -> SourceError:
        if mark is None:
            return SourceError(message, Location(self.name, 1, 1))
        return SourceError(message, Location(self.name, mark.line + 1, mark.column + 1))

    def _fail(self, message: str, mark: Any, location: Location | None = None) -> Exception:
        """An error, or in JSON mode a disagreement (JSON already validated the syntax)."""
        if self.json_mode:
            return _Disagreement()
        if location is not None:
            return SourceError(message, location)
        return self._error(message, mark)

    # -- the walk ---------------------------------------------------------------------------
    def build(self) -> Any:
        loader_class = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        loader = loader_class(self.text)
        try:
            return self._walk(loader, self._events(loader))
        finally:
            loader.dispose()

    def _events(self, loader: Any) -> Iterator[Any]:
        while True:
            try:
                if not loader.check_event():
                    return
                event = loader.get_event()
            except yaml.reader.ReaderError as exc:
                line, column = _line_column(self.text, exc.position)
                char = exc.character
                code = char if isinstance(char, int) else ord(char[:1] or "\0")
                reason = f"unacceptable character #x{code:04x}: {exc.reason}"
                raise self._fail(reason, None, Location(self.name, line, column)) from None
            except yaml.MarkedYAMLError as exc:
                raise self._fail(_yaml_message(exc), exc.problem_mark or exc.context_mark) from None
            except yaml.YAMLError as exc:
                raise self._fail(f"YAML error: {exc}", None) from None
            yield event

    def _walk(self, loader: Any, events: Iterator[Any]) -> Any:
        stack: list[_Collection] = []
        documents = 0
        for event in events:
            if isinstance(event, yaml.DocumentStartEvent):
                documents += 1
                if documents > 1:
                    raise self._error(
                        "a model file holds one YAML document; found a second one",
                        event.start_mark,
                    )
                continue
            if isinstance(event, yaml.StreamStartEvent | yaml.DocumentEndEvent):
                continue
            if isinstance(event, yaml.StreamEndEvent):
                break
            if isinstance(event, yaml.MappingEndEvent | yaml.SequenceEndEvent):
                done = stack.pop()
                if done.anchor is not None:
                    self.open_anchors.discard(done.anchor)
                    self.anchors[done.anchor] = (done.value, done.size)
                if stack:
                    stack[-1].size += done.size
                continue
            # a node: a key (in a mapping expecting one) or a value
            parent = stack[-1] if stack else None
            if parent is not None and isinstance(parent.value, dict) and parent.key is None:
                self._take_key(parent, event)
                continue
            path = parent.child_path() if parent is not None else ()
            if isinstance(event, yaml.MappingStartEvent | yaml.SequenceStartEvent):
                self._check_collection_tag(event)
                if len(stack) + 1 > MAX_DEPTH:
                    raise self._error(_depth_message(), event.start_mark)
                self._count(1, event.start_mark)
                self._check_anchor(event)
                value: Any = {} if isinstance(event, yaml.MappingStartEvent) else []
                self.value_marks[path] = _mark(event.start_mark)
                self._attach(parent, value, 0)
                collection = _Collection(value, path, event.anchor)
                if event.anchor is not None:
                    self.open_anchors.add(event.anchor)
                stack.append(collection)
                continue
            if isinstance(event, yaml.AliasEvent):
                value, size = self._alias(event)
                self.value_marks[path] = _mark(event.start_mark)
                self._attach(parent, value, size)
                continue
            # a scalar value
            self._count(1, event.start_mark)
            self._check_anchor(event)
            if event.tag is None and not event.style and not self.json_mode:
                word = event.value  # plain scalars repeat a lot: resolve each text once
                value = self._plain.get(word, _MISSING)
                if value is _MISSING:
                    value = self._plain[word] = self._scalar(event)
            else:
                value = self._scalar(event)
            self.value_marks[path] = self._scalar_mark(event)
            if event.anchor is not None:
                self.anchors[event.anchor] = (value, 1)
            self._attach(parent, value, 1)
        data = self._root_value
        if documents == 0 or data is None:
            raise SourceError(
                "the file is empty (expected a model mapping)", Location(self.name, 1, 1)
            )
        if not isinstance(data, dict) and not self.fragment:
            raise SourceError(_top_level_message(data), Location(self.name, *self.value_marks[()]))
        return data

    def _attach(self, parent: _Collection | None, value: Any, size: int) -> None:
        if parent is None:
            self._root_value = value
            return
        if isinstance(parent.value, dict):
            assert parent.key is not None
            parent.value[parent.key] = value
            parent.key = None
        else:
            parent.value.append(value)
        parent.size += size

    def _count(self, amount: int, mark: Any) -> None:
        self.nodes += amount
        if self.nodes > MAX_NODES:
            raise self._error(_nodes_message(), mark)

    def _check_anchor(self, event: Any) -> None:
        anchor = event.anchor
        if anchor is not None and (anchor in self.anchors or anchor in self.open_anchors):
            # redefining an anchor is legal YAML but only confuses a model file
            raise self._error(f"anchor {quote('&' + anchor)} is defined twice", event.start_mark)

    def _alias(self, event: Any) -> tuple[Any, int]:
        name = event.anchor
        if name in self.open_anchors:
            raise self._error(
                f"alias {quote('*' + name)} refers to a node that contains it", event.start_mark
            )
        if name not in self.anchors:
            raise self._error(f"unknown alias {quote('*' + name)}", event.start_mark)
        value, size = self.anchors[name]
        self._count(size, event.start_mark)
        return _copy(value), size

    # -- keys -------------------------------------------------------------------------------
    def _take_key(self, parent: _Collection, event: Any) -> None:
        mark = event.start_mark
        if isinstance(event, yaml.MappingStartEvent | yaml.SequenceStartEvent | yaml.AliasEvent):
            raise self._error("mapping keys must be plain strings", mark)
        self._count(1, mark)
        key, tag = self._key_text(event)
        if tag == _TAG + "merge":
            raise self._error("merge keys '<<' are not supported; write the keys out", mark)
        if tag != _STR:
            plain = _PLAIN_KEY.fullmatch(event.value) and event.tag is None
            shown = event.value if plain else quote(event.value) if event.value else "(empty)"
            raise self._error(f"mapping key {shown} must be a string; quote it", mark)
        assert isinstance(parent.value, dict)
        key_mark = self._scalar_mark(event)
        if key in parent.value:
            first = parent.key_lines[key]
            raise self._error(f"duplicate key {quote(key)} (first at line {first})", mark)
        parent.key_lines[key] = key_mark[0]
        parent.key = key
        self.key_marks[(*parent.path, key)] = key_mark

    def _key_text(self, event: Any) -> tuple[str, str]:
        """The key string and its resolved tag; yes/no/on/off/true/false keys stay text."""
        tag = self._resolve_tag(event)
        if tag == _BOOL and event.tag in (None, "!"):
            return event.value, _STR
        return event.value, tag

    # -- scalars ----------------------------------------------------------------------------
    def _resolve_tag(self, event: Any) -> str:
        tag = event.tag
        if tag is not None and tag != "!":
            if tag not in _SCALAR_TAGS:
                raise self._error(_tag_message(tag), event.start_mark)
            return str(tag)
        if event.style in _QUOTES or event.style in _BLOCK or tag == "!":
            return _STR
        if self.json_mode:
            return self._json_tag(event)
        resolved = _RESOLVER.resolve(yaml.ScalarNode, event.value, (True, False))
        if resolved == _TAG + "merge":
            return resolved
        if resolved not in _SCALAR_TAGS:  # timestamps, '=' and the like stay text
            return _STR
        if resolved == _BOOL and event.value.lower() not in ("true", "false"):
            # YAML 1.2 booleans: yes/no/on/off (YAML 1.1's) are words, so a parameter
            # named `off` or `no` is a name, not false
            return _STR
        return str(resolved)

    def _json_tag(self, event: Any) -> str:
        word = event.value
        if word in ("true", "false"):
            return _BOOL
        if word == "null":
            return _NULL
        try:
            number = json.loads(word)
        except ValueError:
            raise _Disagreement() from None
        return _INT if isinstance(number, int) else _FLOAT

    def _scalar(self, event: Any) -> Any:
        tag = self._resolve_tag(event)
        if tag in (_STR, _TAG + "merge"):  # a '<<' value is just text
            return event.value
        if self.json_mode:
            return self._json_scalar(tag, event.value)
        kind = tag[len(_TAG) :]
        if tag in (_INT, _FLOAT) and not event.value.isascii():
            # an explicit !!int/!!float tag would let int()/float() read any Unicode digit
            raise self._error(f"invalid {kind} {quote(event.value, 40)} (ASCII digits only)",
                              event.start_mark)
        if tag == _INT and sum(c.isdigit() for c in event.value) > MAX_INT_DIGITS:
            raise self._error(_long_int_message(event.value), event.start_mark)
        node = yaml.ScalarNode(tag, event.value, event.start_mark, event.end_mark)
        try:
            if tag == _INT:
                return self._constructor.construct_yaml_int(node)
            if tag == _FLOAT:
                return self._constructor.construct_yaml_float(node)
            if tag == _BOOL:
                return self._constructor.construct_yaml_bool(node)
            return None
        except (ValueError, KeyError, OverflowError):
            raise self._error(f"invalid {kind} {quote(event.value, 40)}",
                              event.start_mark) from None

    @staticmethod
    def _json_scalar(tag: str, word: str) -> Any:
        if tag == _BOOL:
            return word == "true"
        if tag == _NULL:
            return None
        try:
            return json.loads(word)
        except ValueError:
            raise _Disagreement() from None

    def _scalar_mark(self, event: Any) -> tuple[int, int]:
        mark = event.start_mark
        line, column = mark.line + 1, mark.column + 1
        if event.style in _QUOTES:
            return line, column + 1
        if event.style in _BLOCK:
            return self._block_content_mark(mark.line)
        return line, column

    def _block_content_mark(self, header_line: int) -> tuple[int, int]:
        """Start of the first non-blank content line after a ``|``/``>`` header (0-based)."""
        if self._lines is None:
            self._lines = self.text.split("\n")
        for index in range(header_line + 1, len(self._lines)):
            content = self._lines[index]
            stripped = content.lstrip(" ")
            if stripped.strip():
                return index + 1, len(content) - len(stripped) + 1
        return header_line + 1, 1

    def _check_collection_tag(self, event: Any) -> None:
        tag = event.tag
        if tag is None or tag == "!":
            return
        expected = _MAP if isinstance(event, yaml.MappingStartEvent) else _SEQ
        if tag != expected:
            raise self._error(_tag_message(tag), event.start_mark)


_RESOLVER = yaml.resolver.Resolver()
_PLAIN_KEY = re.compile(r"[A-Za-z0-9.+_~-]{1,40}")
_MISSING = object()


def _copy(value: Any) -> Any:
    """A fresh copy of plain data (at most MAX_DEPTH deep)."""
    if isinstance(value, dict):
        return {key: _copy(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_copy(item) for item in value]
    return value


def _tag_message(tag: str) -> str:
    shown = "!!" + tag[len(_TAG) :] if tag.startswith(_TAG) else tag
    return (
        f"YAML tag {quote(shown)} is not allowed"
        " (only plain strings, numbers, booleans, null, lists and mappings)"
    )


def _mark(mark: Any) -> tuple[int, int]:
    return mark.line + 1, mark.column + 1


def _yaml_message(exc: yaml.MarkedYAMLError) -> str:
    problem = (exc.problem or "invalid YAML").strip()
    if exc.context and exc.context_mark is not None and exc.problem_mark is not None:
        if exc.context_mark.line != exc.problem_mark.line:
            line = exc.context_mark.line + 1
            return f"YAML syntax error: {problem} ({exc.context} at line {line})"
        return f"YAML syntax error: {problem} ({exc.context})"
    return f"YAML syntax error: {problem}"
