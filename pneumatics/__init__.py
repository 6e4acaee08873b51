"""Pneumatic suspension: components, layouts as data, the compiled network solver and the chapter-4 benches."""

from .jit import drop_stale_cache

drop_stale_cache()
