"""The usdmorph version, in one place (the package, the digest and every output record it)."""

__version__ = "0.8.0"
