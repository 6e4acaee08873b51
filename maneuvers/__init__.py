"""Maneuvers and the command line (semiroll); paths, driver, scenarios and sweeps to come."""
