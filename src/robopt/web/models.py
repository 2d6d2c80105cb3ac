"""Request bodies of the JSON API (pydantic): shapes and ranges checked at the door.

Every job parameter is checked here, at submission (422 naming the field),
never at run time: numbers are finite (``allow_inf_nan=False``), booleans are
not numbers and strings are not numbers (``strict=True``), counts have caps,
ids are database integers (1 to 2^63 - 1).  The physics of each field (a link's
cg on the link, a path's expressions, ...) and the checks that need the design
(``torque_max``/``hold_deg`` lengths, a guess's size) are validated by the
package itself (arm_from_dict, path_from_dict, ...) in ``app._resolve`` before
the job is queued; their InputError is returned as 422
{"field", "value", "allowed", "message"}.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field

Name = Field(default=None, max_length=200, pattern=r"^[^\x00-\x1f]*$")
ID_MAX = 2**63 - 1          # SQLite's INTEGER range: larger ids are refused (422), never a 500
GUESS_MAX = 1e3             # |value| of a synthesis guess (torque amplitudes, frequencies); thesis: 10, 5
TORQUE_MAX = 1e6            # a motor's torque bound (design units, lb·ft or N·m)
SPEED_MAX = 1e3             # a constant tool speed (ft/s or m/s)
Id = Annotated[int, Field(ge=1, le=ID_MAX)]
Positive = Annotated[float, Field(gt=0, le=TORQUE_MAX)]
Degrees = Annotated[float, Field(ge=-3600, le=3600)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class StrictParams(Strict):
    """Job parameters: no coercion (``true`` is not 1.0, "3" is not 3)."""
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class DesignBody(Strict):
    design: dict[str, Any]
    name: Optional[str] = Name


class PathBody(Strict):
    path: dict[str, Any]
    name: Optional[str] = Name
    samples: int = Field(default=201, ge=2, le=5000)


class ScenarioBody(Strict):
    """A pick & place scenario's tables (docs/pickplace.md, without ``design``) and, to check it
    against, the design it will run with (default: the example pick & place arm)."""
    scenario: dict[str, Any]
    design: Optional[dict[str, Any]] = None
    name: Optional[str] = Name


class NameBody(Strict):
    """A saved name (rename, duplicate, delete); ``new_name`` for rename and duplicate."""
    name: str = Field(min_length=1, max_length=200, pattern=r"^[^\x00-\x1f]*$")
    new_name: Optional[str] = Field(default=None, min_length=1, max_length=200, pattern=r"^[^\x00-\x1f]*$")


class ConvertBody(Strict):
    design: dict[str, Any]
    units: Literal["ft-slug-s", "m-kg-s"]


class CompareBody(Strict):
    ids: list[Annotated[int, Field(ge=1, le=ID_MAX, strict=True)]] = Field(min_length=2, max_length=8)


class ImportBody(Strict):
    format: Literal["csv", "svg", "json"]
    text: str = Field(max_length=1_000_000)
    scale: float = Field(default=1.0, gt=0, le=1e6)
    offset: tuple[float, float] = (0.0, 0.0)
    curve: Literal["spline", "polyline"] = "spline"
    name: Optional[str] = Name


class SynthesisParams(StrictParams):
    segments: int = Field(default=20, ge=2, le=100)
    terms: Optional[int] = Field(default=None, ge=1, le=4)  # None: automatic order K = 1..6 (issue #12)
    guess: Union[Literal["thesis", "auto"],
                 Annotated[list[Annotated[float, Field(ge=-GUESS_MAX, le=GUESS_MAX)]],
                           Field(min_length=1, max_length=12 * 13)]] = "thesis"
    starts: int = Field(default=3, ge=0, le=10)
    seed: int = Field(default=0, ge=0, le=2**31)
    speed: Optional[float] = Field(default=None, gt=0, le=SPEED_MAX)
    torque_max: Optional[Annotated[list[Positive], Field(min_length=1, max_length=12)]] = None
    end_exact: bool = False
    polish: bool = False


TorqueMax = Optional[Union[Positive, Annotated[list[Positive], Field(min_length=1, max_length=12)]]]
HoldDeg = Optional[Union[Degrees, Annotated[list[Degrees], Field(min_length=1, max_length=12)]]]


class PlanParams(StrictParams):
    mode: Literal["time_optimal", "speed"] = "time_optimal"
    speed: Optional[float] = Field(default=None, gt=0, le=SPEED_MAX)
    ramp: Optional[float] = Field(default=None, ge=0, le=1e6)
    torque_max: TorqueMax = None
    redundancy: Literal["tool", "first"] = "tool"
    hold_deg: HoldDeg = None
    elbow: Optional[Literal[1, -1]] = None
    samples: Optional[int] = Field(default=None, ge=3, le=2001)


class MaxSpeedParams(StrictParams):
    torque_max: TorqueMax = None
    redundancy: Literal["tool", "first"] = "tool"
    hold_deg: HoldDeg = None
    elbow: Optional[Literal[1, -1]] = None
    samples: Optional[int] = Field(default=None, ge=3, le=5001)


class PickPlaceParams(StrictParams):
    products: Optional[int] = Field(default=None, ge=1, le=2000)
    seed: Optional[int] = Field(default=None, ge=0, le=2**31)
    reject_probability: Optional[float] = Field(default=None, ge=0, le=1)
    policy: Optional[Literal["slow", "none"]] = None


class AnimationParams(StrictParams):
    run_id: int = Field(ge=1, le=ID_MAX)


class StudyParams(StrictParams):
    workers: int = Field(default=1, ge=1, le=2)   # threads of the embedded Dask cluster


PARAMS = {"synthesize": SynthesisParams, "plan": PlanParams, "maxspeed": MaxSpeedParams,
          "pickplace": PickPlaceParams, "study": StudyParams, "animation": AnimationParams}


class JobBody(Strict):
    kind: Literal["synthesize", "plan", "maxspeed", "pickplace", "study", "animation"]
    design: Optional[dict[str, Any]] = None
    design_id: Optional[int] = Field(default=None, ge=1, le=ID_MAX, strict=True)
    design_name: Optional[str] = Name
    path: Optional[dict[str, Any]] = None
    path_id: Optional[int] = Field(default=None, ge=1, le=ID_MAX, strict=True)
    path_name: Optional[str] = Name
    scenario: Optional[dict[str, Any]] = None
    scenario_name: Optional[str] = Name
    study: Optional[str] = Field(default=None, max_length=200_000)   # a study file's text (kind "study")
    params: dict[str, Any] = Field(default_factory=dict)
