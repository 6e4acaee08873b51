"""Files shipped inside the package (MJCF models, parameter files, scenarios), found through importlib.resources so
that an installed wheel works outside a checkout. semiroll is installed as real files (a wheel or an editable
install), never imported from a zip, so the package directories are plain paths."""
from importlib.resources import files
from pathlib import Path


def _dir(package):
    return Path(str(files(package)))


def mjcf_dir():
    """Directory of the MJCF files (tractor.xml, trailer.xml, airspring_rig.xml)."""
    return _dir("semiroll.mjcf")


def parameters_dir():
    """Directory of the parameter files (one TOML file per physical part, semiroll.parameters)."""
    return _dir("semiroll.parameters")


def scenarios_dir():
    """Directory of the shipped scenario and sweep files."""
    return _dir("semiroll.scenarios")


def scenario_file(name):
    """Path of scenario or sweep file `name`: as given if it exists, else the shipped file of that name, with or
    without its .toml (so `semiroll run lane_change_35mph` works from any directory); the path as given
    otherwise."""
    path = Path(name)
    if path.exists() or path.parent != Path("."):
        return path
    for shipped in (scenarios_dir() / path.name, scenarios_dir() / f"{path.name}.toml"):
        if shipped.is_file():
            return shipped
    return path
