"""Pneumatic suspension: components, layouts as data, the compiled network solver and the chapter-4 benches."""
