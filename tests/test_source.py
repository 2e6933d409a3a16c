"""Tests of linkc.source: YAML/JSON loading with node positions, safety rules and limits."""

from __future__ import annotations

import json
import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from linkc.errors import LinkcError, Location, SourceError
from linkc.source import MAX_FILE_BYTES, SourceDocument, load_source, load_text

MODEL = textwrap.dedent(
    """\
    linkc: 1
    name: FourBar
    parameters:
      l1: 5
      phi: "30deg + x"
      psi: 'a'
    pairs:
      - type: rotational
        variables: [theta1, "theta2"]
        lower: {link: link0, marker: {translate: [l1, 0, 0]}}
        upper:
          link: link1
    """
)


def error_of(text: str, name: str = "m.yaml") -> SourceError:
    with pytest.raises(SourceError) as info:
        load_text(text, name)
    return info.value


def where(error: LinkcError) -> tuple[int, int]:
    return error.location.line, error.location.column


# -- data and marks -------------------------------------------------------------------------


def test_plain_data_in_definition_order() -> None:
    doc = load_text(MODEL, "m.yaml")
    assert isinstance(doc, SourceDocument)
    assert doc.path == "m.yaml"
    assert doc.text == MODEL
    assert list(doc.data) == ["linkc", "name", "parameters", "pairs"]
    assert doc.data["parameters"] == {"l1": 5, "phi": "30deg + x", "psi": "a"}
    assert doc.data["pairs"][0]["lower"]["marker"]["translate"] == ["l1", 0, 0]
    assert doc.data["pairs"][0]["upper"] == {"link": "link1"}


def test_value_marks_of_nested_nodes() -> None:
    doc = load_text(MODEL, "m.yaml")
    assert doc.locate(("name",)) == Location("m.yaml", 2, 7)
    assert doc.locate(("parameters",)) == Location("m.yaml", 4, 3)  # the block mapping
    assert doc.locate(("parameters", "l1")) == Location("m.yaml", 4, 7)
    assert doc.locate(("pairs", 0)) == Location("m.yaml", 8, 5)
    assert doc.locate(("pairs", 0, "variables")) == Location("m.yaml", 9, 16)
    assert doc.locate(("pairs", 0, "variables", 0)) == Location("m.yaml", 9, 17)
    assert doc.locate(("pairs", 0, "lower", "marker", "translate", 0)) == Location("m.yaml", 10, 47)
    assert doc.locate(("pairs", 0, "upper", "link")) == Location("m.yaml", 12, 13)


def test_quoted_scalars_are_marked_inside_the_quotes() -> None:
    doc = load_text(MODEL, "m.yaml")
    assert doc.locate(("parameters", "phi")) == Location("m.yaml", 5, 9)  # the '3' of 30deg
    assert doc.locate(("parameters", "psi")) == Location("m.yaml", 6, 9)
    assert doc.locate(("pairs", 0, "variables", 1)) == Location("m.yaml", 9, 26)
    # a column inside the expression maps onto the file: 'x' is the 9th character
    assert doc.locate(("parameters", "phi")).shifted(8) == Location("m.yaml", 5, 17)
    assert MODEL.splitlines()[4][16] == "x"


def test_key_marks() -> None:
    doc = load_text(MODEL, "m.yaml")
    assert doc.locate_key(("parameters", "phi")) == Location("m.yaml", 5, 3)
    assert doc.locate_key(("pairs", 0, "lower", "marker")) == Location("m.yaml", 10, 26)
    assert doc.locate_key(("pairs",)) == Location("m.yaml", 7, 1)
    # the last element is a list index, not a key: falls back to the value
    assert doc.locate_key(("pairs", 0)) == Location("m.yaml", 8, 5)


def test_locate_falls_back_to_the_nearest_existing_ancestor() -> None:
    doc = load_text(MODEL, "m.yaml")
    assert doc.locate(("pairs", 0, "lower", "nothing")) == Location("m.yaml", 10, 12)
    assert doc.locate(("pairs", 7, "lower")) == Location("m.yaml", 8, 3)
    assert doc.locate(("missing",)) == Location("m.yaml", 1, 1)
    assert doc.locate(()) == Location("m.yaml", 1, 1)
    # elements absent from the data (e.g. a pydantic union tag) are skipped
    assert doc.locate(("pairs", 0, "rotational", "upper", "link")) == Location("m.yaml", 12, 13)
    assert doc.locate_key(("pairs", 0, "nope")) == Location("m.yaml", 8, 5)


def test_block_scalar_marked_at_its_content() -> None:
    doc = load_text("a: |\n\n    x + 1\nb: >\n  y\n", "m.yaml")
    assert doc.data == {"a": "\nx + 1\n", "b": "y\n"}
    assert doc.locate(("a",)) == Location("m.yaml", 3, 5)
    assert doc.locate(("b",)) == Location("m.yaml", 5, 3)


def test_scalar_types_follow_safe_yaml() -> None:
    doc = load_text(
        "i: 12\nf: 1.5\nb: true\nn: null\ne:\ns: '12'\nt: 2001-12-14\nw: yes\nh: 0x1f\n", "m"
    )
    assert doc.data == {
        "i": 12,
        "f": 1.5,
        "b": True,
        "n": None,
        "e": None,
        "s": "12",
        "t": "2001-12-14",  # implicit timestamps stay text
        "w": "yes",  # YAML 1.2 booleans: only true and false
        "h": 31,
    }
    assert doc.locate(("e",)) == Location("m", 5, 3)


def test_columns_count_characters_not_bytes() -> None:
    doc = load_text("é: {ü: 'x'}\n", "m.yaml")
    assert doc.data == {"é": {"ü": "x"}}
    assert doc.locate(("é", "ü")) == Location("m.yaml", 1, 9)


def test_aliases_within_limits_are_expanded() -> None:
    doc = load_text("base: &m {translate: [1, 0, 0]}\nother: *m\n", "m.yaml")
    assert doc.data["other"] == {"translate": [1, 0, 0]}
    assert doc.data["other"] is not doc.data["base"]
    assert doc.locate(("other", "translate", 0)) == Location("m.yaml", 2, 8)  # the alias


def test_bool_words_as_keys_stay_text() -> None:
    assert load_text("on: 1\nno: 2\n").data == {"on": 1, "no": 2}


# -- rejected documents ---------------------------------------------------------------------


def test_duplicate_key_located_at_second_occurrence() -> None:
    error = error_of("name: x\npairs:\n  - lower: a\n    l1: 1\n    l1: 2\n")
    assert error.message == "duplicate key 'l1' (first at line 4)"
    assert error.location == Location("m.yaml", 5, 5)


@pytest.mark.parametrize(
    ("text", "shown"),
    [
        ('x: !!python/object/apply:os.system ["true"]\n', "!!python/object/apply:os.system"),
        ("x: !!python/name:os.system\n", "!!python/name:os.system"),
        ("x: !!binary aGVsbG8=\n", "!!binary"),
        ("x: !!timestamp 2001-01-01\n", "!!timestamp"),
        ("x: !!set {a, b}\n", "!!set"),
        ("x: !!omap [a: 1]\n", "!!omap"),
        ("x: !custom 1\n", "!custom"),
        ("x: !!map [1]\n", "!!map"),
    ],
)
def test_tags_are_rejected(text: str, shown: str) -> None:
    error = error_of(text)
    assert error.message.startswith(f"YAML tag '{shown}' is not allowed")
    assert where(error) == (1, 4)


def test_standard_tags_are_accepted() -> None:
    doc = load_text("a: !!str 12\nb: !!int '3'\nc: !!float 2\nd: !!seq [1]\ne: !!map {}\n")
    assert doc.data == {"a": "12", "b": 3, "c": 2.0, "d": [1], "e": {}}


def test_merge_keys_are_rejected() -> None:
    error = error_of("a: &x {p: 1}\nb:\n  <<: *x\n")
    assert error.message == "merge keys '<<' are not supported; write the keys out"
    assert where(error) == (3, 3)


@pytest.mark.parametrize(
    ("text", "message", "position"),
    [
        ("1: a\n", "mapping key 1 must be a string; quote it", (1, 1)),
        ("a:\n  2.5: b\n", "mapping key 2.5 must be a string; quote it", (2, 3)),
        ("[a]: 1\n", "mapping keys must be plain strings", (1, 1)),
        ("? {a: 1}\n: 1\n", "mapping keys must be plain strings", (1, 3)),
        ("a: &k x\n*k : 1\n", "mapping keys must be plain strings", (2, 1)),
    ],
)
def test_keys_must_be_strings(text: str, message: str, position: tuple[int, int]) -> None:
    error = error_of(text)
    assert error.message == message
    assert where(error) == position


@pytest.mark.parametrize(
    ("text", "message", "position"),
    [
        ("", "the file is empty (expected a model mapping)", (1, 1)),
        ("# only a comment\n", "the file is empty (expected a model mapping)", (1, 1)),
        ("---\n...\n", "the file is empty (expected a model mapping)", (1, 1)),
        ("null\n", "the file is empty (expected a model mapping)", (1, 1)),
        ("\n- 1\n", "the top level of a model file must be a mapping, not a list", (2, 1)),
        ("'x'\n", "the top level of a model file must be a mapping, not a string", (1, 2)),
        ("a: 1\n---\nb: 2\n", "a model file holds one YAML document; found a second one", (2, 1)),
    ],
)
def test_document_shape(text: str, message: str, position: tuple[int, int]) -> None:
    error = error_of(text)
    assert error.message == message
    assert where(error) == position


@pytest.mark.parametrize(
    ("text", "start", "position"),
    [
        ("a: 1\n b: 2\n", "YAML syntax error: mapping values are not allowed", (2, 3)),
        ("a: [1, 2\n", "YAML syntax error: did not find expected ',' or ']'", (2, 1)),
        ("a:\n\tb: 1\n", "YAML syntax error: found character that cannot start", (2, 1)),
        ("a: 'open\n", "YAML syntax error: found unexpected end of stream", (2, 1)),
        ("a: *nowhere\n", "unknown alias '*nowhere'", (1, 4)),
        ("a: x\x07\n", "unacceptable character #x0007", (1, 5)),
    ],
)
def test_yaml_syntax_errors_are_located(text: str, start: str, position: tuple[int, int]) -> None:
    error = error_of(text)
    assert error.message.startswith(start)
    assert where(error) == position


def test_recursive_alias_is_rejected() -> None:
    error = error_of("a: &a [1, *a]\n")
    assert error.message == "alias '*a' refers to a node that contains it"
    assert where(error) == (1, 11)


def test_anchor_defined_twice_is_rejected() -> None:
    error = error_of("a: &x 1\nb: &x 2\n")
    assert error.message == "anchor '&x' is defined twice"
    assert where(error) == (2, 4)


def test_oversized_integer_is_a_source_error() -> None:
    error = error_of("a: " + "1" * 5000 + "\n")
    assert error.message == "integer too long (5000 digits; at most 1000)"
    assert where(error) == (1, 4)


# -- limits ---------------------------------------------------------------------------------


def test_nesting_depth_limit() -> None:
    ok = "a: " + "[" * 63 + "]" * 63 + "\n"  # 64 levels with the top mapping
    value = load_text(ok).data["a"]
    depth = 0
    while isinstance(value, list) and value:
        value, depth = value[0], depth + 1
    assert depth == 62
    error = error_of("a: " + "[" * 64 + "]" * 64 + "\n")
    assert error.message == "document nested too deeply (more than 64 levels)"
    assert where(error) == (1, 67)


def test_huge_nesting_fails_without_recursion() -> None:
    error = error_of("a: " + "[" * 200_000 + "\n")
    assert error.location.line == 1


def test_node_limit_counts_plain_nodes() -> None:
    text = "a: [" + ", ".join(["1"] * 200_000) + "]\n"
    error = error_of(text)
    assert error.message == (
        "document has too many nodes (more than 200000, counting expanded aliases)"
    )
    assert error.location.line == 1


def alias_bomb(levels: int = 10) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for level in range(1, levels):
        refs = ", ".join([f"*a{level - 1}"] * 9)
        lines.append(f"a{level}: &a{level} [{refs}]")
    return "\n".join(lines) + "\n"


def test_alias_bomb_is_rejected_while_expanding() -> None:
    error = error_of(alias_bomb())
    assert error.message.startswith("document has too many nodes")
    # 9 + 90 + 900 + 9000 + 90000 nodes fit; the 6th level's aliases overflow
    assert error.location.line == 6


def test_size_limit(tmp_path) -> None:  # type: ignore[no-untyped-def]
    big = tmp_path / "big.yaml"
    big.write_text("a: 1\n" + "#" * MAX_FILE_BYTES + "\n")
    with pytest.raises(SourceError) as info:
        load_source(big)
    assert info.value.message == "file is larger than the limit of 4 MiB"
    assert info.value.location == Location(str(big), 1, 1)
    with pytest.raises(SourceError):
        load_text("a: 1\n" + "é" * (MAX_FILE_BYTES // 2))


# -- files ----------------------------------------------------------------------------------


def test_load_source_reads_yaml(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "m.yml"
    path.write_text("\ufeffname: x\nl: 'a+b'\n", encoding="utf-8")
    doc = load_source(path)
    assert doc.path == str(path)
    assert doc.data == {"name": "x", "l": "a+b"}
    assert doc.locate(("l",)) == Location(str(path), 2, 5)


def test_unreadable_files(tmp_path) -> None:  # type: ignore[no-untyped-def]
    missing = tmp_path / "none.yaml"
    with pytest.raises(SourceError) as info:
        load_source(missing)
    assert info.value.message == f"file not found: '{missing}'"
    with pytest.raises(SourceError) as info:
        load_source(tmp_path)
    assert "is a directory" in info.value.message


def test_non_utf8_file_is_located(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "latin.yaml"
    path.write_bytes(b"name: x\nl: caf\xe9\n")
    with pytest.raises(SourceError) as info:
        load_source(path)
    assert info.value.message == "file is not valid UTF-8 (byte 0xe9)"
    assert where(info.value) == (2, 7)


def test_lone_surrogate_text_is_rejected() -> None:
    error = error_of("a: \ud800\n")
    assert error.message == "text is not valid Unicode"
    assert where(error) == (1, 4)


# -- JSON -----------------------------------------------------------------------------------

JSON_MODEL = (
    '{\n  "linkc": 1,\n  "parameters": {"l1": 5, "phi": "30deg"},\n  "v": [1e5, true, null]\n}\n'
)


def test_json_with_marks(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "m.json"
    path.write_text(JSON_MODEL)
    doc = load_source(path)
    assert doc.data == json.loads(JSON_MODEL)
    assert doc.data["v"] == [100000.0, True, None]  # JSON numbers, not YAML 1.1 strings
    assert doc.locate(("parameters", "phi")) == Location(str(path), 3, 35)
    assert doc.locate_key(("parameters", "l1")) == Location(str(path), 3, 19)
    assert doc.locate(("v", 2)) == Location(str(path), 4, 20)


def test_json_recognised_by_content() -> None:
    doc = load_text('{"a": "x", "b": 2.50}', "model.yaml")
    assert doc.data == {"a": "x", "b": 2.5}
    assert doc.locate(("a",)) == Location("model.yaml", 1, 8)


def test_json_syntax_errors_are_located() -> None:
    error = error_of('{\n  "a": 1,\n  "b": \n}\n', "m.json")
    assert error.message == "JSON syntax error: Expecting value"
    assert where(error) == (4, 1)
    error = error_of('{"a": 1,}', "m.json")
    assert error.message.startswith("JSON syntax error: ")
    assert where(error) == (1, 9)


def test_json_duplicate_key_located() -> None:
    error = error_of('{"a": 1,\n "a": 2}', "m.json")
    assert error.message == "duplicate key 'a' (first at line 1)"
    assert where(error) == (2, 2)


def test_json_nan_is_rejected() -> None:
    error = error_of('{"a": NaN}', "m.json")
    assert error.message == "'NaN' is not a JSON number"


def test_json_top_level_must_be_mapping() -> None:
    error = error_of("[1, 2]", "m.json")
    assert error.message == "the top level of a model file must be a mapping, not a list"
    assert where(error) == (1, 1)


def test_json_escapes_agree_with_yaml() -> None:
    doc = load_text('{"s": "a\\/b\\u00e9\\t", "k: v": [1]}', "m.json")
    assert doc.data == {"s": "a/b\u00e9\t", "k: v": [1]}
    assert doc.locate(("k: v", 0)) == Location("m.json", 1, 32)


def test_json_that_yaml_reads_differently_falls_back_to_line_one() -> None:
    # YAML limits implicit keys to 1024 characters; JSON does not
    long_key = "k" * 1100
    doc = load_text(json.dumps({long_key: 1, "b": [1, 2]}), "m.json")
    assert doc.data == {long_key: 1, "b": [1, 2]}
    assert doc.locate(("b", 1)) == Location("m.json", 1, 1)
    deep = json.dumps({long_key: 1, "x": 0}).replace("0}", "[" * 70 + "]" * 70 + "}")
    with pytest.raises(SourceError) as info:
        load_text(deep, "m.json")
    assert info.value.message == "document nested too deeply (more than 64 levels)"
    assert info.value.location == Location("m.json", 1, 1)


def test_json_deep_nesting_is_a_source_error() -> None:
    error = error_of('{"a": ' + "[" * 100_000 + "]" * 100_000 + "}", "m.json")
    assert error.message == "document nested too deeply (more than 64 levels)"


# -- robustness -----------------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_arbitrary_text_raises_only_linkc_errors(text: str) -> None:
    try:
        doc = load_text(text)
    except LinkcError:
        return
    assert isinstance(doc.data, dict)


YAML_ALPHABET = st.sampled_from(list("ab1:-[]{},'\"&*!|>?#% \n\t.") + ["!!str ", "&x ", "*x"])


@settings(max_examples=300, deadline=None)
@given(st.lists(YAML_ALPHABET, max_size=60).map("".join))
def test_yamlish_text_raises_only_linkc_errors(text: str) -> None:
    try:
        doc = load_text(text)
    except LinkcError:
        return
    assert isinstance(doc.data, dict)
    for key in doc.data:
        assert isinstance(key, str)
        assert doc.locate((key,)).line >= 1


# PyYAML's emitter folds raw line-break characters such as U+0085 itself; leave those out
SAFE_TEXT = st.text(
    st.characters(blacklist_categories=("Cs", "Cc", "Zl", "Zp"), blacklist_characters="\x85"),
    max_size=20,
)
PLAIN_VALUES = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(min_value=-(10**30), max_value=10**30),
        st.floats(allow_nan=False),
        SAFE_TEXT,
        st.sampled_from(["on", "2001-01-01", "<<", "=", "1e5", "0x10", "~", "- a", "a: b"]),
    ),
    lambda children: st.one_of(
        st.lists(children, max_size=4), st.dictionaries(SAFE_TEXT, children, max_size=4)
    ),
    max_leaves=20,
)
DOCUMENTS = st.dictionaries(SAFE_TEXT, PLAIN_VALUES, max_size=5)


def all_paths(node: object, prefix: tuple = ()) -> list[tuple]:  # type: ignore[type-arg]
    out = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            out += all_paths(value, (*prefix, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            out += all_paths(value, (*prefix, index))
    return out


@settings(max_examples=200, deadline=None)
@given(DOCUMENTS, st.sampled_from(["yaml-block", "yaml-flow", "json"]))
def test_dumped_documents_load_back_with_marks(data: dict, style: str) -> None:  # type: ignore[type-arg]
    import yaml

    if style == "json":
        try:
            text, name = json.dumps(data, indent=1, allow_nan=False), "m.json"
        except ValueError:  # infinities are not JSON (and are refused as such)
            return
    else:
        text = yaml.safe_dump(data, default_flow_style=style == "yaml-flow", allow_unicode=True)
        name = "m.yaml"
    doc = load_text(text, name)
    assert doc.data == data
    lines = text.count("\n") + 1
    for path in all_paths(data):
        location = doc.locate(path)
        assert 1 <= location.line <= lines
        assert location.column >= 1


def test_yaml_1_2_booleans_only_true_and_false() -> None:
    """YAML 1.1 reads yes/no/on/off as booleans: a parameter named ``off`` (an offset) would
    silently become false. Only true/false are booleans here."""
    doc = load_text("a: [off, On, yes, NO, y]\nb: true\nc: False\n", "m.yaml")
    assert doc.data == {"a": ["off", "On", "yes", "NO", "y"], "b": True, "c": False}


def test_a_parameter_named_off_is_a_name(tmp_path) -> None:
    from conftest import run_cli

    model = tmp_path / "slider.yaml"
    model.write_text(textwrap.dedent("""\
        linkc: 1
        name: OffsetSlider
        parameters: {r: 4, c: 13, off: 1.5}
        pairs:
          - {type: rotational, variables: [q], lower: Workbench, upper: crank}
          - type: rotational
            variables: [a]
            lower: {link: crank, marker: {translate: [r, 0, 0]}}
            upper: rod
          - type: rotational
            variables: [b]
            lower: {link: rod, marker: {translate: [c, 0, 0]}}
            upper: block
          - type: translational
            variables: [s]
            lower: {link: Workbench, marker: {origin: [0, off, 0], z: [1, 0, 0]}}
            upper: {link: block, marker: {origin: [0, 0, 0], z: [1, 0, 0]}}
        actuated: [q]
        drive: {q: 30deg}
        """))
    res = run_cli(["pose", str(model), "--json"])
    assert res.exit_code == 0, res.stderr
    import math

    s = json.loads(res.stdout)["variables"]["s"]
    bx, by = 4 * math.cos(math.pi / 6), 4 * math.sin(math.pi / 6)
    assert s == pytest.approx(bx + math.sqrt(13**2 - (by - 1.5) ** 2), abs=1e-9)
