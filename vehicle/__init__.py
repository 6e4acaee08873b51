"""Vehicle: parameters, MJCF assembly, tire model, the native per-step callback (next issue)."""
