"""Hostile-input probe of every robopt command and file format (issue #17).

Runs each case as a real subprocess (``robopt ...`` under a 60 s timeout, in a scratch
folder) and checks the contract of docs/limits.md:

* exit status 0, 1 or 2 (never a crash code, never killed by the timeout);
* on exit 1 or 2 exactly ONE message line on stderr (progress lines excepted), no traceback;
* with ``--json`` and exit 0: stdout is one JSON object with no NaN / Infinity;
* where a case says so, the expected exit status.

Prints one row per case (``ok`` / ``FAIL`` with the reason) and a summary; exit status 1 when
any case fails.  Re-runnable: ``.venv/bin/python bench/probe_hostile.py [-k SUBSTRING] [--slow]``
(``--slow`` adds the study kill -9 / --resume case and the web API cases).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
ROBOPT = [str(ROOT / ".venv" / "bin" / "robopt")] if (ROOT / ".venv" / "bin" / "robopt").exists() else \
    [sys.executable, "-m", "robopt"]
TIMEOUT = 60
D = str(EX / "thesis-1984.toml")
PP = str(EX / "pickplace-arm.toml")
ELL = str(EX / "paths" / "ellipse.toml")
LINE = str(EX / "paths" / "line.toml")
X = "4.15,10.33,16.57,5.94,8.08,12.51,17.10,8.36,6.68,5.09,3.21,7.80"
BIG = "9" * 400
# progress and notes a command may print on stderr besides its one message line
PROGRESS = re.compile(r"^(robopt \w+: )?(\s*\d+%|start |starts? \d|K ?= ?\d|batch \d+|  |\[|\d+/\d+ |"
                      r"run \d+ recorded in |--resume: no evaluation log|evaluat|trying|auto|synthesis|"
                      r"library|building|wrote |written)", re.I)

DESIGN = (EX / "thesis-1984.toml").read_text()


def design_text(**subs) -> str:
    text = DESIGN
    for old, new in subs.items():
        text = text.replace(old.replace("__", " = ").replace("_", "."), new)
    return text


# --------------------------------------------------------------------------- fixtures
def fixtures(tmp: Path) -> dict:
    f = {}

    def w(name, text, mode="w"):
        p = tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if mode == "wb":
            p.write_bytes(text)
        else:
            p.write_text(text)
        f[name.replace(".", "_").replace("-", "_").replace("/", "_")] = str(p)
        return str(p)

    # designs
    w("d_ok.toml", DESIGN)
    w("d_bigint.toml", DESIGN.replace("mass = 0.25", f"mass = {BIG}"))
    w("d_neg.toml", DESIGN.replace("mass = 0.25", "mass = -0.25"))
    w("d_zero_len.toml", DESIGN.replace("length = 1.5", "length = 0"))
    w("d_nan.toml", DESIGN.replace("mass = 0.25", "mass = nan"))
    w("d_inf.toml", DESIGN.replace("mass = 0.25", "mass = inf"))
    w("d_str.toml", DESIGN.replace("mass = 0.25", 'mass = "0.25"'))
    w("d_units_list.toml", DESIGN.replace('units = "ft-slug-s"', "units = []"))
    w("d_units_bad.toml", DESIGN.replace('units = "ft-slug-s"', 'units = "furlong"'))
    w("d_name_table.toml", DESIGN.replace('name = "thesis fig. 19"', "name = {a = 1}"))
    w("d_name_long.toml", DESIGN.replace('name = "thesis fig. 19"', 'name = "' + "é" * 100000 + '"'))
    w("d_unknown.toml", DESIGN + "\nbogus = 1\n")
    w("d_link_unknown.toml", DESIGN.replace("inertia = 0.1 ", "inertia = 0.1\nwat = 3 "))
    w("d_omega.toml", DESIGN.replace("omega = [0.0, 0.0, 0.0]", "omega = [1e300, 0, 0]"))
    w("d_omega_short.toml", DESIGN.replace("omega = [0.0, 0.0, 0.0]", "omega = [0.0]"))
    w("d_nolinks.toml", 'units = "ft-slug-s"\n')
    w("d_onelink.toml", 'units = "ft-slug-s"\n[[link]]\nlength = 1\nmass = 1\ninertia = 1\ncg = 0.5\n')
    w("d_deep.toml", "a = " + "[" * 1000 + "]" * 1000 + "\n")
    w("d_dotted.toml", "a" + ".a" * 20000 + " = 1\n")
    w("d_empty.toml", "")
    w("d_binary.toml", bytes(range(256)) * 20, "wb")
    w("d_dupkey.toml", DESIGN + '\nunits = "ft-slug-s"\n')
    w("d_cg_out.toml", DESIGN.replace("cg = 0.86", "cg = 5"))
    w("d_tmax0.toml", DESIGN.replace("cg = 0.86", "cg = 0.86\ntorque_max = 0"))
    w("d_tmax_bool.toml", DESIGN.replace("cg = 0.86", "cg = 0.86\ntorque_max = true"))
    w("d_tiny.toml", DESIGN.replace("mass = 0.25", "mass = 1e-300").replace("inertia = 0.1 ", "inertia = 1e-300 "))
    w("d_huge_len.toml", DESIGN.replace("length = 1.5", "length = 1e6").replace("cg = 0.86", "cg = 5e5"))
    w("d_bom.toml", "\ufeff" + DESIGN)
    w("d_web_str.toml", DESIGN.replace("speed = 0.0", 'speed = "fast"'))
    w("d_theta_huge.toml", DESIGN.replace("theta_deg = [0.0, 0.0, 0.0]", "theta_deg = [1e300, 0, 0]"))
    w("d_many_links.toml", 'units = "ft-slug-s"\n' + "[[link]]\nlength = 1\nmass = 1\ninertia = 1\ncg = 0.5\n" * 40)
    # paths
    w("p_ok.toml", 'type = "line"\nstart = [3.0, 0.0]\nend = [2.0, 0.5]\n')
    w("p_out_of_reach.toml", 'type = "line"\nstart = [30.0, 0.0]\nend = [20.0, 0.5]\n')
    w("p_zero_len.toml", 'type = "line"\nstart = [2.0, 0.0]\nend = [2.0, 0.0]\n')
    w("p_bigint.toml", f'type = "line"\nstart = [{BIG}, 0.0]\nend = [2.0, 0.5]\n')
    w("p_type_list.toml", 'type = ["ellipse"]\ncenter = [2.6, 0]\naxes = [0.5, 0.3]\n')
    w("p_type_bad.toml", 'type = "spiral"\n')
    w("p_notype.toml", 'start = [3.0, 0.0]\nend = [2.0, 0.5]\n')
    w("p_ell_zero.toml", 'type = "ellipse"\ncenter = [2.6, 0]\naxes = [0, 0]\n')
    w("p_ell_neg.toml", 'type = "ellipse"\ncenter = [2.6, 0]\naxes = [-0.5, 0.3]\n')
    w("p_circle_zero.toml", 'type = "circle"\ncenter = [2.6, 0]\nradius = 0\n')
    w("p_arc_zero_sweep.toml", 'type = "arc"\ncenter = [2.6, 0]\nradius = 0.3\nstart_deg = 0\nsweep_deg = 0\n')
    w("p_arc_huge_sweep.toml", 'type = "arc"\ncenter = [2.6, 0]\nradius = 0.3\nstart_deg = 0\nsweep_deg = 1e15\n')
    w("p_expr_range.toml", 'type = "expression"\nx = "2 + 0.3*cos(u)"\ny = "0.3*sin(u)"\nu_range = [0, 1e308]\n')
    w("p_expr_evil.toml", 'type = "expression"\nx = "__import__(\'os\').system(\'echo PWNED\')"\ny = "u"\nu_range = [0, 1]\n')
    w("p_expr_pow.toml", 'type = "expression"\nx = "9**9**9**9"\ny = "u"\nu_range = [0, 1]\n')
    w("p_expr_deep.toml", 'type = "expression"\nx = "' + "(" * 400 + "u" + ")" * 400 + '"\ny = "u"\nu_range = [0, 1]\n')
    w("p_expr_div0.toml", 'type = "expression"\nx = "1/(u-u)"\ny = "u"\nu_range = [0, 1]\n')
    w("p_expr_const.toml", 'type = "expression"\nx = "2"\ny = "0"\nu_range = [0, 1]\n')
    w("p_expr_empty_range.toml", 'type = "expression"\nx = "2+u"\ny = "0"\nu_range = [1, 1]\n')
    w("p_expr_rev_range.toml", 'type = "expression"\nx = "2+u"\ny = "0"\nu_range = [1, 0]\n')
    w("p_expr_sqrtneg.toml", 'type = "expression"\nx = "sqrt(u-5)"\ny = "0"\nu_range = [0, 1]\n')
    w("p_expr_exp.toml", 'type = "expression"\nx = "exp(exp(exp(u*10)))"\ny = "0"\nu_range = [0, 1]\n')
    w("p_svg_arc.toml", 'type = "svg"\nd = "M 0 0 A 1e308 1e308 0 0 1 1 1"\nscale = 0.01\noffset = [2, 0]\n')
    w("p_svg_zero_arc.toml", 'type = "svg"\nd = "M 0 0 A 0 0 0 0 1 10 10"\nscale = 0.01\noffset = [2, 0]\n')
    w("p_svg_zero_line.toml", 'type = "svg"\nd = "M 10 10 L 10 10"\nscale = 0.01\noffset = [2, 0]\n')
    w("p_svg_only_m.toml", 'type = "svg"\nd = "M 10 10"\nscale = 0.01\noffset = [2, 0]\n')
    w("p_svg_junk.toml", 'type = "svg"\nd = "Q Q Q 1e999 \\u0000"\nscale = 0.01\noffset = [2, 0]\n')
    w("p_svg_same_pt_arc.toml", 'type = "svg"\nd = "M 10 10 A 5 5 0 0 1 10 10"\nscale = 0.01\noffset = [2, 0]\n')
    w("p_svg_overlap.toml", 'type = "svg"\nd = "M 0 0 L 50 0 L 0 0 L 50 0"\nscale = 0.01\noffset = [2, 0]\n')
    w("p_svg_huge_scaled.toml", 'type = "svg"\nd = "M 0 0 L 1e308 0 L 1e308 1e308"\nscale = 0.01\n')
    w("p_expr_huge_out.toml", 'type = "expression"\nx = "u*1e300"\ny = "u"\nu_range = [0, 1]\n')
    w("p_svg_huge.toml", 'type = "svg"\nd = "M 0 0 L 1e300 1e300"\nscale = 1e300\noffset = [2, 0]\n')
    w("p_svg_scale0.toml", 'type = "svg"\nd = "M 0 0 L 50 0"\nscale = 0\noffset = [2, 0]\n')
    w("p_svg_samples.toml", 'type = "svg"\nd = "M 0 0 L 50 0 L 50 50"\ncurve = "spline"\nsamples = 1000000000\nscale = 0.01\noffset = [2, 0]\n')
    w("p_svg_long.toml", 'type = "svg"\nd = "M 0 0 ' + "l 0.001 0.001 " * 200000 + '"\nscale = 0.01\noffset = [2, 0]\n')
    w("drawing_bad.svg", "<svg><path d='M 0 0 L'/></svg>")
    w("drawing_xxe.svg", '<?xml version="1.0"?><!DOCTYPE s [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
      '<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L 1 &x;"/></svg>')
    w("drawing_bomb.svg", '<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "aaaaaaaaaa">' +
      "".join(f'<!ENTITY {chr(98 + i)} "' + f"&{chr(97 + i)};" * 10 + '">' for i in range(8)) +
      ']><svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L 1 1" id="&i;"/></svg>')
    w("drawing_nopath.svg", '<svg xmlns="http://www.w3.org/2000/svg"></svg>')
    w("drawing_empty.svg", "")
    w("p_svgfile_bad.toml", 'type = "svg"\nfile = "drawing_bad.svg"\n')
    w("p_svgfile_xxe.toml", 'type = "svg"\nfile = "drawing_xxe.svg"\n')
    w("p_svgfile_bomb.toml", 'type = "svg"\nfile = "drawing_bomb.svg"\n')
    w("p_svgfile_nopath.toml", 'type = "svg"\nfile = "drawing_nopath.svg"\n')
    w("p_svgfile_empty.toml", 'type = "svg"\nfile = "drawing_empty.svg"\n')
    w("p_svgfile_dev.toml", 'type = "svg"\nfile = "/dev/zero"\n')
    w("p_svgfile_dir.toml", 'type = "svg"\nfile = "."\n')
    w("p_svgfile_escape.toml", 'type = "svg"\nfile = "../../../../../../etc/passwd"\n')

    def dxf(entities: str) -> str:
        return "  0\nSECTION\n  2\nENTITIES\n" + entities + "  0\nENDSEC\n  0\nEOF\n"

    def line(x1, y1, x2, y2):
        return f"  0\nLINE\n  8\n0\n 10\n{x1}\n 20\n{y1}\n 30\n0\n 11\n{x2}\n 21\n{y2}\n 31\n0\n"

    def arc(cx, cy, r, a0, a1):
        return f"  0\nARC\n  8\n0\n 10\n{cx}\n 20\n{cy}\n 30\n0\n 40\n{r}\n 50\n{a0}\n 51\n{a1}\n"

    w("z_zero_line.dxf", dxf(line(100, 0, 100, 0)))
    w("z_zero_arc.dxf", dxf(arc(100, 0, 0, 0, 90)))
    w("z_overlap.dxf", dxf(line(0, 0, 100, 0) + line(0, 0, 100, 0) + line(100, 0, 0, 0)))
    w("z_huge.dxf", dxf(line(0, 0, 1e300, 1e300)))
    w("z_nan.dxf", dxf(line(0, 0, "nan", "inf")))
    w("z_bigint.dxf", dxf(line(0, 0, BIG, 0)))
    w("z_empty.dxf", dxf(""))
    w("z_junk.dxf", "\x00\x01garbage\nnot a dxf\n")
    w("z_text_only.dxf", dxf("  0\nTEXT\n  8\n0\n 10\n0\n 20\n0\n 40\n1\n  1\nhello\n"))
    w("z_gap.dxf", dxf(line(0, 0, 100, 0) + line(500, 500, 600, 500)))
    w("z_arc_same.dxf", dxf(arc(100, 0, 10, 30, 30)))
    w("z_trunc.dxf", dxf(line(0, 0, 100, 0))[:40])
    for n in ("zero_line", "zero_arc", "overlap", "huge", "nan", "bigint", "empty", "junk", "text_only",
              "gap", "arc_same", "trunc"):
        w(f"p_dxf_{n}.toml", f'type = "dxf"\nfile = "z_{n}.dxf"\nscale = 0.01\noffset = [2, 0]\nunits = "ft"\n')
    w("p_dxf_tol.toml", 'type = "dxf"\nfile = "z_gap.dxf"\nscale = 0.01\ntolerance = -1\n')
    w("p_dxf_layer.toml", 'type = "dxf"\nfile = "z_gap.dxf"\nlayer = ["a"]\n')
    # CSV / JSON points
    w("pts_long_field.csv", "x,y\n" + "1" * 200000 + ",0\n2,0\n")
    w("pts_nan.csv", "x,y\n2,0\nnan,0\n2.5,0.3\n")
    w("pts_one.csv", "x,y\n2,0\n")
    w("pts_dup.csv", "x,y\n2,0\n2,0\n2,0\n")
    w("pts_text.csv", "x,y\nfoo,bar\n")
    w("pts_bigint.csv", f"x,y\n2,0\n{BIG},0\n2.5,0.3\n")
    w("pts_empty.csv", "")
    w("pts_deep.json", "[" * 5000 + "]" * 5000)
    w("pts_obj.json", '{"a": 1}')
    w("pts_nan.json", "[[2, 0], [NaN, 0], [2.5, 0.3]]")
    for n in ("long_field", "nan", "one", "dup", "text", "bigint", "empty"):
        w(f"p_csv_{n}.toml", f'type = "csv"\nfile = "pts_{n}.csv"\n')
    for n in ("deep", "obj", "nan"):
        w(f"p_json_{n}.toml", f'type = "json"\nfile = "pts_{n}.json"\n')
    w("p_csv_dev.toml", 'type = "csv"\nfile = "/dev/urandom"\n')
    w("p_poly_1.toml", 'type = "polyline"\npoints = [[2, 0]]\n')
    w("p_poly_same.toml", 'type = "polyline"\npoints = [[2, 0], [2, 0], [2, 0]]\n')
    w("p_spline_same.toml", 'type = "spline"\npoints = [[2, 0], [2, 0], [2, 0], [2, 0]]\n')
    w("p_spline_back.toml", 'type = "spline"\npoints = [[2, 0], [2.5, 0], [2, 0], [2.5, 0]]\n')
    w("p_frame_bad.toml", 'type = "line"\nstart = [3.0, 0.0]\nend = [2.0, 0.5]\nframe = "moon"\n')
    w("p_composite_empty.toml", 'type = "composite"\nsegments = []\n')
    # torque tables
    w("tt_ok.csv", "t,T12,T23,T34\n0,1,1,1\n0.1,1,1,1\n0.2,1,1,1\n")
    w("tt_nan.csv", "t,T12,T23,T34\n0,1,1,1\n0.1,nan,1,1\n0.2,1,1,1\n")
    w("tt_inf.csv", "t,T12,T23,T34\n0,1,1,1\n0.1,1e308,1,1\n0.2,1,1,1\n")
    w("tt_back.csv", "t,T12,T23,T34\n0,1,1,1\n0.2,1,1,1\n0.1,1,1,1\n")
    w("tt_cols.csv", "t,T12\n0,1\n0.1,1\n")
    w("tt_one.csv", "t,T12,T23,T34\n0,1,1,1\n")
    w("tt_empty.csv", "")
    w("tt_long.csv", "t,T12,T23,T34\n0,1,1," + "1" * 200000 + "\n0.1,1,1,1\n")
    w("tt_span.csv", "t,T12,T23,T34\n0,1,1,1\n1e15,1,1,1\n")
    # scenarios (relative design resolved next to them)
    shutil.copy(EX / "pickplace-arm.toml", tmp / "pickplace-arm.toml")
    scen = (EX / "pickplace.toml").read_text()
    w("s_ok.toml", scen)
    w("s_bigint.toml", scen.replace("payload = 0.03", f"payload = {BIG}"))
    w("s_desc.toml", scen.replace('description = "thesis', 'description = {a = 1}\nxdescription = "thesis'))
    w("s_zero_torque.toml", scen.replace("torque_max = [20.0, 20.0, 20.0]", "torque_max = [0, 0, 0]"))
    w("s_unreach.toml", scen.replace("home = [2.5, 0.0]", "home = [25.0, 0.0]"))
    w("s_products0.toml", scen.replace("products = 10000", "products = 0"))
    w("s_products1e9.toml", scen.replace("products = 10000", "products = 1000000000"))
    w("s_rate0.toml", scen.replace("rate = 2.0", "rate = 0"))
    w("s_speed_neg.toml", scen.replace("speed = 1.0 ", "speed = -1.0 "))
    w("s_prob2.toml", scen.replace("reject_probability = 0.1", "reject_probability = 2"))
    w("s_seed_big.toml", scen.replace("seed = 1", "seed = 99999999999999999999"))
    w("s_design_dev.toml", scen.replace('design = "pickplace-arm.toml"', 'design = "/dev/zero"'))
    w("s_design_self.toml", scen.replace('design = "pickplace-arm.toml"', 'design = "s_design_self.toml"'))
    w("s_design_missing.toml", scen.replace('design = "pickplace-arm.toml"', 'design = "nope.toml"'))
    w("s_slow_empty.toml", scen.replace("slow_levels = [0.75, 0.5, 0.25, 0.0]", "slow_levels = []"))
    w("s_work_rev.toml", scen.replace("work_area = [-0.8, 0.8]", "work_area = [0.8, -0.8]"))
    w("s_dir.toml", scen.replace('direction = "+y"', 'direction = "sideways"'))
    w("s_jitter.toml", scen.replace("jitter = 0.3", "jitter = 5"))
    # studies
    shutil.copy(EX / "motors.toml", tmp / "motors.toml")
    (tmp / "paths").mkdir(exist_ok=True)
    shutil.copy(EX / "paths" / "ellipse.toml", tmp / "paths" / "ellipse.toml")
    shutil.copy(EX / "thesis-1984.toml", tmp / "thesis-1984.toml")
    study = (EX / "study.toml").read_text()
    w("st_ok_small.toml", study.replace("steps = 3", "steps = 2").replace('name = "fig19-ellipse"', 'name = "small"'))
    w("st_novars.toml", study[:study.index("[[variable]]")] + study[study.index("[constraints]"):])
    w("st_1e6.toml", study.replace("steps = 3", "steps = 1000000"))
    w("st_steps0.toml", study.replace("steps = 3", "steps = 0"))
    w("st_steps_neg.toml", study.replace("steps = 3", "steps = -3"))
    w("st_steps_big.toml", study.replace("steps = 3", f"steps = {BIG}"))
    w("st_minmax.toml", study.replace("min = 1.4", "min = 1.8"))
    w("st_nan.toml", study.replace("min = 1.4", "min = nan"))
    w("st_dupvar.toml", study.replace('name = "link[1].length"', 'name = "link[0].length"'))
    w("st_badvar.toml", study.replace('name = "link[0].length"', 'name = "link[99].length"'))
    w("st_badvar2.toml", study.replace('name = "link[0].length"', 'name = "__class__"'))
    w("st_badvar3.toml", study.replace('name = "link[0].length"', 'name = "link[-1].length"'))
    w("st_badvar4.toml", study.replace('name = "link[0].length"', 'name = "link[99999999999999999999999].length"'))
    w("st_choices_empty.toml", study.replace('choices = ["S-10", "M-20", "L-40"]', "choices = []"))
    w("st_choices_bad.toml", study.replace('choices = ["S-10", "M-20", "L-40"]', 'choices = ["NOPE"]'))
    w("st_obj_bad.toml", study.replace('objectives = ["vmax_tool", "moving_mass"]', 'objectives = ["happiness"]'))
    w("st_obj_empty.toml", study.replace('objectives = ["vmax_tool", "moving_mass"]', "objectives = []"))
    w("st_obj_type.toml", study.replace('objectives = ["vmax_tool", "moving_mass"]', "objectives = [[1]]"))
    w("st_name_bad.toml", study.replace('name = "fig19-ellipse"', 'name = "../../etc/x"'))
    w("st_name_long.toml", study.replace('name = "fig19-ellipse"', 'name = "' + "a" * 5000 + '"'))
    w("st_design_dev.toml", study.replace('design = "thesis-1984.toml"', 'design = "/dev/zero"'))
    w("st_design_missing.toml", study.replace('design = "thesis-1984.toml"', 'design = "none.toml"'))
    w("st_method_bad.toml", study.replace('kind = "grid"', 'kind = "magic"'))
    w("st_unknown.toml", study + "\nbogus = 1\n")
    w("st_select_bad.toml", study.replace('select = "vmax_tool"', 'select = "motor_cost"'))
    w("st_sobol_1e9.toml", study.replace('kind = "grid"\nsteps = 3', 'kind = "sobol"\nsamples = 1000000000'))
    w("st_sobol_0.toml", study.replace('kind = "grid"\nsteps = 3', 'kind = "sobol"\nsamples = 0'))
    w("st_nsga_big.toml", study.replace('kind = "grid"\nsteps = 3',
                                        'kind = "nsga2"\npopulation = 1000000000\ngenerations = 1000000000'))
    w("st_path_out.toml", study.replace('path = "paths/ellipse.toml"', 'path = "../../../../etc/passwd"'))
    w("st_job_tmax0.toml", study.replace("hold_deg = 0.0", "hold_deg = 0.0\ntorque_max = 0"))
    w("st_holds.toml", study.replace("hold_deg = 0.0", "hold_deg = [0, 0, 0, 0, 0]"))
    w("st_deep.toml", study + "\nz = " + "[" * 500 + "]" * 500 + "\n")
    w("st_empty.toml", "")
    w("st_values_empty.toml", study.replace("min = 1.4\nmax = 1.7", "values = []"))
    w("st_cat_missing.toml", study.replace('file = "motors.toml"', 'file = "nomotors.toml"'))
    w("st_free_nodes.toml", study.replace('hold_deg = 0.0', "hold_deg = 0.0\nfree_nodes = 1000000000"))
    w("st_samples.toml", study.replace('hold_deg = 0.0', "hold_deg = 0.0\nsamples = 1"))
    # reports
    w("r_obj.json", '{"a": 1}')
    w("r_nan.json", '{"t": [NaN], "v_max": Infinity}')
    w("r_list.json", "[1, 2, 3]")
    w("r_deep.json", '{"t": ' + "[" * 1000 + "]" * 1000 + "}")
    w("r_empty.json", "")
    w("r_binary.json", bytes(range(256)), "wb")
    w("r_t_only.json", '{"t": [0, 1, 2]}')
    w("r_t_str.json", '{"t": "abc", "v_max": "fast"}')
    w("r_vmax_str.json", '{"v_max": "fast"}')
    w("r_lap_neg.json", '{"lap_time": -1}')
    w("r_result_str.json", '{"result": "x"}')
    w("r_bigint.json", '{"v_max": ' + "9" * 5000 + "}")
    w("r_desired_bad.json", '{"t": [0, 1], "desired": {"x": [1], "y": "q"}}')
    w("r_desired_list.json", '{"t": [0, 1], "desired": [[1, 2], [3]]}')
    # misc
    fifo = tmp / "fifo"
    os.mkfifo(fifo)
    f["fifo"] = str(fifo)
    f["dir"] = str(tmp)
    f["tmp"] = str(tmp)
    return f


# --------------------------------------------------------------------------- cases
def cases(f: dict) -> list[tuple]:
    """(name, argv, expected exit codes or None, extra env or None)."""
    C = []

    def c(name, argv, expect=None, env=None):
        C.append((name, [str(a) for a in argv], expect, env))

    # ---- design files through simulate
    sim = ["simulate", None, "--fourier", X, "--t-end", "0.1", "--samples", "5", "--json"]
    for key in ("d_bigint", "d_neg", "d_zero_len", "d_nan", "d_inf", "d_str", "d_units_list", "d_units_bad",
                "d_name_table", "d_name_long", "d_unknown", "d_link_unknown", "d_omega", "d_omega_short",
                "d_nolinks", "d_onelink", "d_deep", "d_dotted", "d_empty", "d_binary", "d_dupkey", "d_cg_out",
                "d_tmax0", "d_tmax_bool", "d_web_str", "d_theta_huge", "d_many_links"):
        c(f"design {key}", [sim[0], f[f"{key}_toml"], *sim[2:]], {2})
    for key in ("d_ok", "d_tiny", "d_huge_len", "d_bom"):
        c(f"design {key}", [sim[0], f[f"{key}_toml"], *sim[2:]])
    for dev in ("/dev/zero", "/dev/urandom", "/dev/null", f["fifo"], f["dir"], "/nonexistent", ""):
        c(f"design file {dev or 'empty-name'}", [sim[0], dev, *sim[2:]], {2})
    # ---- simulate options
    c("simulate fourier 1e308", ["simulate", D, "--fourier", ",".join(["1e308"] * 12), "--json"], {2})
    c("simulate fourier 1e4", ["simulate", D, "--fourier", ",".join(["1e4"] * 12), "--t-end", "1", "--json"], {0, 1})
    c("simulate fourier 11 values", ["simulate", D, "--fourier", ",".join(["1"] * 11), "--json"], {2})
    c("simulate fourier 0 values", ["simulate", D, "--fourier", "", "--json"], {2})
    c("simulate fourier 30000 values", ["simulate", D, "--fourier", ",".join(["1"] * 30000), "--json"], {2})
    c("simulate t-end 0", ["simulate", D, "--fourier", X, "--t-end", "0", "--json"], {2})
    c("simulate t-end -1", ["simulate", D, "--fourier", X, "--t-end", "-1", "--json"], {2})
    c("simulate t-end 1e15", ["simulate", D, "--fourier", X, "--t-end", "1e15", "--json"], {1, 2})
    c("simulate t-end nan", ["simulate", D, "--fourier", X, "--t-end", "nan", "--json"], {2})
    c("simulate samples 0", ["simulate", D, "--fourier", X, "--samples", "0", "--json"], {2})
    c("simulate samples 1", ["simulate", D, "--fourier", X, "--samples", "1", "--json"], {2})
    c("simulate samples 1e9", ["simulate", D, "--fourier", X, "--samples", "1000000000", "--json"], {2})
    c("simulate samples 400 digits", ["simulate", D, "--fourier", X, "--samples", BIG, "--json"], {2})
    c("simulate rtol 0", ["simulate", D, "--fourier", X, "--rtol", "0", "--t-end", "0.1", "--json"], {0, 1, 2})
    c("simulate rtol 1e-300", ["simulate", D, "--fourier", X, "--rtol", "1e-300", "--atol", "1e-300", "--t-end",
                               "0.1", "--json"], {0, 1, 2})
    c("simulate rtol 10", ["simulate", D, "--fourier", X, "--rtol", "10", "--t-end", "0.1", "--json"], {0, 1, 2})
    c("simulate at reversed", ["simulate", D, "--fourier", X, "--at", "0.2,0.1", "--json"], {0, 2})
    c("simulate at negative", ["simulate", D, "--fourier", X, "--at", "-0.1,0.1", "--json"], {2})
    c("simulate at dup", ["simulate", D, "--fourier", X, "--at", "0.1,0.1", "--json"], {0, 2})
    c("simulate unicode value", ["simulate", D, "--fourier", "\u0661,\u0662", "--json"], {2})
    c("simulate dash value", ["simulate", D, "--fourier", "-1,-2,-3", "--t-end", "0.1", "--json"], {0, 1})
    c("simulate out dev", ["simulate", D, "--fourier", X, "--t-end", "0.1", "--out", "/dev/null"], {2})
    c("simulate out file", ["simulate", D, "--fourier", X, "--t-end", "0.1", "--out", D + "/x"], {2})
    for key in ("tt_nan", "tt_inf", "tt_back", "tt_cols", "tt_one", "tt_empty", "tt_long"):
        c(f"torque table {key}", ["simulate", D, "--torque-table", f[f"{key}_csv"], "--json"], {2})
    c("torque table span 1e15", ["simulate", D, "--torque-table", f["tt_span_csv"], "--json"], {1, 2})
    c("torque table ok", ["simulate", D, "--torque-table", f["tt_ok_csv"], "--samples", "5", "--json"], {0})
    for dev in ("/dev/zero", f["fifo"], f["dir"]):
        c(f"torque table {dev}", ["simulate", D, "--torque-table", dev, "--json"], {2})
    # ---- paths through maxspeed
    ms = ["maxspeed", D, "--path", None, "--torque-max", "20", "--samples", "101", "--json"]
    path_keys = [k for k in f if k.startswith("p_")]
    for key in path_keys:
        argv = list(ms)
        argv[3] = f[key]
        # degenerate-but-valid geometry (a zero-radius SVG arc is a line, overlaps are allowed) may
        # succeed: only the contract is checked, except for the valid path
        c(f"path {key[2:-5]}", argv, {0} if key == "p_ok_toml" else None)
    for dev in ("/dev/zero", f["fifo"], f["dir"]):
        c(f"path file {dev}", ["maxspeed", D, "--path", dev, "--torque-max", "20", "--json"], {2})
    # ---- maxspeed options
    c("maxspeed tmax 1e308", ["maxspeed", D, "--path", LINE, "--torque-max", "1e308", "--json"], {2})
    c("maxspeed tmax 1e15", ["maxspeed", D, "--path", LINE, "--torque-max", "1e15", "--json"], {0, 1})
    c("maxspeed tmax 0", ["maxspeed", D, "--path", LINE, "--torque-max", "0", "--json"], {2})
    c("maxspeed tmax -1", ["maxspeed", D, "--path", LINE, "--torque-max", "-1", "--json"], {2})
    c("maxspeed tmax 1e-300", ["maxspeed", D, "--path", LINE, "--torque-max", "1e-300", "--json"], {0, 1, 2})
    c("maxspeed tmax 2 values", ["maxspeed", D, "--path", LINE, "--torque-max", "1,2", "--json"], {2})
    c("maxspeed hold 5 values", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--hold-deg", "1,2,3,4,5",
                                 "--json"], {2})
    c("maxspeed hold 1e300", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--hold-deg", "1e300"], {2})
    c("maxspeed hold 1e15", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--hold-deg", "1e15",
                             "--json"], {0, 1, 2})
    c("maxspeed elbow 0", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--elbow", "0"], {2})
    c("maxspeed elbow 2", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--elbow", "2"], {2})
    c("maxspeed samples 0", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--samples", "0"], {2})
    c("maxspeed samples 1", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--samples", "1"], {2})
    c("maxspeed samples 1e9", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--samples", "1000000000"], {2})
    c("maxspeed terms 0", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--redundancy", "optimal",
                           "--terms", "0"], {2})
    c("maxspeed terms 1e9", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--redundancy", "optimal",
                             "--terms", "1000000000"], {2})
    c("maxspeed unreachable", ["maxspeed", D, "--path", f["p_out_of_reach_toml"], "--torque-max", "20", "--json"], {1, 2})
    c("maxspeed no torque", ["maxspeed", D, "--path", LINE, "--json"], {2})
    c("maxspeed design tmax 0", ["maxspeed", f["d_tmax0_toml"], "--path", LINE, "--json"], {2})
    # ---- plan (free11 owns cli/plan.py; probed anyway)
    c("plan speed 1e308", ["plan", D, "--path", LINE, "--speed", "1e308", "--json"], {2})
    c("plan speed 1e15", ["plan", D, "--path", LINE, "--speed", "1e15", "--json"], {0, 1})
    c("plan speed 0", ["plan", D, "--path", LINE, "--speed", "0", "--json"], {2})
    c("plan speed -1", ["plan", D, "--path", LINE, "--speed", "-1", "--json"], {2})
    c("plan speed nan", ["plan", D, "--path", LINE, "--speed", "nan", "--json"], {2})
    c("plan ramp huge", ["plan", D, "--path", LINE, "--speed", "1", "--ramp", "1e15", "--json"], {1, 2})
    c("plan ramp neg", ["plan", D, "--path", LINE, "--speed", "1", "--ramp", "-1", "--json"], {2})
    c("plan samples 1e9", ["plan", D, "--path", LINE, "--speed", "1", "--samples", "1000000000"], {2})
    c("plan samples 1", ["plan", D, "--path", LINE, "--speed", "1", "--samples", "1"], {2})
    c("plan motor junk", ["plan", D, "--path", LINE, "--speed", "1", "--motor", "a;b;c"], {2})
    c("plan motor neg", ["plan", D, "--path", LINE, "--speed", "1", "--motor", "-1,-1,-1"], {2})
    c("plan motor 1e308", ["plan", D, "--path", LINE, "--speed", "1", "--motor", "1e308,1e308,1e308", "--json"], {0, 1, 2})
    c("plan motor 4 triples", ["plan", D, "--path", LINE, "--speed", "1", "--motor", "1,1,1;1,1,1;1,1,1;1,1,1"], {2})
    c("plan to tmax 0", ["plan", D, "--path", LINE, "--time-optimal", "--torque-max", "0"], {2})
    c("plan to samples 1e9", ["plan", D, "--path", LINE, "--time-optimal", "--torque-max", "20", "--samples",
                              "1000000000"], {2})
    c("plan to unreachable", ["plan", D, "--path", f["p_out_of_reach_toml"], "--time-optimal", "--torque-max", "20"],
      {1, 2})
    c("plan band with speed", ["plan", D, "--path", LINE, "--speed", "1", "--band", "0.1"], {2})
    c("plan band neg", ["plan", D, "--path", LINE, "--min-time-free", "--torque-max", "20", "--band", "-1"], {2})
    c("plan band 1e15", ["plan", D, "--path", LINE, "--min-time-free", "--torque-max", "20", "--band", "1e15"], {1, 2})
    c("plan start with speed", ["plan", D, "--path", LINE, "--speed", "1", "--start", "web"], {0, 2})
    c("plan end periodic open path", ["plan", D, "--path", LINE, "--time-optimal", "--torque-max", "20", "--end",
                                      "periodic"], {1, 2})
    c("plan web start on still web", ["plan", D, "--path", LINE, "--time-optimal", "--torque-max", "20", "--start",
                                      "web", "--json"], {0, 1, 2})
    # ---- synthesize (synth12 owns cli/synthesize.py)
    c("synth starts 1e8", ["synthesize", D, "--path", ELL, "--starts", "100000000", "--json"], {2})
    c("synth starts -1", ["synthesize", D, "--path", ELL, "--starts", "-1", "--json"], {2})
    c("synth guess 1e308", ["synthesize", D, "--path", ELL, "--starts", "0", "--no-auto", "--guess",
                            ",".join(["1e308"] * 12), "--json"], {2})
    c("synth guess 1e6", ["synthesize", D, "--path", ELL, "--starts", "0", "--no-auto", "--guess",
                          ",".join(["1e6"] * 12), "--json"], {2})
    c("synth guess 1e4", ["synthesize", D, "--path", ELL, "--starts", "0", "--no-auto", "--segments", "20",
                          "--terms", "1", "--time-limit", "5", "--quiet", "--guess", ",".join(["1e4"] * 12),
                          "--json"], {0, 1})
    c("synth segments 0", ["synthesize", D, "--path", ELL, "--segments", "0"], {2})
    c("synth segments 1e9", ["synthesize", D, "--path", ELL, "--segments", "1000000000"], {2})
    c("synth terms 1e9", ["synthesize", D, "--path", ELL, "--terms", "1000000000"], {2})
    c("synth max-terms 1e9", ["synthesize", D, "--path", ELL, "--max-terms", "1000000000"], {2})
    c("synth t-max 0", ["synthesize", D, "--path", ELL, "--t-max", "0"], {2})
    c("synth time-limit -1", ["synthesize", D, "--path", ELL, "--time-limit", "-1"], {2})
    c("synth time-limit 1e15", ["synthesize", D, "--path", ELL, "--time-limit", "1e15", "--segments", "0"], {2})
    c("synth speed 0", ["synthesize", D, "--path", ELL, "--speed", "0"], {2})
    c("synth seed big", ["synthesize", D, "--path", ELL, "--seed", BIG], {2})
    c("synth seed neg", ["synthesize", D, "--path", ELL, "--seed", "-5", "--segments", "0"], {2})
    c("synth tmax 0", ["synthesize", D, "--path", ELL, "--torque-max", "0"], {2})
    c("synth out of reach", ["synthesize", D, "--path", f["p_out_of_reach_toml"], "--quiet", "--json"], {1, 2})
    # ---- playback
    pb = ["playback", D, "--path", str(EX / "paths" / "half-circle.toml"), "--speed", "1", "--samples", "41"]
    c("playback payload -1", pb + ["--payload", "-1"], {2})
    c("playback payload 1e15", pb + ["--payload", "1e15", "--json"], {0, 1, 2})
    c("playback inertia 0", pb + ["--inertia-scale", "0"], {2})
    c("playback noise 1e15", pb + ["--noise", "1e15", "--json"], {0, 1, 2})
    c("playback noise-dt 1e-300", pb + ["--noise-dt", "1e-300", "--json"], {0, 1, 2})
    c("playback noise-dt 0", pb + ["--noise-dt", "0"], {2})
    c("playback omega-n 0", pb + ["--omega-n", "0"], {2})
    c("playback omega-n 1e15", pb + ["--omega-n", "1e15", "--json"], {0, 1, 2})
    c("playback controllers bad", pb + ["--controllers", "open,magic"], {2})
    c("playback controllers empty", pb + ["--controllers", ""], {2})
    c("playback seed 400 digits", pb + ["--seed", BIG], {2})
    c("playback seed -1", pb + ["--seed", "-1"], {0, 2})
    c("playback samples 1e9", pb[:-2] + ["--samples", "1000000000"], {2})
    c("playback speed 1e15", pb[:5] + ["--speed", "1e15", "--json"], {0, 1, 2})
    c("playback tmax 0", pb + ["--torque-max", "0"], {2})
    c("playback hold list", pb + ["--hold-deg", "1,2"], {2})
    # ---- ik
    c("ik target far", ["ik", D, "--target", "100,0", "--json"], {2})  # unreachable: bad input (docs)
    c("ik target 1e308", ["ik", D, "--target", "1e308,0", "--json"], {2})
    c("ik target nan", ["ik", D, "--target", "nan,0", "--json"], {2})
    c("ik target 3 values", ["ik", D, "--target", "1,2,3"], {2})
    c("ik target origin", ["ik", D, "--target", "0,0", "--json"], {0, 1})
    c("ik tol 0", ["ik", D, "--target", "2,0", "--tol", "0", "--json"], {0, 1, 2})
    c("ik tol -1", ["ik", D, "--target", "2,0", "--tol", "-1"], {2})
    c("ik max-iter 1e9", ["ik", D, "--target", "2,0", "--max-iter", "1000000000"], {2})
    c("ik max-iter 0", ["ik", D, "--target", "2,0", "--max-iter", "0"], {2})
    c("ik guess 1e300", ["ik", D, "--target", "2,0", "--guess", "1e300,0"], {2})
    c("ik damped hold many", ["ik", D, "--target", "2,0", "--method", "damped", "--hold-deg", "1,2,3,4"], {2})
    c("ik elbow bad", ["ik", D, "--target", "2,0", "--method", "analytic", "--elbow", "sideways"], {2})
    c("ik elbow -1", ["ik", D, "--target", "2,0", "--method", "analytic", "--elbow", "-1", "--json"], {0})
    # ---- move
    mv = ["move", D, "--from", "2,-0.5", "--to", "2,0.5", "--torque-max", "20", "--starts", "2",
          "--intervals", "12", "--json"]
    c("move from unreachable", ["move", D, "--from", "20,0", "--to", "2,0.5", "--torque-max", "20"], {1, 2})
    c("move from 1e308", ["move", D, "--from", "1e308,0", "--to", "2,0.5", "--torque-max", "20"], {2})
    c("move from nan", ["move", D, "--from", "nan,0", "--to", "2,0.5", "--torque-max", "20"], {2})
    c("move same point", ["move", D, "--from", "2,0", "--to", "2,0", "--torque-max", "20", "--json"], {2})
    c("move tmax 0", ["move", D, "--from", "2,-0.5", "--to", "2,0.5", "--torque-max", "0"], {2})
    c("move tmax 1e15", mv[:6] + ["--torque-max", "1e15", "--starts", "2", "--intervals", "12", "--json"], {0, 1, 2})
    c("move tmax 1e-300", mv[:6] + ["--torque-max", "1e-300", "--starts", "2", "--intervals", "12", "--json"],
      {0, 1, 2})
    c("move tmax 4 values", mv[:6] + ["--torque-max", "1,2,3,4"], {2})
    c("move intervals 0", mv[:8] + ["--intervals", "0"], {2})
    c("move intervals 1e9", mv[:8] + ["--intervals", "1000000000"], {2})
    c("move starts 0", mv[:6] + ["--torque-max", "20", "--starts", "0"], {2})
    c("move starts 1e9", mv[:6] + ["--torque-max", "20", "--starts", "1000000000"], {2})
    c("move samples 1", mv + ["--samples", "1"], {2})
    c("move samples 1e9", mv + ["--samples", "1000000000"], {2})
    c("move tool-deg 1e15", mv + ["--tool-deg", "1e15"], {0, 1, 2})
    c("move jerk 0", mv + ["--jerk-max", "0"], {2})
    c("move jerk 1e-300", mv + ["--jerk-max", "1e-300"], {0, 1, 2})
    c("move jerk 1e15", mv + ["--jerk-max", "1e15"], {0, 1, 2})
    c("move torque-speed no speed_max", mv + ["--torque-speed", "linear"], {0, 1, 2})
    c("move dash from", ["move", D, "--from", "-2,-0.5", "--to", "2,0.5", "--torque-max", "20", "--starts", "2",
                         "--intervals", "12", "--json"], {0, 1, 2})
    c("move design 2 links", ["move", f["d_onelink_toml"], "--from", "1,0", "--to", "0,1"], {2})
    # ---- pickplace
    S = f["s_ok_toml"]
    for key in ("s_bigint", "s_desc", "s_zero_torque", "s_unreach", "s_products0", "s_products1e9", "s_rate0",
                "s_speed_neg", "s_prob2", "s_seed_big", "s_design_dev", "s_design_self", "s_design_missing",
                "s_slow_empty", "s_work_rev", "s_dir", "s_jitter"):
        c(f"scenario {key}", ["pickplace", f[f"{key}_toml"], "--products", "20", "--search-products", "0",
                              "--json"], {1, 2})
    for dev in ("/dev/zero", f["fifo"], f["dir"]):
        c(f"scenario file {dev}", ["pickplace", dev, "--json"], {2})
    pk = ["pickplace", S, "--search-products", "0"]
    c("pickplace products 0", pk + ["--products", "0"], {2})
    c("pickplace products 1e9", pk + ["--products", "1000000000"], {2})
    c("pickplace products -1", pk + ["--products", "-1"], {2})
    c("pickplace seed big", pk + ["--products", "5", "--seed", BIG], {2})
    c("pickplace prob 2", pk + ["--products", "5", "--reject-probability", "2"], {2})
    c("pickplace prob nan", pk + ["--products", "5", "--reject-probability", "nan"], {2})
    c("pickplace belt-accel 0", pk + ["--products", "5", "--belt-accel", "0"], {2})
    c("pickplace belt-speed 1e15", pk + ["--products", "5", "--belt-speed", "1e15", "--json"], {1, 2})
    c("pickplace belt-speed 1e-300", pk + ["--products", "5", "--belt-speed", "1e-300", "--json"], {0, 1, 2})
    c("pickplace search 1e9", ["pickplace", S, "--products", "5", "--search-products", "1000000000"], {2})
    c("pickplace workers 0", pk + ["--products", "5", "--moves", "library", "--workers", "0"], {2})
    c("pickplace workers 1e9", pk + ["--products", "5", "--moves", "library", "--workers", "1000000000"], {2})
    c("pickplace grid 0", pk + ["--products", "5", "--moves", "library", "--library-grid", "0,0"], {2})
    c("pickplace grid 1e9", pk + ["--products", "5", "--moves", "library", "--library-grid", "1000000000,5"], {2})
    c("pickplace grid 3 values", pk + ["--products", "5", "--moves", "library", "--library-grid", "1,2,3"], {2})
    c("pickplace cache-dir file", pk + ["--products", "5", "--moves", "library", "--cache-dir", D], {2})
    c("pickplace cache-dir dev", pk + ["--products", "5", "--moves", "library", "--cache-dir", "/dev/null"], {2})
    out = str(Path(f["tmp"]) / "sweep.csv")
    c("sweep 1e6 points", pk + ["--products", "5", "--sweep", "belt_speed=0.5:1:1000,reject_probability=0:0.1:1000",
                                "--out", out], {2})
    c("sweep 0 points", pk + ["--products", "5", "--sweep", "belt_speed=0.5:1:0", "--out", out], {2})
    c("sweep bad key", pk + ["--products", "5", "--sweep", "gravity=0:1:2", "--out", out], {2})
    c("sweep dup key", pk + ["--products", "5", "--sweep", "belt_speed=0.5:1:2,belt_speed=1:2:2", "--out", out], {2})
    c("sweep junk", pk + ["--products", "5", "--sweep", "::::", "--out", out], {2})
    c("sweep nan", pk + ["--products", "5", "--sweep", "belt_speed=nan:1:2", "--out", out], {2})
    c("sweep huge", pk + ["--products", "5", "--sweep", "belt_speed=1e308:1e308:2", "--out", out], {2})
    c("sweep bigint count", pk + ["--products", "5", "--sweep", f"belt_speed=0.5:1:{BIG}", "--out", out], {2})
    c("sweep neg speed", pk + ["--products", "5", "--sweep", "belt_speed=-1:1:2", "--out", out], {2})
    c("sweep prob 2", pk + ["--products", "5", "--sweep", "reject_probability=0:2:2", "--out", out], {2})
    c("sweep no out", pk + ["--products", "5", "--sweep", "belt_speed=0.5:1:2"], {0, 2})
    c("sweep out bad ext", pk + ["--products", "5", "--sweep", "belt_speed=0.5:1:2", "--out", out + ".xls"], {2})
    c("sweep out dir", pk + ["--products", "5", "--sweep", "belt_speed=0.5:1:2", "--out", f["dir"]], {2})
    c("sweep heatmap dev", pk + ["--products", "5", "--sweep", "belt_speed=0.5:1:2", "--out", out, "--heatmap",
                                 "/dev/null/x.png"], {2})
    c("sweep unicode", pk + ["--products", "5", "--sweep", "b\u00e9lt=1:2:2", "--out", out], {2})
    c("sweep long", pk + ["--products", "5", "--sweep", "belt_speed=" + "1" * 100000 + ":2:2", "--out", out], {2})
    c("sweep dash", pk + ["--products", "5", "--sweep", "-belt_speed=1:2:2", "--out", out], {2})
    # ---- study
    for key in ("st_novars", "st_1e6", "st_steps0", "st_steps_neg", "st_steps_big", "st_minmax", "st_nan",
                "st_dupvar", "st_badvar", "st_badvar2", "st_badvar3", "st_badvar4", "st_choices_empty",
                "st_choices_bad", "st_obj_bad", "st_obj_empty", "st_obj_type", "st_name_bad", "st_name_long",
                "st_design_dev", "st_design_missing", "st_method_bad", "st_unknown", "st_select_bad",
                "st_sobol_1e9", "st_sobol_0", "st_nsga_big", "st_path_out", "st_job_tmax0", "st_holds", "st_deep",
                "st_empty", "st_values_empty", "st_cat_missing", "st_free_nodes", "st_samples"):
        c(f"study {key[3:]}", ["study", f[f"{key}_toml"], "--workers", "1", "--store",
                               str(Path(f["tmp"]) / "st.db"), "--out", str(Path(f["tmp"]) / "st-out"),
                               "--no-report", "--json"], {2})
    for dev in ("/dev/zero", f["fifo"], f["dir"]):
        c(f"study file {dev}", ["study", dev, "--workers", "1", "--store", str(Path(f["tmp"]) / "st.db")], {2})
    c("study workers 0", ["study", str(EX / "study.toml"), "--workers", "0", "--store",
                          str(Path(f["tmp"]) / "st.db")], {2})
    c("study workers 1e9", ["study", str(EX / "study.toml"), "--workers", "1000000000", "--store",
                            str(Path(f["tmp"]) / "st.db")], {2})
    c("study scheduler junk", ["study", str(EX / "study.toml"), "--scheduler", "tcp://256.0.0.1:99999", "--store",
                               str(Path(f["tmp"]) / "st.db")], {2})
    c("study scheduler dash", ["study", str(EX / "study.toml"), "--scheduler", "-x", "--store",
                               str(Path(f["tmp"]) / "st.db")], {2})
    c("study store dev", ["study", str(EX / "study.toml"), "--store", "/dev/null"], {2})
    c("study store dir", ["study", str(EX / "study.toml"), "--store", f["dir"]], {2})
    c("study out file", ["study", str(EX / "study.toml"), "--workers", "1", "--out", D,
                         "--store", str(Path(f["tmp"]) / "st.db")], {2})
    # ---- export
    c("export urdf ok", ["export", D, "--format", "urdf"], {0})
    c("export name xml", ["export", D, "--format", "urdf", "--name", '"/><evil a="'], {0, 2})
    c("export name long", ["export", D, "--format", "urdf", "--name", "x" * 100000], {0, 2})
    c("export name empty", ["export", D, "--format", "urdf", "--name", ""], {2})
    c("export name dash", ["export", D, "--format", "urdf", "--name", "-x"], {0, 2})
    c("export name control", ["export", D, "--format", "urdf", "--name", "a\x01b"], {2})
    c("export out dev full", ["export", D, "--format", "urdf", "--out", "/dev/full"], {2})
    c("export out dir", ["export", D, "--format", "urdf", "--out", f["dir"]], {2})
    c("export out missing dir", ["export", D, "--format", "urdf", "--out", "/nonexistent/x.urdf"], {2})
    c("export format bad", ["export", D, "--format", "sdf"], {2})
    c("export tiny design", ["export", f["d_tiny_toml"], "--format", "urdf"], {0, 2})
    c("export huge design", ["export", f["d_huge_len_toml"], "--format", "urdf"], {0, 2})
    c("export bad design", ["export", f["d_bigint_toml"], "--format", "urdf"], {2})
    # ---- runs
    store = str(Path(f["tmp"]) / "runs.db")
    c("runs show huge id", ["runs", "--store", store, "show", "99999999999999999999"], {2})
    c("runs show 0", ["runs", "--store", store, "show", "0"], {2})
    c("runs show -1", ["runs", "--store", store, "show", "-1"], {2})
    c("runs show text", ["runs", "--store", store, "show", "abc"], {2})
    c("runs show missing", ["runs", "--store", store, "show", "12345"], {1, 2})
    c("runs list limit 0", ["runs", "--store", store, "list", "--limit", "0"], {0, 2})
    c("runs list limit 1e30", ["runs", "--store", store, "list", "--limit", "1" + "0" * 30], {2})
    c("runs list status bad", ["runs", "--store", store, "list", "--status", "weird"], {0, 2})
    c("runs list kind unicode", ["runs", "--store", store, "list", "--kind", "\u00e9" * 1000, "--json"], {0, 2})
    c("runs compare one", ["runs", "--store", store, "compare", "1"], {1, 2})
    c("runs compare huge", ["runs", "--store", store, "compare", "1", BIG], {2})
    c("runs export huge", ["runs", "--store", store, "export", BIG], {2})
    c("runs export missing", ["runs", "--store", store, "export", "7", "--out", str(Path(f["tmp"]) / "ex")], {1, 2})
    c("runs store dev", ["runs", "--store", "/dev/zero", "list"], {2})
    c("runs store dir", ["runs", "--store", f["dir"], "list"], {2})
    c("runs store fifo", ["runs", "--store", f["fifo"], "list"], {2})
    c("runs store junk", ["runs", "--store", f["d_binary_toml"], "list"], {2})
    c("runs store design", ["runs", "--store", D, "list"], {2})
    # ---- report
    for key in ("r_obj", "r_nan", "r_list", "r_deep", "r_empty", "r_binary", "r_bigint"):
        c(f"report {key[2:]}", ["report", f[f"{key}_json"], "--out", str(Path(f["tmp"]) / "rep"),
                                "--no-animation", "--json"], {1, 2})
    # robopt's keys holding odd values: reported with what can be drawn (tests/test_report.py,
    # test_odd_result_files_report_without_traceback), so only the contract is checked
    for key in ("r_t_str", "r_vmax_str", "r_lap_neg", "r_result_str", "r_desired_bad", "r_desired_list", "r_t_only"):
        c(f"report {key[2:]}", ["report", f[f"{key}_json"], "--out", str(Path(f["tmp"]) / "rep"),
                                "--no-animation", "--json"], None)
    c("report huge id", ["report", BIG, "--store", store], {2})
    c("report id 0", ["report", "0", "--store", store], {2})
    c("report frames 0", ["report", "1", "--store", store, "--frames", "0"], {2})
    c("report frames 1e9", ["report", "1", "--store", store, "--frames", "1000000000"], {2})
    c("report fps 0", ["report", "1", "--store", store, "--fps", "0"], {2})
    c("report fps 1e15", ["report", "1", "--store", store, "--fps", "1e15"], {2})
    c("report dev", ["report", "/dev/zero"], {2})
    c("report dir", ["report", f["dir"]], {2})
    # ---- demo / serve
    c("demo segments 0", ["demo", "--segments", "0", "--out", str(Path(f["tmp"]) / "demo")], {2})
    c("demo segments 1e9", ["demo", "--segments", "1000000000", "--out", str(Path(f["tmp"]) / "demo")], {2})
    c("demo design dev", ["demo", "--design", "/dev/zero", "--out", str(Path(f["tmp"]) / "demo")], {2})
    c("demo path bad", ["demo", "--path", f["p_type_list_toml"], "--out", str(Path(f["tmp"]) / "demo")], {2})
    c("demo out file", ["demo", "--out", D + "/x"], {2})
    c("serve port 0", ["serve", "--port", "-1"], {2})
    c("serve port big", ["serve", "--port", "99999999"], {2})
    c("serve workers 0", ["serve", "--workers", "0"], {2})
    c("serve workers 1e9", ["serve", "--workers", "1000000000"], {2})
    c("serve queue -1", ["serve", "--queue", "-1"], {2})
    c("serve host junk", ["serve", "--host", "not a host!", "--port", "1"], {2})
    c("serve store dev", ["serve", "--store", "/dev/zero", "--port", "1"], {2})
    # ---- argparse
    c("no command", [], {2})
    c("unknown command", ["frobnicate"], {2})
    c("missing design", ["simulate"], {2})
    c("unknown option", ["simulate", D, "--fourier", X, "--bogus"], {2})
    c("store env bad", ["simulate", D, "--fourier", X, "--t-end", "0.1", "--samples", "3"], {0, 2},
      {"ROBOPT_STORE": "/dev/zero"})
    c("store timeout env bad", ["simulate", D, "--fourier", X, "--t-end", "0.1", "--samples", "3", "--store",
                                store], {2}, {"ROBOPT_STORE_TIMEOUT": "1e400"})
    # read where an IPOPT solve is built (move, plan --min-time-free, ...; plan --time-optimal has none)
    c("solve seconds env bad", ["move", D, "--from", "2,-0.5", "--to", "2,0.5", "--torque-max", "20", "--starts",
                                "1", "--intervals", "10"], {2}, {"ROBOPT_SOLVE_SECONDS": "nan"})
    return C


# --------------------------------------------------------------------------- checks
def verdict(code, out, err, expect, json_out):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    if code is None:
        return "timeout (hang)"
    if code not in (0, 1, 2, 130):
        return f"exit {code}"
    if "Traceback" in err:
        tail = lines[-1] if lines else ""
        return f"traceback: {tail[:110]}"
    if code != 0:
        msgs = [ln for ln in lines if not PROGRESS.match(ln)]
        if len(msgs) != 1:
            return f"{len(msgs)} message lines: {' | '.join(m[:60] for m in msgs[:3])}"
        if len(msgs[0]) > 2000:
            return f"message of {len(msgs[0])} characters"
    if code == 0 and json_out:
        try:
            data = json.loads(out, parse_constant=lambda n: (_ for _ in ()).throw(ValueError(n)))
        except ValueError as exc:
            return f"stdout not finite JSON ({str(exc)[:60]})"
        if not isinstance(data, dict):
            return "stdout JSON not an object"
    if expect is not None and code not in expect:
        return f"exit {code}, expected {sorted(expect)}: {(lines[-1] if lines else '')[:100]}"
    return "ok"


def run_case(argv, env, cwd):
    e = dict(os.environ)
    e.pop("ROBOPT_STORE", None)
    e.update(env or {})
    e.setdefault("ROBOPT_STORE_TIMEOUT", "5")
    t0 = time.monotonic()
    p = subprocess.Popen(ROBOPT + argv, cwd=cwd, env=e, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, start_new_session=True)
    try:
        out, err = p.communicate(timeout=TIMEOUT)
        code = p.returncode
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        code = None
    return code, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), time.monotonic() - t0


def study_kill_resume(tmp: Path) -> list[tuple[str, str]]:
    """A small study killed with SIGKILL mid-run, then --resume: it finishes and keeps every evaluation."""
    rows = []
    spec = tmp / "st_ok_small.toml"
    store = tmp / "kill.db"
    outdir = tmp / "kill-out"
    argv = ["study", str(spec), "--workers", "1", "--store", str(store), "--out", str(outdir), "--no-report",
            "--json"]
    e = dict(os.environ)
    e.pop("ROBOPT_STORE", None)
    p = subprocess.Popen(ROBOPT + argv, cwd=tmp, env=e, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         start_new_session=True)
    log_dir = Path(str(store) + ".studies")
    t0 = time.monotonic()
    killed_at = None
    while time.monotonic() - t0 < 120 and p.poll() is None:
        logs = list(log_dir.glob("**/*")) if log_dir.exists() else []
        sizes = [x.stat().st_size for x in logs if x.is_file()]
        if sizes and max(sizes) > 200:  # some evaluations logged
            killed_at = time.monotonic() - t0
            os.killpg(p.pid, signal.SIGKILL)
            break
        time.sleep(0.5)
    p.communicate()
    if killed_at is None:
        rows.append(("study kill -9 mid-run", "FAIL: the study finished or logged nothing before the kill"))
        return rows
    rows.append(("study kill -9 mid-run", f"ok (killed after {killed_at:.1f} s)"))
    code, out, err, dt = run_case(argv + ["--resume"], None, tmp)
    v = verdict(code, out, err, {0, 1}, True)
    if v == "ok":
        data = json.loads(out)
        n = data.get("evaluated") or data.get("evaluations") or data.get("n_evaluations")
        v = f"ok ({dt:.0f} s; {n} evaluations)"
    rows.append(("study --resume after kill -9", v))
    return rows


def store_cases(tmp: Path) -> list[tuple[str, str]]:
    """Runs of every kind recorded in one store, then hostile use of that store: report and
    export of each run, compare across kinds, exports onto files, a damaged and a read-only store
    (the computed result must still be kept: docs/limits.md)."""
    rows = []
    store = tmp / "kinds.db"
    runs = [
        ("simulate", ["simulate", D, "--fourier", X, "--t-end", "0.2", "--samples", "11"]),
        ("maxspeed", ["maxspeed", D, "--path", LINE, "--torque-max", "20", "--samples", "101"]),
        ("plan speed", ["plan", D, "--path", LINE, "--speed", "1", "--samples", "101"]),
        ("plan time-optimal", ["plan", D, "--path", LINE, "--time-optimal", "--torque-max", "20", "--samples", "100"]),
        ("playback", ["playback", D, "--path", str(EX / "paths" / "half-circle.toml"), "--speed", "1",
                      "--samples", "21", "--controllers", "open"]),
        ("pickplace", ["pickplace", str(EX / "pickplace.toml"), "--products", "20", "--search-products", "0"]),
    ]

    def row(name, argv, expect, env=None):
        code, out, err, dt = run_case(argv, env, tmp)
        v = verdict(code, out, err, expect, "--json" in argv)
        rows.append((name, v if v != "ok" else f"ok ({dt:.1f} s, exit {code})"))
        return code, out, err

    for name, argv in runs:
        row(f"store: record {name}", argv + ["--store", str(store)], {0, 1})
    code, out, err = row("store: runs list", ["runs", "--store", str(store), "list", "--json"], {0})
    ids = []
    if code == 0:
        data = json.loads(out)
        ids = [r["id"] for r in (data.get("runs", data) if isinstance(data, dict) else data)]
    for i in ids:
        row(f"store: report run {i}", ["report", str(i), "--store", str(store), "--out", str(tmp / f"rep{i}"),
                                       "--no-animation", "--json"], {0})
        row(f"store: runs export {i} onto a file", ["runs", "--store", str(store), "export", str(i), "--out", D],
            {2})
    if ids:
        row("store: compare every kind", ["runs", "--store", str(store), "compare", *map(str, ids), "--json"], {0})
    bad = tmp / "damaged.db"
    bad.write_bytes(store.read_bytes()[:4096] + b"\x00garbage" * 100)
    code, out, err = row("store: damaged, simulate keeps the result",
                         ["simulate", D, "--fourier", X, "--t-end", "0.1", "--samples", "5", "--store", str(bad)], {2})
    kept = re.search(r"(robopt-unsaved-\S+?\.json)", err)
    rows.append(("store: damaged, result file named and written",
                 "ok" if kept and (tmp / kept.group(1)).exists() else f"FAIL: {err.strip()[:100]}"))
    ro = tmp / "ro.db"
    ro.write_bytes(store.read_bytes())
    os.chmod(ro, 0o444)
    if os.geteuid() != 0:  # root writes a read-only file anyway
        row("store: read-only, simulate keeps the result",
            ["simulate", D, "--fourier", X, "--t-end", "0.1", "--samples", "5", "--store", str(ro)], {2})
    row("store: damaged, runs list", ["runs", "--store", str(bad), "list"], {2})
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", default="", help="only cases whose name contains this")
    ap.add_argument("--slow", action="store_true", help="also the study kill -9 / --resume case")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="cases run at once (default 2)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch folder")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="robopt-probe-"))
    f = fixtures(tmp)
    todo = [cs for cs in cases(f) if args.k in cs[0]]
    fails = 0
    print(f"{'case':44s} {'exit':>4s} {'s':>5s}  outcome")
    from concurrent.futures import ThreadPoolExecutor
    pool = ThreadPoolExecutor(max_workers=args.jobs)
    futures = [pool.submit(run_case, argv, env, tmp) for name, argv, expect, env in todo]
    for (name, argv, expect, env), fut in zip(todo, futures):
        code, out, err, dt = fut.result()
        v = verdict(code, out, err, expect, "--json" in argv)
        fails += v != "ok"
        last = [ln for ln in err.splitlines() if ln.strip()]
        note = "" if v != "ok" else (last[-1][:90] if last and code else "")
        print(f"{name[:44]:44s} {str(code):>4s} {dt:5.1f}  {'ok' if v == 'ok' else 'FAIL ' + v}  {note}",
              flush=True)
    extra = store_cases(tmp) if not args.k or "store" in args.k else []
    if args.slow:
        extra += study_kill_resume(tmp)
    for name, v in extra:
        fails += not v.startswith("ok")
        print(f"{name[:44]:44s} {'':>4s} {'':>5s}  {v}", flush=True)
    print(f"\n{len(todo) + len(extra)} cases, {fails} failed")
    if args.keep:
        print("scratch:", tmp)
    else:
        shutil.rmtree(tmp, ignore_errors=True)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
