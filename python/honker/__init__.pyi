from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np
import pandas as pd

CORNERS: Tuple[str, str, str, str]

class HonkerError(ValueError): ...

class Run:
    summary: Dict[str, Any]
    timeseries: pd.DataFrame
    def timeseries_polars(self) -> Any: ...

def run(
    scenario: str,
    controller: str = ...,
    model: str = ...,
    set: Optional[Mapping[str, Any]] = ...,
    record_every: int = ...,
) -> Run: ...

def sweep(path: str, out: Optional[str] = ...) -> pd.DataFrame: ...
def compare(
    scenario: str,
    controllers: Sequence[str] = ...,
    model: str = ...,
    set: Optional[Mapping[str, Any]] = ...,
    out: str = ...,
    bound: bool = ...,
) -> pd.DataFrame: ...

def bound(
    scenario: str,
    set: Optional[Mapping[str, Any]] = ...,
    block_ms: float = ...,
    iterations: int = ...,
    out: str = ...,
) -> Dict[str, Any]: ...

class Damper:
    @classmethod
    def load(cls, spec: str) -> Damper: ...
    @property
    def name(self) -> str: ...
    @property
    def current_range(self) -> Tuple[float, float]: ...
    @property
    def lag_tau_s(self) -> float: ...
    def force(self, v: Any, current: Any) -> Any: ...
    def allowed(self, v: Any) -> Tuple[Any, Any]: ...
    def current_for(self, force: Any, v: Any) -> Any: ...

class Controller:
    SENSORS: Tuple[str, ...]
    def __init__(
        self,
        name: str,
        scenario: str = ...,
        set: Optional[Mapping[str, Any]] = ...,
        dt: Optional[float] = ...,
    ) -> None: ...
    @property
    def dt(self) -> float: ...
    def step(self, sensors: Mapping[str, Sequence[float]]) -> Tuple[np.ndarray, np.ndarray]: ...

class ReferenceVehicle:
    def __init__(self, scenario: str, set: Optional[Mapping[str, Any]] = ...) -> None: ...
    @property
    def t(self) -> float: ...
    @property
    def dt(self) -> float: ...
    def sensors(self) -> Dict[str, np.ndarray]: ...
    def step(self, forces_n: Sequence[float]) -> None: ...
