"""The package's public surface: modules that are also their main function.

``fuzzyship.partition``, ``fuzzyship.linearize``, ``fuzzyship.tune`` and
``fuzzyship.simulate`` are modules *and* the functions they are named after:
``fs.partition(...)`` calls the function, and ``fs.partition.rule_nodes`` (or
``fuzzyship.partition.partition``) is still the module's content. Re-exporting the
function under the module's name would hide the module.
"""

from __future__ import annotations

import inspect
import sys
import types

__all__ = ["callable_module"]


class _CallableModule(types.ModuleType):
    """A module whose call is its main function's (``__main_function__``)."""

    def __call__(self, *args, **kwargs):
        return self.__main_function__(*args, **kwargs)


def callable_module(module_name: str, function) -> None:
    """Make the module ``module_name`` callable as ``function``, keeping all its names.

    Call at the end of the module: ``callable_module(__name__, partition)``.
    """
    module = sys.modules[module_name]
    module.__main_function__ = function
    # inspect.signature, IDEs and notebooks' tooltips show the function's arguments
    module.__signature__ = inspect.signature(function)
    module.__class__ = _CallableModule
