"""Type stubs of the native module (see ``python/src/lib.rs``)."""

import os
from typing import Any, Mapping, Optional, Sequence, Tuple, TypedDict, Union, overload

import numpy as np
import numpy.typing as npt

Signals = Mapping[str, npt.ArrayLike]
"""A dict of 1-D arrays, or a pandas DataFrame: ``signals[column]`` for every column read."""

Decided = Tuple[npt.NDArray[np.int64], npt.NDArray[np.int8]]
"""(indices, verdicts): the indices decided, and their verdict codes, shape (n, specs)."""

class MtlcError(Exception):
    """A diagnostic of mtlc; ``str(error)`` is the rendered message."""

    code: str
    message: str
    help: Optional[str]
    labels: list[Tuple[int, int, str]]
    source: str

class CheckResult(TypedDict):
    verdict: str
    robustness: Tuple[float, float]
    fixed_at: Optional[int]
    witness: Optional[dict[str, Any]]
    verdicts: npt.NDArray[np.int8]
    robustness_strong: npt.NDArray[np.float64]
    robustness_weak: npt.NDArray[np.float64]

class SynthResult(TypedDict):
    spec: str
    horizon: int
    status: str
    stopped_by: str
    """``proven``, ``node_limit``, ``time_limit`` or ``other``."""
    objective: Optional[float]
    bound: Optional[float]
    gap: Optional[float]
    nodes: int
    satisfied: bool
    inputs: Optional[npt.NDArray[np.float64]]
    outputs: Optional[npt.NDArray[np.float64]]
    diagnostics: list[str]

class SolveRecord(TypedDict):
    step: int
    reason: str
    status: str
    stopped_by: str
    objective: Optional[float]
    nodes: int
    seconds: float
    clamped: int
    failure: Optional[str]

class SimulateResult(TypedDict):
    trace: dict[str, npt.NDArray[np.float64]]
    """Column name -> one float64 per recorded step (the columns of ``trace.csv``)."""
    solves: list[SolveRecord]
    verdict: dict[str, Any]
    """``verdicts.json``: verdict, robustness (ρ_S, ρ_W), weakly/strongly satisfied, per explorer."""
    summary: dict[str, Any]
    """``summary.json``: termination, N̄, efforts, explorer statistics, solve log, run parameters."""
    diagnostics: list[str]

class Mission:
    """A parsed, lowered and analysed mission."""

    @property
    def specs(self) -> list[str]: ...
    @property
    def report(self) -> dict[str, Any]: ...
    def columns(self, spec: Optional[str] = None) -> list[str]: ...
    @overload
    def check(self, spec: str, signals: Signals) -> CheckResult: ...
    @overload
    def check(self, spec: None, signals: Signals) -> dict[str, CheckResult]: ...
    def emit(
        self, spec: Optional[str] = None, format: str = "lp", horizon: Optional[int] = None
    ) -> str: ...
    def synth(
        self,
        spec: Optional[str] = None,
        horizon: Optional[int] = None,
        node_limit: int = ...,
        time_limit: Optional[float] = None,
    ) -> SynthResult: ...
    def simulate(
        self,
        spec: Optional[str] = None,
        horizon: Optional[int] = None,
        steps: Optional[int] = None,
        seed: Optional[int] = None,
        node_limit: int = ...,
        time_limit: Optional[float] = None,
        gap: float = 1e-2,
    ) -> SimulateResult: ...
    def monitor(self, spec: Optional[str] = None) -> Monitor: ...

class Monitor:
    """An online monitor: verdicts per index, in order, once decided."""

    @property
    def columns(self) -> list[str]: ...
    @property
    def specs(self) -> list[str]: ...
    @property
    def retained(self) -> int: ...
    @property
    def bound(self) -> Optional[int]: ...
    def push(self, sample: Union[Sequence[float], Mapping[str, float]]) -> Decided: ...
    def extend(self, signals: Signals) -> Decided: ...
    def finish(self) -> Decided: ...

def compile(source: Union[str, os.PathLike[str]]) -> Mission: ...
def verdict_names() -> dict[int, str]: ...
