"""Results (floor 4): the Parquet store, its frames and the readers.

:mod:`aofstsm.results.store` writes and indexes the dataset, :mod:`aofstsm.results.frames`
turns result objects into tables and :mod:`aofstsm.results.read` reads them back;
``from aofstsm.results import load, pivot`` is the readers' public path.
"""

__all__ = ["load", "pivot", "summary_row", "to_frame"]


def __getattr__(name):
    # The readers (and pandas, two seconds to import) load when first asked for, not with
    # the store: a resume or a one-job launch writes without them.
    if name in __all__:
        from aofstsm.results import read

        return getattr(read, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
