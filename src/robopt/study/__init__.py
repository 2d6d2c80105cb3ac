"""Design studies: sweep or optimise an arm and its motors for a job (docs/studies.md).

    from robopt.study import load_study, run_study
    study = load_study("examples/study.toml")
    result = run_study(study, store_path="robopt.db", workers=2, out_dir="results/study")
    result.summary()["pareto"]

Evaluations run on Dask (an embedded LocalCluster by default, or an existing
scheduler); each is a pure function of the design and the job
(:func:`robopt.study.evaluate.evaluate`).  No CLI, web or plotting imports.
"""

from .designs import build_design
from .evaluate import evaluate
from .methods import fixed_points, pareto_indices, point_key
from .runner import (EvaluationLog, StudyResult, log_path, make_client, make_task, run_study,
                     table_rows)
from .spec import METHODS, OBJECTIVES, MotorSpec, Study, Variable, load_study, study_from_dict

__all__ = [
    "load_study", "study_from_dict", "Study", "Variable", "MotorSpec", "OBJECTIVES", "METHODS",
    "build_design", "evaluate", "fixed_points", "pareto_indices", "point_key", "run_study",
    "StudyResult", "EvaluationLog", "log_path", "make_client", "make_task", "table_rows",
]
