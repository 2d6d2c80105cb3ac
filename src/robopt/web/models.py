"""Request bodies of the JSON API (pydantic): shapes and ranges checked at the door.

The physics of each field (a link's cg on the link, a path's expressions, ...)
is validated by the package itself (arm_from_dict, path_from_dict, ...), whose
InputError the API returns as 422 {"field", "value", "allowed", "message"}.
"""

from __future__ import annotations

from typing import Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field

Name = Field(default=None, max_length=200, pattern=r"^[^\x00-\x1f]*$")
FiniteFloat = float  # finiteness is checked by pydantic's allow_inf_nan=False below


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class DesignBody(Strict):
    design: dict[str, Any]
    name: Optional[str] = Name


class PathBody(Strict):
    path: dict[str, Any]
    name: Optional[str] = Name
    samples: int = Field(default=201, ge=2, le=5000)


class ImportBody(Strict):
    format: Literal["csv", "svg", "json"]
    text: str = Field(max_length=1_000_000)
    scale: float = Field(default=1.0, gt=0)
    offset: tuple[float, float] = (0.0, 0.0)
    curve: Literal["spline", "polyline"] = "spline"
    name: Optional[str] = Name


class SynthesisParams(Strict):
    segments: int = Field(default=20, ge=2, le=100)
    terms: int = Field(default=1, ge=1, le=4)
    guess: Union[Literal["thesis", "auto"], list[float]] = "thesis"
    starts: int = Field(default=3, ge=0, le=10)
    seed: int = Field(default=0, ge=0, le=2**31)
    speed: Optional[float] = Field(default=None, gt=0)
    torque_max: Optional[list[float]] = Field(default=None, max_length=12)
    end_exact: bool = False
    polish: bool = False


class PlanParams(Strict):
    mode: Literal["time_optimal", "speed"] = "time_optimal"
    speed: Optional[float] = Field(default=None, gt=0)
    ramp: Optional[float] = Field(default=None, ge=0)
    torque_max: Optional[Union[float, list[float]]] = None
    redundancy: Literal["tool", "first"] = "tool"
    hold_deg: Optional[Union[float, list[float]]] = None
    elbow: Optional[Literal[1, -1]] = None
    samples: Optional[int] = Field(default=None, ge=3, le=2001)


class MaxSpeedParams(Strict):
    torque_max: Optional[Union[float, list[float]]] = None
    redundancy: Literal["tool", "first"] = "tool"
    hold_deg: Optional[Union[float, list[float]]] = None
    elbow: Optional[Literal[1, -1]] = None
    samples: Optional[int] = Field(default=None, ge=3, le=5001)


class PickPlaceParams(Strict):
    products: Optional[int] = Field(default=None, ge=1, le=2000)
    seed: Optional[int] = Field(default=None, ge=0, le=2**31)
    reject_probability: Optional[float] = Field(default=None, ge=0, le=1)
    policy: Optional[Literal["slow", "none"]] = None


PARAMS = {"synthesize": SynthesisParams, "plan": PlanParams, "maxspeed": MaxSpeedParams,
          "pickplace": PickPlaceParams}


class JobBody(Strict):
    kind: Literal["synthesize", "plan", "maxspeed", "pickplace"]
    design: Optional[dict[str, Any]] = None
    design_id: Optional[int] = Field(default=None, ge=1)
    design_name: Optional[str] = Name
    path: Optional[dict[str, Any]] = None
    path_id: Optional[int] = Field(default=None, ge=1)
    path_name: Optional[str] = Name
    scenario: Optional[dict[str, Any]] = None
    scenario_name: Optional[str] = Name
    params: dict[str, Any] = Field(default_factory=dict)
