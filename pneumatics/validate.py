"""Input checks that fail early with a message naming the parameter, its value and the valid range."""
import math


def require_finite(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r} must be a finite number")
    return v


def require_positive(name, value, unit=""):
    v = require_finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} = {v:g} {unit} is out of range: must be > 0 {unit}".replace("  ", " "))
    return v


def require_nonnegative(name, value, unit=""):
    v = require_finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name} = {v:g} {unit} is out of range: must be >= 0 {unit}".replace("  ", " "))
    return v


def require_range(name, value, lo, hi, unit=""):
    v = require_finite(name, value)
    if not (lo <= v <= hi):
        raise ValueError(f"{name} = {v:g} {unit} is out of range: valid range is [{lo:g}, {hi:g}] {unit}".replace("  ", " "))
    return v


def require_choice(name, value, choices):
    if value not in choices:
        raise ValueError(f"{name} = {value!r} is not known: valid values are {sorted(choices)}")
    return value
