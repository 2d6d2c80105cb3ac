"""Property-based fuzzing (Hypothesis) of the design, path and scenario files and CLI values.

The contract, for ANY input: the loaders return a value or raise InputError (never
another exception); the CLI, run in-process, exits 0, 1 or 2, prints at most one
line on stderr when it refuses, never a traceback, and a --json stdout is one
finite JSON object.  Bounded: few examples per property, no deadline (the
machine is shared), so the suite adds well under 40 s.
"""

import json
import os
import string

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from robopt.cli import main
from robopt.errors import InputError
from robopt.model import arm_from_dict, arm_to_dict, thesis_arm
from robopt.paths import path_from_dict
from robopt.pickplace.scenario import scenario_from_dict

from reference import EXAMPLES, X_THESIS

D = str(EXAMPLES / "thesis-1984.toml")
LINE = str(EXAMPLES / "paths" / "line.toml")
X = ",".join(map(str, X_THESIS))

# ROBOPT_FUZZ_EXAMPLES=1000 explores further (and, with ROBOPT_FUZZ_RANDOM=1, with new seeds).
N = int(os.environ.get("ROBOPT_FUZZ_EXAMPLES", "40"))
FUZZ = settings(max_examples=N, deadline=None, derandomize=not os.environ.get("ROBOPT_FUZZ_RANDOM"),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
FEW = settings(FUZZ, max_examples=max(1, N * 3 // 8))
MANY = settings(FUZZ, max_examples=N * 5)  # the in-memory loaders are fast: explore more

# --------------------------------------------------------------------------- values
SPECIAL = [1e308, -1e308, 10 ** 400, -(10 ** 400), 2 ** 1024, 2 ** 63, float("nan"), float("inf"),
           1e16, 1e-308, 0, -1, 0.5]
hostile_numbers = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10 ** 30), max_value=10 ** 30),
)
leaves = st.one_of(hostile_numbers, st.booleans(), st.text(max_size=12))
containers = st.recursive(leaves, lambda kids: st.one_of(st.lists(kids, max_size=4),
                                                         st.dictionaries(st.text(max_size=6), kids, max_size=3)),
                          max_leaves=8)
# numbers most often (most fields are numbers), then wrong types and nested values
values = st.one_of(st.sampled_from(SPECIAL), hostile_numbers, st.lists(hostile_numbers, max_size=4),
                   leaves, containers)


def mutate(base: dict, draw_keys, draw_values):
    """Replace or add some fields (top level and one level down) of a valid dict."""
    out = json.loads(json.dumps(base))
    for path, value in zip(draw_keys, draw_values):
        node = out
        *head, last = path
        for k in head:
            if isinstance(node, dict) and isinstance(node.get(k), dict):
                node = node[k]
            elif isinstance(node, dict) and isinstance(node.get(k), list) and node[k]:
                node = node[k][0]
        if isinstance(node, dict):
            node[last] = value
    return out


def key_paths(base):
    paths = []
    for k, v in base.items():
        paths.append((k,))
        if isinstance(v, dict):
            paths += [(k, kk) for kk in v]
        if isinstance(v, list) and v and isinstance(v[0], dict):
            paths += [(k, kk) for kk in v[0]]
    return paths + [("unknown",)]


def contract_loader(fn, data):
    try:
        fn(data)
    except InputError as exc:
        text = str(exc)
        assert "\n" not in text and len(text) < 2000 and "=" in text


# --------------------------------------------------------------------------- loaders
DESIGN = arm_to_dict(thesis_arm())
DESIGN["link"][0]["torque_max"] = 20.0
D_PATHS = key_paths(DESIGN)


@MANY
@given(st.lists(st.sampled_from(D_PATHS), min_size=1, max_size=3), st.lists(values, min_size=3, max_size=3))
def test_design_dicts(keys, vals):
    contract_loader(lambda d: arm_from_dict(d, "fuzz.toml"), mutate(DESIGN, keys, vals))


PATHS = [
    {"type": "ellipse", "center": [2.65, 0.0], "axes": [0.5, 0.3]},
    {"type": "line", "start": [2.0, 0.0], "end": [2.5, 0.5]},
    {"type": "expression", "x": "2 + 0.3*cos(u)", "y": "0.3*sin(u)", "u_range": [0, 6.28]},
    {"type": "spline", "points": [[2.0, 0.0], [2.2, 0.3], [2.5, 0.1]]},
    {"type": "svg", "d": "M 0 0 A 1 1 0 0 1 1 1 L 2 0", "scale": 0.1, "offset": [2.0, 0.0]},
]


@MANY
@given(st.sampled_from(PATHS), st.lists(st.sampled_from(["type", "center", "axes", "start", "end", "x", "y",
                                                          "u_range", "points", "d", "scale", "closed",
                                                          "name", "frame", "samples", "file"]),
                                         min_size=1, max_size=2),
       st.lists(values, min_size=2, max_size=2))
def test_path_dicts(base, keys, vals):
    contract_loader(lambda d: path_from_dict(d, source="fuzz.toml", allow_files=False),
                    mutate(base, [(k,) for k in keys], vals))


def _scenario_base():
    import tomllib
    return tomllib.loads((EXAMPLES / "pickplace.toml").read_text())


SCENARIO = _scenario_base()
S_PATHS = [p for p in key_paths(SCENARIO) if p != ("design",)]


@FEW
@given(st.lists(st.sampled_from(S_PATHS), min_size=1, max_size=2), st.lists(values, min_size=2, max_size=2))
def test_scenario_dicts(keys, vals):
    contract_loader(lambda d: scenario_from_dict(d, "fuzz.toml", base=EXAMPLES), mutate(SCENARIO, keys, vals))


# --------------------------------------------------------------------------- files (text)
toml_noise = st.text(alphabet=string.printable + "[]{}\"'.=#\u00e9", max_size=200)


@FUZZ
@given(st.integers(min_value=0, max_value=400), toml_noise)
def test_design_file_text_mutations(tmp_path_factory, at, noise):
    text = (EXAMPLES / "thesis-1984.toml").read_text()
    at = min(at, len(text))
    f = tmp_path_factory.mktemp("fz") / "d.toml"
    f.write_text(text[:at] + noise + text[at:])
    from robopt.model import load_arm
    contract_loader(load_arm, f)


# --------------------------------------------------------------------------- CLI values
def run_cli(capsys, argv):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def check_contract(code, out, err, json_out):
    assert code in (0, 1, 2), (code, err)
    assert "Traceback" not in err and "Error:" not in err.replace("error:", ""), err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    if code != 0:
        assert len(lines) == 1, err
    if code == 0 and json_out:
        def no_constant(name):
            raise AssertionError(f"non-finite JSON: {name}")
        data = json.loads(out, parse_constant=no_constant)
        assert isinstance(data, dict)


cli_text = st.one_of(
    st.text(alphabet="0123456789.,-+eE naif", max_size=24),
    st.sampled_from(["1e308", "-1e308", "nan", "inf", "", ",", "1,,2", "1e-400", "9" * 400, "0", "-0",
                     "0x10", "1_000", "\u0661"]),
    st.text(max_size=10),
)


@FEW
@given(st.sampled_from(["--t-end", "--samples", "--at", "--rtol", "--atol", "--fourier"]), cli_text)
def test_simulate_option_values(capsys, option, value):
    argv = ["simulate", D, "--fourier", X, "--samples", "5", "--json"]
    if option == "--fourier":
        argv[3] = value
    else:
        argv += [option, value]
    check_contract(*run_cli(capsys, argv), json_out=True)


@FEW
@given(st.sampled_from(["--torque-max", "--speed-max", "--samples"]), cli_text)
def test_maxspeed_option_values(capsys, option, value):
    argv = ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--json", option, value]
    check_contract(*run_cli(capsys, argv), json_out=True)


@FEW
@given(st.sampled_from(["--starts", "--segments", "--terms", "--guess", "--seed", "--speed"]), cli_text)
def test_synthesize_option_values_are_checked_before_work(capsys, option, value):
    # Only values that are refused are run to completion here (a valid synthesis is slow):
    # a value that passes input checks is replaced by a bad path, so the run stops at input.
    argv = ["synthesize", D, "--path", "/dev/null", "--json", option, value]
    code, out, err = run_cli(capsys, argv)
    check_contract(code, out, err, json_out=True)
    assert code == 2
