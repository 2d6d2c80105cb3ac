"""robopt export: a design in another format (URDF) for ROS/MoveIt, Pinocchio and URDF tools.

URDF is SI: an ft-slug-s design is converted; joint angles are relative
(URDF) where robopt's are absolute.  Exit 0 ok, 2 bad input.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..model import load_arm
from ..validate import string

NAME = "export"
HELP = ("Export a design: --format urdf (SI units, relative joint angles, efforts = motor "
        "torques T12, T23, ...; see docs/studies.md#urdf-export).")
EXAMPLE = "robopt export examples/thesis-1984.toml --format urdf --out arm.urdf"


def register(p):
    p.add_argument("design", help="design file (TOML, see docs/design-file.md)")
    p.add_argument("--format", default="urdf", choices=("urdf",), help="output format (urdf)")
    p.add_argument("--out", metavar="FILE", help="write to FILE (default: stdout)")
    p.add_argument("--name", help="robot name in the URDF (default: the design's name)")


def run(args) -> int:
    from ..urdf import urdf_string
    arm = load_arm(args.design)
    if args.name is not None:  # non-empty, at most 200 characters, no control characters (XML)
        string(args.name, "--name", "command line", max_len=200, empty=False)
    text = urdf_string(arm, name=args.name)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"robopt export: wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
