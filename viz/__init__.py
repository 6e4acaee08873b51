"""Figures and replay: bench figures now; Rerun replay and run figures to come."""
