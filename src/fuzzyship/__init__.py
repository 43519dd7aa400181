"""fuzzyship: ship surge dynamics as a Takagi-Sugeno model with guaranteed speed bounds.

The hull resistance R(u) of ``m du/dt = T - R(u)`` is replaced, on each speed
interval, by a secant and a parallel tangent (Mielewczyk 2013). Their linear models
bracket the true speed, with an error band known in closed form before simulating.
:class:`SurgeModel` blends such rules for the manoeuvring and sea-speed regimes with
scikit-fuzzy membership shapes and returns, for every simulation, a nominal speed and
guaranteed lower/upper bounds.

Modules, top to bottom (each imports only those above it): ``errors``, ``curves``,
``hull`` (Holtrop-Mennen, ITTC-57), ``linearize``, ``partition``, ``bounds``, ``paper``,
``membership``, ``blend``, ``propulsion``, ``fit`` (trial fits), ``engine``,
``uncertainty``, ``model``, ``controllers``, ``programme``, ``simulate``, ``montecarlo``
(dask and distributed optional, imported only when used), ``manoeuvres``, ``config``,
``records`` (trial CSV files), ``tune``, ``control`` (python-control, optional), ``mpc``
(CasADi, optional, imported only when used), ``envs`` (gymnasium, optional; registers
``fuzzyship/SurgeSpeed-v0``), ``plot`` (matplotlib) and ``cli``. ``fuzzyship.plot``,
``fuzzyship.control`` and ``fuzzyship.envs`` are imported on first use, so ``import
fuzzyship`` loads neither matplotlib nor gymnasium.
"""

import importlib

from . import linearize, paper, partition, tune  # modules that are also their functions (api.py)
from .bounds import BoundsResult, bounding_solutions, subinterval_bounds
from .config import load_model, save_model
from .curves import (
    CallableResistance,
    PolynomialResistance,
    PowerLaw,
    PowerLawFit,
    ResistanceCurve,
    TabulatedResistance,
    as_curve,
    fit_power_law,
)
from .errors import (
    ConfigError,
    DeprecatedSpellingWarning,
    DomainError,
    DomainExit,
    DomainWarning,
    FuzzyshipError,
    LinearizationWarning,
    ParameterError,
    PerformanceWarning,
    ReferenceFailure,
    UnitsWarning,
)
from .fit import TrialFit, TrialRun, fit_trial
from .hull import HoltropMennen, Ittc57, surge_added_mass
from .linearize import Linearization
from .manoeuvres import Manoeuvre, standard_manoeuvres
from .membership import SHAPES, Membership
from .model import LocalModel, Regime, Rule, SurgeModel
from .montecarlo import MonteCarloResult, monte_carlo
from .mpc import casadi_resistance, to_casadi
from .partition import rule_nodes, uniform_partition
from .programme import Programme
from .propulsion import Propeller, container_ship_propeller
from .records import read_trial, read_trials
from .simulate import SimulationResult
from .tune import FreeParameters, TuneReport
from .uncertainty import Uncertainty

__version__ = "0.1.0"

_LAZY = ("plot", "control", "envs")


def __getattr__(name):
    # matplotlib and python-control load only when these modules are first used
    if name in _LAZY:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'fuzzyship' has no attribute {name!r}")


__all__ = [
    "BoundsResult",
    "CallableResistance",
    "ConfigError",
    "DeprecatedSpellingWarning",
    "DomainError",
    "DomainExit",
    "DomainWarning",
    "FreeParameters",
    "FuzzyshipError",
    "HoltropMennen",
    "Ittc57",
    "Linearization",
    "LocalModel",
    "Manoeuvre",
    "Membership",
    "MonteCarloResult",
    "ParameterError",
    "PerformanceWarning",
    "PolynomialResistance",
    "PowerLaw",
    "ReferenceFailure",
    "PowerLawFit",
    "Programme",
    "Propeller",
    "Regime",
    "ResistanceCurve",
    "Rule",
    "SHAPES",
    "SimulationResult",
    "SurgeModel",
    "TabulatedResistance",
    "TrialFit",
    "TrialRun",
    "TuneReport",
    "Uncertainty",
    "UnitsWarning",
    "LinearizationWarning",
    "as_curve",
    "bounding_solutions",
    "casadi_resistance",
    "container_ship_propeller",
    "fit_power_law",
    "fit_trial",
    "linearize",
    "load_model",
    "monte_carlo",
    "paper",
    "partition",
    "read_trial",
    "read_trials",
    "rule_nodes",
    "save_model",
    "standard_manoeuvres",
    "subinterval_bounds",
    "surge_added_mass",
    "to_casadi",
    "tune",
    "uniform_partition",
]
