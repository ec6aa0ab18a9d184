"""Moved to ``usdmorph.farm.manifest`` in 0.5; kept so 0.4 scripts keep working."""

from .farm.manifest import REQUIRED, read_manifest  # noqa: F401
from .farm.rows import Row  # noqa: F401
