"""Moved to ``usdmorph.farm.batch`` (executors) and ``usdmorph.farm.rows`` (the row protocol)
in 0.5; kept so 0.4 scripts keep working."""

from .farm.batch import open_cluster, plan, run_dask, run_local, summary, table  # noqa: F401
from .farm.rows import FINAL, RowResult, row_command, run_row  # noqa: F401
