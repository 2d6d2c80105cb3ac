"""Run every benchmark in bench/ (figures recorded in docs/benchmarks.md)."""

import importlib.util
import pathlib
import sys

here = pathlib.Path(__file__).parent
for path in sorted(here.glob("bench_*.py")):
    print(f"== {path.name}")
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main()
    sys.stdout.flush()
