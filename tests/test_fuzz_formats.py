"""Property-based fuzzing (Hypothesis) of the formats test_fuzz.py does not cover: study files,
DXF text, SVG path data and SVG files, and the CLI values of the newer commands (move, export,
pickplace --sweep, plan --band/--start/--end, runs, report).

The contract, for ANY input (docs/limits.md): a loader returns a value or raises
:class:`robopt.errors.InputError` with a one-line message (never another exception); the CLI
exits 0, 1 or 2 with at most one line on stderr when it refuses, never a traceback, and a --json
stdout is one finite JSON object.  Bounded: few examples per property, no deadline (the machine
is shared); ROBOPT_FUZZ_EXAMPLES raises the count as in test_fuzz.py.
"""

import copy
import os
import tomllib

from hypothesis import HealthCheck, given, settings, strategies as st

from robopt.errors import InputError
from robopt.paths import ArcLengthTable, load_path, path_from_dict
from robopt.study.spec import study_from_dict

from reference import EXAMPLES
from test_fuzz import SPECIAL, check_contract, contract_loader, containers, hostile_numbers, run_cli, values

N = int(os.environ.get("ROBOPT_FUZZ_EXAMPLES", "40"))
FUZZ = settings(max_examples=N, deadline=None, derandomize=not os.environ.get("ROBOPT_FUZZ_RANDOM"),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
FEW = settings(FUZZ, max_examples=max(1, N * 3 // 8))
MANY = settings(FUZZ, max_examples=N * 3)

D = str(EXAMPLES / "thesis-1984.toml")
LINE = str(EXAMPLES / "paths" / "line.toml")
SCENARIO = str(EXAMPLES / "pickplace.toml")

# --------------------------------------------------------------------------- study files
STUDY = tomllib.loads((EXAMPLES / "study.toml").read_text())
STUDY_CYCLE = tomllib.loads((EXAMPLES / "study-cycle.toml").read_text())


def study_paths(base):
    """Key paths of a study dict: top level, one level into tables, and into the first row of
    each array of tables ([[variable]], [[job]])."""
    out = [(k,) for k in base] + [("unknown",), ("description",), ("motors",), ("link_model",)]
    for k, v in base.items():
        if isinstance(v, dict):
            out += [(k, kk) for kk in list(v) + ["unknown"]]
        if isinstance(v, list) and v and isinstance(v[0], dict):
            out += [(k, i, kk) for i in range(len(v)) for kk in list(v[i]) + ["steps", "values"]]
    return out


def set_at(data, path, value):
    node = data
    for k in path[:-1]:
        if isinstance(node, dict) and k in node:
            node = node[k]
        elif isinstance(node, list) and isinstance(k, int) and k < len(node):
            node = node[k]
        else:
            return
    if isinstance(node, dict):
        node[path[-1]] = value


study_values = st.one_of(values, st.sampled_from(["S-10", "motor", "link[0].length", "link[9].mass", "gear[0]",
                                                  "vmax_tool", "cycle_305mm", "nsga2", "sobol", "tube", "grid",
                                                  "", "\x00", "é" * 300]),
                         st.lists(st.sampled_from(["S-10", "M-20", "vmax_tool", "motor_cost", "x"]), max_size=4))


def _study_case(base, draw_paths, draw_values):
    data = copy.deepcopy(base)
    for path, value in zip(draw_paths, draw_values):
        set_at(data, path, value)
    return data


@MANY
@given(st.lists(st.sampled_from(study_paths(STUDY)), min_size=1, max_size=3),
       st.lists(study_values, min_size=3, max_size=3))
def test_study_dicts(keys, vals):
    contract_loader(lambda d: study_from_dict(d, str(EXAMPLES / "study.toml"), EXAMPLES),
                    _study_case(STUDY, keys, vals))


@FUZZ
@given(st.lists(st.sampled_from(study_paths(STUDY_CYCLE)), min_size=1, max_size=2),
       st.lists(study_values, min_size=2, max_size=2))
def test_study_cycle_dicts(keys, vals):
    contract_loader(lambda d: study_from_dict(d, str(EXAMPLES / "study-cycle.toml"), EXAMPLES),
                    _study_case(STUDY_CYCLE, keys, vals))


# --------------------------------------------------------------------------- DXF text
def _num_text(x):
    return repr(x) if not isinstance(x, str) else x


dxf_numbers = st.one_of(st.sampled_from(SPECIAL + ["nan", "inf", "1e999", "x", ""]),
                        st.floats(min_value=-200, max_value=200, allow_nan=False),
                        st.integers(min_value=-300, max_value=300))


@st.composite
def dxf_entity(draw):
    kind = draw(st.sampled_from(["LINE", "ARC", "CIRCLE", "LWPOLYLINE", "ELLIPSE", "TEXT", "SPLINE", "POINT"]))
    n = lambda: _num_text(draw(dxf_numbers))  # noqa: E731
    if kind == "LINE":
        body = f" 10\n{n()}\n 20\n{n()}\n 30\n0\n 11\n{n()}\n 21\n{n()}\n 31\n0\n"
    elif kind in ("ARC", "CIRCLE"):
        body = f" 10\n{n()}\n 20\n{n()}\n 30\n0\n 40\n{n()}\n"
        if kind == "ARC":
            body += f" 50\n{n()}\n 51\n{n()}\n"
    elif kind == "ELLIPSE":
        body = (f" 10\n{n()}\n 20\n{n()}\n 30\n0\n 11\n{n()}\n 21\n{n()}\n 31\n0\n 40\n{n()}\n"
                f" 41\n{n()}\n 42\n{n()}\n")
    elif kind == "LWPOLYLINE":
        k = draw(st.integers(min_value=0, max_value=4))
        body = f" 90\n{k}\n 70\n{draw(st.sampled_from([0, 1]))}\n" + "".join(
            f" 10\n{n()}\n 20\n{n()}\n 42\n{n()}\n" for _ in range(k))
    else:
        body = f" 10\n{n()}\n 20\n{n()}\n 30\n0\n"
    return f"  0\n{kind}\n  8\n0\n" + body


@st.composite
def dxf_text(draw):
    ents = "".join(draw(st.lists(dxf_entity(), min_size=0, max_size=4)))
    text = "  0\nSECTION\n  2\nENTITIES\n" + ents + "  0\nENDSEC\n  0\nEOF\n"
    if draw(st.booleans()):  # truncated or spliced with noise
        at = draw(st.integers(min_value=0, max_value=len(text)))
        text = text[:at] + draw(st.text(max_size=20)) + text[at:]
    return text


@FUZZ
@given(dxf_text(), st.sampled_from([None, 0.01, 1e300, -1.0]))
def test_dxf_text(tmp_path_factory, text, scale):
    folder = tmp_path_factory.mktemp("dxf")
    (folder / "d.dxf").write_text(text, encoding="utf-8", errors="surrogatepass")
    spec = 'type = "dxf"\nfile = "d.dxf"\n' + (f"scale = {scale!r}\n" if scale is not None else "")
    (folder / "p.toml").write_text(spec)
    contract_loader(lambda f: ArcLengthTable(load_path(f)), folder / "p.toml")


# --------------------------------------------------------------------------- SVG path data and files
svg_numbers = st.one_of(st.sampled_from(["1e308", "-1e308", "1e999", "nan", "0", "-0", "1e-320", "9" * 400, ".", "-",
                                         "1e", "0.0.0", "+"]),
                        st.floats(min_value=-500, max_value=500, allow_nan=False).map(repr),
                        st.integers(min_value=0, max_value=1).map(str))
svg_token = st.one_of(st.sampled_from(list("MmLlHhVvCcSsQqTtAaZz")), svg_numbers, st.sampled_from([",", " ", "\n"]))


@MANY
@given(st.lists(svg_token, max_size=40).map(" ".join), st.sampled_from(["exact", "spline"]),
       st.sampled_from([0.01, 1.0, 1e-300, 1e15]))
def test_svg_path_data(d, curve, scale):
    spec = {"type": "svg", "d": "M 0 0 " + d, "scale": scale, "offset": [2.0, 0.0], "curve": curve}
    # the loaded path must also survive the arc-length table every command builds next
    contract_loader(lambda s: ArcLengthTable(path_from_dict(s, source="fuzz.toml", allow_files=False)), spec)


svg_documents = st.one_of(
    st.builds(lambda d, attr: f'<svg xmlns="http://www.w3.org/2000/svg"><path {attr}="{d}"/></svg>',
              st.lists(svg_token, max_size=20).map(" ".join), st.sampled_from(["d", "id", "x"])),
    st.sampled_from(["", "<svg>", "<svg></svg>", "<?xml version='1.0'?><!DOCTYPE x [<!ENTITY a 'b'>]><svg/>",
                     "<svg><path d='M 0 0 L 1 1'/><path d='M 0 0 L 1 1'/></svg>", "\x00\x01", "<svg" * 1000]),
    st.text(max_size=80),
)


@FUZZ
@given(svg_documents, st.sampled_from([None, "seam", ["x"]]))
def test_svg_files(tmp_path_factory, doc, element_id):
    folder = tmp_path_factory.mktemp("svg")
    (folder / "d.svg").write_text(doc, encoding="utf-8", errors="surrogatepass")
    spec = {"type": "svg", "file": "d.svg", "scale": 0.01, "offset": [2.0, 0.0]}
    if element_id is not None:
        spec["id"] = element_id
    contract_loader(lambda s: path_from_dict(s, source=str(folder / "p.toml"), base_dir=folder), spec)


# --------------------------------------------------------------------------- CLI values of the newer commands
cli_values = st.one_of(
    st.sampled_from(["1e308", "-1e308", "nan", "inf", "", ",", "0", "-0", "-1", "1e-320", "9" * 400, "1,2,3,4",
                     "0,0", "nan,nan", "1e15", "-5,-5", "\u0661", "x" * 300, "a\x01b", "--json"]),
    st.text(alphabet="0123456789.,-+eE:=;_abcdelnprstuy ", max_size=24),
)


@FEW
@given(st.sampled_from(["--from", "--to", "--torque-max", "--tool-deg", "--jerk-max", "--intervals", "--starts",
                        "--samples"]), cli_values)
def test_move_option_values(capsys, option, value):
    # a value that passes the input checks would start a real optimisation (slow): a stopper that
    # move refuses after every other option (--samples 1, or --intervals 0 when --samples is fuzzed)
    # ends each case at input; the fuzzed value comes last, so it is the one in force
    stopper = ["--intervals", "0"] if option == "--samples" else ["--samples", "1"]
    argv = ["move", D, "--from", "2,-0.5", "--to", "2,0.5", "--torque-max", "20", "--json", *stopper,
            option, value]
    code, out, err = run_cli(capsys, argv)
    check_contract(code, out, err, json_out=True)
    assert code == 2


@FEW
@given(st.sampled_from(["--name", "--format", "--out"]), cli_values)
def test_export_option_values(capsys, tmp_path_factory, option, value):
    if option == "--out":
        value = str(tmp_path_factory.mktemp("ex") / value.replace("/", "_")) if value.strip("-") else value
    code, out, err = run_cli(capsys, ["export", D, option, value])
    check_contract(code, out, err, json_out=False)
    if code == 0 and option != "--out":
        import xml.etree.ElementTree as ET
        ET.fromstring(out)  # a well-formed URDF


sweep_specs = st.one_of(
    st.builds(lambda k, a, b, n: f"{k}={a}:{b}:{n}",
              st.sampled_from(["belt_speed", "reject_probability", "x", ""]),
              st.sampled_from(["0.5", "-1", "nan", "1e308", "0", "x"]),
              st.sampled_from(["1", "2", "1e308", "inf", ""]),
              st.sampled_from(["1", "0", "-1", "1000000", "9" * 400, "2.5", "x"])),
    cli_values,
)


@FEW
@given(sweep_specs)
def test_pickplace_sweep_specs(capsys, tmp_path_factory, spec):
    out = tmp_path_factory.mktemp("sw") / "sweep.csv"
    # --products 0 is refused after the sweep is parsed: only the refusals of the spec run here
    argv = ["pickplace", SCENARIO, "--search-products", "0", "--products", "0", "--sweep", spec, "--out", str(out)]
    code, o, err = run_cli(capsys, argv)
    check_contract(code, o, err, json_out=False)
    assert code == 2


@FEW
@given(st.sampled_from(["--band", "--start", "--end", "--samples", "--hold-deg", "--motor", "--ramp"]), cli_values)
def test_plan_option_values(capsys, option, value):
    # --torque-max 0 is refused after the options: a valid value still ends at input
    argv = ["plan", D, "--path", LINE, "--min-time-free", "--torque-max", "0", "--json", option, value]
    code, out, err = run_cli(capsys, argv)
    check_contract(code, out, err, json_out=True)
    assert code == 2


@FEW
@given(st.sampled_from(["show", "export", "compare", "list"]), cli_values)
def test_runs_values(capsys, tmp_path_factory, action, value):
    store = tmp_path_factory.mktemp("st") / "r.db"
    argv = ["runs", "--store", str(store), action]
    argv += ["--limit", value] if action == "list" else [value]
    if action == "export":
        argv += ["--out", str(store.parent / "ex")]
    code, out, err = run_cli(capsys, argv + ["--json"])
    check_contract(code, out, err, json_out=True)


@FEW
@given(st.one_of(containers, hostile_numbers, st.dictionaries(st.sampled_from(["t", "desired", "v_max", "lap_time",
                                                                               "result", "kind", "design"]),
                                                              values, max_size=3)))
def test_report_result_json(capsys, tmp_path_factory, data):
    import json
    folder = tmp_path_factory.mktemp("rep")
    try:
        text = json.dumps(data)
    except (ValueError, OverflowError):
        text = str(data)
    (folder / "r.json").write_text(text)
    code, out, err = run_cli(capsys, ["report", str(folder / "r.json"), "--out", str(folder / "out"),
                                      "--no-animation", "--format", "svg", "--json"])
    check_contract(code, out, err, json_out=True)


def test_contract_loader_refuses_a_non_input_error():
    """The fuzz properties above can fail: a loader raising anything but InputError breaks them."""
    import pytest

    def broken(_):
        raise TypeError("unhashable type: 'list'")

    with pytest.raises(TypeError):
        contract_loader(broken, {})
    # a parser's multi-line message (ezdxf quotes the line) is flattened by InputError itself
    assert str(InputError("file", "d.dxf", "a valid DXF file (code \"0  2\n\" at line 3)", "p.toml")) == \
        "p.toml: field 'file' = 'd.dxf': a valid DXF file (code \"0 2 \" at line 3)"
