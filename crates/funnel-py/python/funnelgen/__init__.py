"""funnelgen: certified tracking-error funnels for motion planning.

The compiled core lives in ``funnelgen._funnelgen``; this package re-exports it.
Every error raised by the core is a :class:`FunnelError`, a subclass of ``ValueError``.
"""

from ._funnelgen import (  # noqa: F401
    FunnelError,
    FunnelGenerator,
    Polynomial,
    System,
    __version__,
    synthesize,
)

__all__ = ["FunnelError", "FunnelGenerator", "Polynomial", "System", "__version__", "synthesize"]
