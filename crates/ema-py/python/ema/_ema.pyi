"""Typed stubs of the extension module ``ema._ema`` (re-exported by ``ema``)."""

import os
import pathlib
from collections.abc import Sequence
from typing import Any, Literal, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

Config = Union[str, os.PathLike[str], Mapping[str, Any], None]
"""A configuration: a path to a TOML file, or a dict shaped like one."""

Fidelity = Literal["switching", "averaged"]
Case = Literal["normal", "fm1", "fm2", "fm3", "fm4"]
ArrayLike = Union[npt.ArrayLike, Sequence[float]]

class Table:
    """Columns as Arrow record batches.

    ``pyarrow.table(t)`` and ``polars.DataFrame(t)`` take it without a copy
    (the Arrow PyCapsule stream interface, ``__arrow_c_stream__``).
    Picklable (as an Arrow IPC stream).
    """

    @property
    def num_rows(self) -> int: ...
    @property
    def column_names(self) -> list[str]: ...
    def column(self, name: str) -> Union[np.ndarray, list[Optional[str]]]:
        """One column as a NumPy array (strings as a list)."""
    def __arrow_c_stream__(self, requested_schema: Optional[object] = None) -> object: ...
    def __len__(self) -> int: ...

class Run:
    """One simulated run (picklable)."""

    @property
    def timeseries(self) -> Table:
        """The time series: the columns of ``timeseries.parquet``."""
    @property
    def summary(self) -> dict[str, Any]:
        """The run's ``summary.json`` as a dict."""
    @property
    def warnings(self) -> list[str]:
        """What ``ema simulate`` warns of (also issued as ``UserWarning``)."""

def simulate(
    case: Case = "normal",
    faults: Union[str, Sequence[str], None] = None,
    profile: Union[str, os.PathLike[str], None] = None,
    duration: Optional[float] = None,
    seed: int = 0,
    fidelity: Fidelity = "switching",
    config: Config = None,
    dispersed: bool = False,
    no_fail_safe: bool = False,
) -> Run:
    """Simulates the actuator as ``ema simulate`` does with the same arguments.

    ``faults`` are ``--fault`` specs (``"open_coil:a@10.4"``), added to the
    case's; ``profile`` is ``"trainer"`` (the default), ``"manoeuvre:SEED"``
    or a CSV file; ``duration`` defaults to the profile's length. The GIL is
    released while it runs.
    """

def monitor(
    time_s: ArrayLike,
    theta_demand_rad: ArrayLike,
    theta_feedback_rad: ArrayLike,
    supply_voltage_v: ArrayLike,
    config: Config = None,
) -> dict[str, np.ndarray]:
    """Runs the PTMs (OLM, ILM) on arrays, as ``ema monitor`` runs them on a log.

    Returns the output columns of ``ema monitor`` by name, in its order:
    ``time_s``, then ``olm_theta_rad``, ``olm_u``, ``olm_count``,
    ``olm_flag`` and the ILM's. A non-finite sample is a bad sample (an
    exceedance); ``time_s`` must increase by ``t_m`` within 1 %.
    """

class Olm:
    """The open-loop-model PTM, stepped one sample at a time."""

    def __init__(
        self,
        *,
        config: Config = None,
        u_th: Optional[float] = None,
        lat: Optional[int] = None,
        t_m: Optional[float] = None,
        theta_sat: Optional[float] = None,
        k_v_omega: Optional[float] = None,
        omega_a_sat: Optional[float] = None,
        speed_limit_reading: Optional[Literal["per_volt", "capped"]] = None,
        alpha_sat: Optional[float] = None,
        p_a: Optional[float] = None,
        p_v: Optional[float] = None,
        supply_min_v: Optional[float] = None,
    ) -> None:
        """Table 1's parameters, unless ``config`` or a keyword (a key of the
        ``[monitor]`` section; ``u_th`` is the monitor's own) sets them."""
    def step(self, demand: float, feedback: float, supply: float) -> tuple[float, float, int, bool]:
        """One sample (every ``t_m``): returns ``(theta_rad, u, count, flag)``."""
    def reset(self) -> None:
        """Back to the state after construction."""
    @property
    def count(self) -> int: ...
    @property
    def flag(self) -> bool: ...
    @property
    def bad_samples(self) -> int: ...
    @property
    def u_th(self) -> float: ...
    @property
    def lat(self) -> int: ...
    @property
    def t_m(self) -> float: ...

class Ilm:
    """The in-loop-model PTM, stepped one sample at a time."""

    def __init__(
        self,
        *,
        config: Config = None,
        u_th: Optional[float] = None,
        lat: Optional[int] = None,
        t_m: Optional[float] = None,
        theta_sat: Optional[float] = None,
        k_v_omega: Optional[float] = None,
        omega_a_sat: Optional[float] = None,
        speed_limit_reading: Optional[Literal["per_volt", "capped"]] = None,
        alpha_sat: Optional[float] = None,
        p_a: Optional[float] = None,
        p_v: Optional[float] = None,
        supply_min_v: Optional[float] = None,
    ) -> None:
        """Table 1's parameters, unless ``config`` or a keyword (a key of the
        ``[monitor]`` section; ``u_th`` is the monitor's own) sets them."""
    def step(self, demand: float, feedback: float, supply: float) -> tuple[float, float, int, bool]:
        """One sample (every ``t_m``): returns ``(theta_rad, u, count, flag)``."""
    def reset(self) -> None:
        """Back to the state after construction."""
    @property
    def count(self) -> int: ...
    @property
    def flag(self) -> bool: ...
    @property
    def bad_samples(self) -> int: ...
    @property
    def u_th(self) -> float: ...
    @property
    def lat(self) -> int: ...
    @property
    def t_m(self) -> float: ...

class Reproduction:
    """The paper's campaign: Table 2 (the object is itself that table) and the rest."""

    table2: Table
    table2_other: Table
    fault_matrix: Table
    design_map: Optional[Table]
    out: pathlib.Path
    report: pathlib.Path
    def __arrow_c_stream__(self, requested_schema: Optional[object] = None) -> object: ...

def reproduce(
    out: Union[str, os.PathLike[str]] = "ema-report",
    fidelity: Fidelity = "switching",
    seed: int = 0,
    config: Config = None,
    design_map: bool = False,
) -> Reproduction:
    """Reruns the paper's campaign as ``ema reproduce`` does, into ``out``."""

class MonteCarlo:
    """A Monte Carlo campaign's results (the files are in ``out``)."""

    runs: Table
    summary: Table
    roc: Table
    out: pathlib.Path
    ran: int
    """Runs done by this call (the others were resumed)."""
    missed: int
    """Runs that missed their expectation (their series are in failed_runs.parquet)."""
    notes: list[str]

def montecarlo(
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    faults: Union[str, Sequence[str], None] = None,
    fidelity: Optional[Fidelity] = None,
    config: Config = None,
    out: Union[str, os.PathLike[str]] = "ema-montecarlo",
    resume: bool = False,
    shard: Union[tuple[int, int], str, None] = None,
    merge: Optional[list[Union[str, os.PathLike[str]]]] = None,
) -> MonteCarlo:
    """Runs a campaign as ``ema montecarlo`` does (``seed`` 0 and ``fidelity``
    ``"averaged"`` by default), or merges shards' directories (``merge=``)."""
