"""Design studies from the page (issue #14 item 3, issue #15 item 4): a study file's text run
as a web job with ``robopt.study.run_study`` — progress per evaluation, cancel, the Pareto
front and the chosen (best) design written back into the store for the design form.

No files from the client: the study's ``design`` is the design on screen, every ``[job]``'s
``path`` is the desired path on screen (written by the server to a private temporary folder,
as the pick & place scenario's design is), ``[catalogue] file`` may only name the bundled
example catalogue ``motors.toml`` (else give the motors inline as ``[[motor]]`` tables), and a
``[pickplace]`` scenario file is refused (run such a study with ``robopt study``).

In the job's worker process the study runs on an embedded Dask cluster of threads
(``distributed.LocalCluster(processes=False)``: the worker process is already the isolation,
and a daemonic job process may not start processes of its own), ``workers`` threads.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import tomli_w

from ..errors import InputError
from ..files import parse_toml
from ..model import arm_to_dict
from ..paths import path_from_dict
from .runs import EXAMPLES, build_arm, build_path

STUDY_TEXT_MAX = 200_000  # characters of a study file's text
BUNDLED_CATALOGUES = ("motors.toml",)


def _toml(data: dict) -> str:
    from ..store import plain
    return tomli_w.dumps(plain(data))


def prepare(text: str, design: dict, path: dict | None, folder: Path) -> dict:
    """The study's tables with the design, paths and catalogue resolved to files in ``folder``
    (the design and path dicts are validated first).  InputError names the field."""
    if not isinstance(text, str) or not text.strip():
        raise InputError("study", text, "is required: the study file's text (docs/studies.md)", "request")
    if len(text) > STUDY_TEXT_MAX:
        raise InputError("study", f"{len(text)} characters", f"at most {STUDY_TEXT_MAX} characters", "request")
    try:
        data = parse_toml(text, "study")
    except InputError as exc:   # the field is the request's: the study text
        raise InputError("study", exc.value, f"must be valid TOML ({exc.value})", "request") from None
    if not isinstance(data, dict):
        raise InputError("study", type(data).__name__, "must be a TOML document", "study")
    arm = build_arm(design)
    (folder / "design.toml").write_text(_toml(arm_to_dict(arm)), encoding="utf-8")
    data["design"] = "design.toml"
    if "pickplace" in data:
        raise InputError("pickplace", data["pickplace"], "a study with a [pickplace] scenario runs with "
                         "'robopt study' (the web app reads no scenario files)", "study")
    cat = data.get("catalogue")
    if isinstance(cat, dict) and "file" in cat:
        if cat["file"] not in BUNDLED_CATALOGUES:
            raise InputError("catalogue.file", cat["file"], "the web app reads only the bundled "
                             f"{', '.join(BUNDLED_CATALOGUES)}; give other motors inline as [[motor]] tables",
                             "study")
        (folder / cat["file"]).write_text((EXAMPLES / cat["file"]).read_text(encoding="utf-8"), encoding="utf-8")
    jobs = data.get("job")
    if jobs is not None:
        if path is None:
            raise InputError("path", None, "is required: the study's [job] runs on the desired path "
                             "on screen", "request")
        p = build_path(path)
        pd = p.to_dict()
        path_from_dict(pd, source="path", allow_files=False)
        (folder / "path.toml").write_text(_toml(pd), encoding="utf-8")
        for job in (jobs if isinstance(jobs, list) else [jobs]):
            if isinstance(job, dict):
                job["path"] = "path.toml"
    out = data.get("output")
    if isinstance(out, dict):
        out.pop("dir", None)  # the server chooses the folder
    return data


def load(text: str, design: dict, path: dict | None, folder: Path):
    """The validated :class:`robopt.study.spec.Study` of a web study."""
    from ..study.spec import study_from_dict
    return study_from_dict(prepare(text, design, path, folder), "study", base_dir=folder)


def check(text: str, design: dict, path: dict | None):
    """Validate at submission (422 at the door): the Study, built in a throw-away folder."""
    with tempfile.TemporaryDirectory(prefix="robopt-web-study-") as tmp:
        st = load(text, design, path, Path(tmp))
    return st


def best_design_name(study_name: str, run_id: int) -> str:
    """The store name under which a web study's chosen design is saved."""
    return f"{study_name} best (run {run_id})"


def run_study_job(job, store_path: str, design: dict, target: dict, params: dict, names: dict):
    """The job: run the study (progress: one point per evaluation; ``job.report`` raises when
    cancelled, which ``run_study`` records as a failed study run), save the best design."""
    from distributed import Client, LocalCluster

    from ..model import read_toml
    from ..store import Store
    from ..study import run_study
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="robopt-web-study-") as tmp:
        folder = Path(tmp)
        study = load(target["text"], design, target.get("path"), folder)
        workers = int(params.get("workers", 1))
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=False,
                               dashboard_address=None)  # in-process (inproc://) transport only
        client = Client(cluster)
        state = {"n": 0}

        def progress(done, total, rec):
            state["n"] += 1
            obj = (rec.get("objectives") or {}).get(study.objectives[0])
            job.report(state["n"], float("nan") if obj is None else float(obj), time.perf_counter() - t0,
                       f"design {done} of {total}: {rec.get('status')}")

        try:
            res = run_study(study, store_path=store_path, client=client, out_dir=folder / "out",
                            progress=progress)
        finally:
            client.close()
            cluster.close()
        summary = res.summary()
        best_id = None
        best_file = res.files.get("best_design")
        if best_file:
            data = read_toml(best_file)
            build_arm(data, "best.toml")
            with Store(store_path) as store:
                best_id = store.save_design(best_design_name(study.name, res.run_id), data)
    out = {k: summary[k] for k in ("study", "evaluated", "failed", "infeasible", "best", "objectives")}
    out.update({"pareto": len(res.pareto), "best_design_id": best_id,
                "best_design_name": best_design_name(study.name, res.run_id) if best_id else None})
    return res.run_id, out
