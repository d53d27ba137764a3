"""pidkit.reports — studies per chapter, printed claims, the ledger and the HTML report.

May import :mod:`derive` and :mod:`numeric`.

Stable imports::

    from reports.pipeline import build               # regenerate the thesis report
    from reports.plant_report import build_report    # the report of your own plant file
    from reports import build, build_report          # the same, shorter

:mod:`reports.cli` is the ``pidkit`` command line (one module per command under
:mod:`reports.commands`, one study module per chapter section under :mod:`reports.studies`).
Every submodule is also reachable as an attribute (``reports.ledger``) without importing it
first: it is imported on first use.
"""

from derive._lazy import lazy_namespace

#: Names re-exported from a submodule: {name: module}.
_EXPORTS = {
    "build": "reports.pipeline",
    "build_report": "reports.plant_report",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, __path__, _EXPORTS)
