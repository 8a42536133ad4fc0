"""The module ``__getattr__`` of a package that forwards its names to one submodule, imported
only when a name is first asked for (``aofstsm.plotting``, ``aofstsm.sweep``, ``aofstsm.tuning``).
"""

import importlib
import importlib.util


def forwarding(package: str, target: str):
    """A module ``__getattr__`` for ``package`` that returns ``target``'s attribute of the name.

    Deferred because the package is imported by its own submodules, and ``target`` pulls heavy
    imports (pandas, matplotlib, Optuna). A submodule of ``package`` is never looked up in
    ``target``: the import system asks ``__getattr__`` first, and must get AttributeError to
    import it as a module.
    """

    def __getattr__(name):
        if name.startswith("__") or importlib.util.find_spec(f"{package}.{name}") is not None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(target)
        try:
            return getattr(module, name)
        except AttributeError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None

    return __getattr__
