"""ema: health monitoring of electromechanical flight-control actuators.

Simulate the actuator with faults (:func:`simulate`), run the
position-tracking monitors on arrays (:func:`monitor`, :class:`Olm`,
:class:`Ilm`), rerun the paper's campaign (:func:`reproduce`) and run Monte
Carlo campaigns (:func:`montecarlo`). Every function calls the code the
``ema`` command line calls: the same arguments give the same results, and a
bad argument raises ``ValueError`` (``FileNotFoundError`` or ``OSError`` for
a file) with the message the command line prints.
"""

from ._ema import (
    Ilm,
    MonteCarlo,
    Olm,
    Reproduction,
    Run,
    Table,
    __version__,
    monitor,
    montecarlo,
    reproduce,
    simulate,
)

__all__ = [
    "Ilm",
    "MonteCarlo",
    "Olm",
    "Reproduction",
    "Run",
    "Table",
    "__version__",
    "monitor",
    "montecarlo",
    "reproduce",
    "simulate",
]
