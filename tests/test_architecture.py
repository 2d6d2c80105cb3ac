"""Architecture rules checked on the source tree (docs/decisions.md, issue #16).

No private name (``_x``) is imported from another module of the package
(the project's tool /work/shared/tools/private_imports.py does the same walk);
the core stays free of CLI, web and plotting imports.
"""

import ast
import pathlib

import robopt

SRC = pathlib.Path(robopt.__file__).parent
CORE = ("model.py", "kinematics.py", "dynamics.py", "planning.py", "timeopt.py",
        "redundancy", "freetime.py", "ik.py", "synthesis.py", "optimal", "paths",
        "pickplace")


def private_imports(root=SRC):
    """``from .x import _name`` anywhere under ``root`` (importing a private *module*,
    ``from . import _dop853``, is allowed)."""
    found = []
    for f in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if not isinstance(node, ast.ImportFrom) or node.module is None:
                continue
            if not (node.level or node.module.startswith("robopt")):
                continue
            for a in node.names:
                if a.name.startswith("_") and not a.name.startswith("__"):
                    found.append(f"{f.relative_to(root)}:{node.lineno}: from "
                                 f"{'.' * node.level}{node.module} import {a.name}")
    return found


def test_the_check_finds_a_private_import(tmp_path):
    # the walk itself can fail: a planted private import is reported, a private module not
    (tmp_path / "a.py").write_text("from .b import _hidden, shown\nfrom . import _dop853\n"
                                   "import numpy as _np\n")
    assert private_imports(tmp_path) == ["a.py:1: from .b import _hidden"]


def test_no_private_imports_across_modules():
    assert private_imports() == []


def test_core_has_no_cli_web_or_plotting_imports():
    bad = []
    for entry in CORE:
        paths = [SRC / entry] if entry.endswith(".py") else sorted((SRC / entry).rglob("*.py"))
        for f in paths:
            for node in ast.walk(ast.parse(f.read_text(), str(f))):
                names = []
                if isinstance(node, ast.ImportFrom):
                    mod = node.module or ""
                    names = [mod] + [f"{mod}.{a.name}" for a in node.names]
                    if node.level:
                        names = [("." * node.level) + n for n in names]
                elif isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                for n in names:
                    tail = n.lstrip(".")
                    if tail.split(".")[0] in ("cli", "web", "matplotlib", "report") or \
                            tail.startswith(("robopt.cli", "robopt.web", "robopt.report")):
                        bad.append(f"{f.relative_to(SRC)}: {n}")
    assert bad == []


# the planners' results (issue #16 item 2): frozen, keyword-only, one vocabulary
RESULTS = [("robopt.planning", "MaxSpeed"), ("robopt.timeopt", "TimeOptimal"),
           ("robopt.redundancy", "RedundancyResult"), ("robopt.pickplace.optimal", "MoveResult"),
           ("robopt.freetime", "FreeTimeResult"), ("robopt.webtime", "WebTimeOptimal")]
VOCABULARY = ("motion", "lap_time", "torque_max", "peak_ratio", "converged", "message", "starts",
              "seconds", "to_dict")


def test_planner_results_share_one_vocabulary():
    import dataclasses
    import importlib
    bad = []
    for mod, name in RESULTS:
        cls = getattr(importlib.import_module(mod), name)
        fields = dataclasses.fields(cls)
        if not cls.__dataclass_params__.frozen:
            bad.append(f"{name}: not frozen")
        if not all(f.kw_only for f in fields):
            bad.append(f"{name}: positional fields")
        names = {f.name for f in fields}
        bad += [f"{name}: no {v}" for v in VOCABULARY if v not in names and not hasattr(cls, v)]
    assert bad == []


def test_one_motor_naming():
    """The motors are named T_i,i+1 (the thesis's naming: the motor between body i and body i + 1, body
    1 the ground) by one function, with an underscore from 9 links on so that T9_10 and
    T91_0 cannot be confused; the older names are the same function."""
    from robopt import analysis, planning, store
    from robopt.model import motor_names
    assert motor_names(3) == ["T12", "T23", "T34"]
    assert motor_names(9)[-2:] == ["T8_9", "T9_10"] and motor_names(8)[-1] == "T89"
    assert planning.motor_names is store.motor_names is analysis.torque_names is motor_names
