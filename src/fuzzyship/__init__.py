"""fuzzyship: ship surge dynamics as a Takagi-Sugeno model with guaranteed speed bounds.

The hull resistance R(u) of ``m du/dt = T - R(u)`` is replaced, on each speed
interval, by a secant and a parallel tangent (Mielewczyk 2013). Their linear models
bracket the true speed, with an error band known in closed form.
"""

from .curves import (
    CallableResistance,
    PowerLaw,
    PowerLawFit,
    ResistanceCurve,
    TabulatedResistance,
    as_curve,
    fit_power_law,
)
from .errors import ConfigError, DomainError, DomainWarning, FuzzyshipError, ParameterError
from .linearize import Linearization, linearize
from .partition import partition, rule_nodes, uniform_partition

__version__ = "0.1.0"

__all__ = [
    "CallableResistance",
    "ConfigError",
    "DomainError",
    "DomainWarning",
    "FuzzyshipError",
    "Linearization",
    "ParameterError",
    "PowerLaw",
    "PowerLawFit",
    "ResistanceCurve",
    "TabulatedResistance",
    "as_curve",
    "fit_power_law",
    "linearize",
    "partition",
    "rule_nodes",
    "uniform_partition",
]
