"""robopt.validate and robopt.files: the one validation vocabulary and the bounded reads.

Each check is exercised on both sides of its limit; expected values are the
inputs themselves (closed form) and the documented limits (docs/limits.md).
"""

import os
import math

import numpy as np
import pytest

from robopt import files, validate as v
from robopt.errors import InputError, field_label


def _msg(fn, *a, **k):
    with pytest.raises(InputError) as e:
        fn(*a, **k)
    return str(e.value), e.value


@pytest.mark.parametrize("value", [True, "1", None, [1.0], {"a": 1}, float("nan"), float("inf"),
                                   10 ** 400, -(10 ** 5000), 1e308, 2e15],
                         ids=["bool", "str", "none", "list", "table", "nan", "inf", "400 digits",
                              "5000 digits", "1e308", "2e15"])
def test_number_refuses_non_numbers_and_huge_values(value):
    text, exc = _msg(v.number, value, "mass", "d.toml", max_abs=v.MAX_MAGNITUDE)
    assert text.startswith("d.toml: field 'mass' = ") and "must be" in text and "\n" not in text
    assert len(text) < 300  # a 5000-digit integer is not printed


def test_number_accepts_and_bounds():
    assert v.number(3, "x") == 3.0 and isinstance(v.number(np.float32(0.5), "x"), float)
    assert v.number(1e15, "x", max_abs=1e15) == 1e15  # the magnitude bound is inclusive
    assert v.number(1e200, "x") == 1e200  # by default any finite value (curves at any scale)
    assert "10 digits" not in _msg(v.number, 10 ** 400, "x")[0]  # beyond float range: always refused
    assert "> 0" in _msg(v.number, 0.0, "x", positive=True)[0]
    assert ">= 0" in _msg(v.number, -1e-300, "x", nonneg=True)[0]
    assert "<= 2" in _msg(v.number, 2.5, "x", lo=0, hi=2)[0]
    assert v.number(2, "x", lo=0, hi=2) == 2.0


@pytest.mark.parametrize("value, ok", [(0, True), (10, True), (11, False), (-1, False), (True, False),
                                       (2.0, False), ("3", False), (10 ** 400, False)],
                         ids=["0", "10", "11", "-1", "bool", "float", "str", "400 digits"])
def test_integer_range(value, ok):
    if ok:
        assert v.integer(value, "starts", lo=0, hi=10) == value
    else:
        assert "an integer from 0 to 10" in _msg(v.integer, value, "starts", lo=0, hi=10)[0]


def test_string_choice_table_keys_messages_name_the_kind():
    assert "not a list" in _msg(v.string, [], "units")[0]
    assert "not a table" in _msg(v.string, {"a": 1}, "description")[0]
    assert "one of 'a', 'b'" in _msg(v.choice, ["a"], "kind", ("a", "b"))[0]  # unhashable: no TypeError
    assert "one of" in _msg(v.choice, {"x": 1}, "kind", ("a", "b"))[0]
    assert v.choice("b", "kind", ("a", "b")) == "b"
    assert v.choice(1, "elbow", (1, -1)) == 1 and "one of" in _msg(v.choice, True, "elbow", (1, -1))[0]
    assert "must be a table, not a list" in _msg(v.table, [1], "web")[0]
    assert "unknown key; allowed: speed, x" in _msg(v.keys, {"speed": 1, "colour": 2}, {"speed", "x"}, "web")[0]
    assert "is required" in _msg(v.keys, {}, {"a"}, "t", required=("a",))[0]
    assert v.boolean(True, "closed") is True and "true or false" in _msg(v.boolean, 1, "closed")[0]


def test_vector_and_torque_bounds():
    assert v.vector([1, 2], "g", 2) == (1.0, 2.0)
    assert "exactly 2" in _msg(v.vector, [1, 2, 3], "g", 2)[0]
    text, exc = _msg(v.vector, [0.0, 1e300, 0.0], "initial.omega", 3, per_link=True, max_abs=1e6)
    assert "field 'initial.omega (link 2)'" in text and exc.field == "initial.omega[1]"
    assert v.torque_bounds(20, 3).tolist() == [20.0, 20.0, 20.0]
    assert v.torque_bounds([1, 2, 3], 3).tolist() == [1.0, 2.0, 3.0]
    assert "1 or 3 numbers" in _msg(v.torque_bounds, [1, 2], 3)[0]
    assert "> 0" in _msg(v.torque_bounds, [1, 0, 3], 3)[0]


def test_links_are_named_1_to_n_in_messages_and_0_based_in_field():
    assert field_label("link[0].mass") == "link 1.mass" and field_label("link[11]") == "link 12"
    text, exc = _msg(v.number, -1, v.link_field(2, "mass"), "d.toml", positive=True)
    assert "field 'link 3.mass'" in text and exc.field == "link[2].mass"


def test_nesting_depth_and_size_without_recursion():
    deep = []
    node = deep
    for _ in range(5000):  # deeper than Python's recursion limit
        node.append([])
        node = node[0]
    assert "nested at most 32 deep" in _msg(v.nesting, deep, "file", "f.json")[0]
    v.nesting({"a": [[1, 2], [3, 4]]}, max_depth=3)
    assert "at most 10 values" in _msg(v.nesting, list(range(20)), max_items=10)[0]


# --------------------------------------------------------------------------- files
def test_bounded_read_refuses_devices_pipes_folders_and_big_files(tmp_path):
    for dev in ("/dev/zero", "/dev/urandom", "/dev/null"):
        assert "regular file (this is a device)" in _msg(files.read_bytes, dev)[0]
    assert "this is a folder" in _msg(files.read_bytes, tmp_path)[0]
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)  # no writer: a blocking open would hang; it must be refused at once
    assert "this is a pipe" in _msg(files.read_bytes, fifo)[0]
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * 101)
    assert "at most 100 bytes" in _msg(files.read_bytes, big, limit=100)[0]
    assert files.read_bytes(big, limit=101) == b"#" * 101
    assert "cannot be read" in _msg(files.read_bytes, tmp_path / "missing")[0]
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"name = '\xe9'")
    assert "UTF-8" in _msg(files.read_text, bad)[0]


def test_toml_and_json_depth_and_dotted_keys_checked_before_parsing():
    assert files.bracket_depth('a = "[[[["  # [[[[\nb = [[1], [2]]') == 2  # strings, comments skipped
    assert "nested at most 32 deep" in _msg(files.parse_toml, "a = " + "[" * 1000 + "]" * 1000, "f")[0]
    assert "nested at most 32 deep" in _msg(files.parse_json, "{\"a\":" * 1000 + "1" + "}" * 1000, "f")[0]
    assert "dotted parts" in _msg(files.parse_toml, ".".join(["a"] * 20_000) + " = 1", "f")[0]
    assert files.parse_toml(".".join(["a"] * 32) + " = 1", "f")  # 32 parts are allowed
    assert "dotted parts" in _msg(files.parse_toml, ".".join(["a"] * 33) + " = 1", "f")[0]
    assert "valid TOML" in _msg(files.parse_toml, "a = " + "9" * 5000, "f")[0]
    assert "NaN and Infinity" in _msg(files.parse_json, '{"a": NaN}', "f")[0]
    assert files.parse_json('{"points": [[1.5, 2.5]]}', "f") == {"points": [[1.5, 2.5]]}
    assert math.isnan(files.parse_toml("a = nan", "f")["a"])  # TOML's nan reaches the validators


def test_magnitudes_of_parsed_data_name_the_key_path():
    v.magnitudes({"center": [2.0, 0.0], "u_range": [0, 6.28]}, "path")
    text, exc = _msg(v.magnitudes, {"u_range": [0, 1e308]}, "path", "p.toml")
    assert exc.field == "u_range[1]" and "at most 1e+15" in text
    assert _msg(v.magnitudes, {"a": {"b": [float("nan")]}}, "path")[1].field == "a.b[0]"
    v.magnitudes({"flag": True, "name": "x" * 10})  # only numbers are checked
