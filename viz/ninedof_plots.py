"""Figures of the chapter-5 study (maneuvers/studies/ninedof.py), like the seed's Figures 5-2 and 5-6..5-10;
matplotlib Agg, saved through the study (study.save_figure)."""
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from semiroll.vehicle.ninedof import CORNERS

STYLE = {"oe": dict(color="tab:red"), "balanced": dict(color="tab:blue")}
AXLE_LINE = {"middle": "-", "rear": "--"}
MANEUVERS = (("cornering", 0), ("S-turn", 1))
EVERY = 5        # the validation figure draws every 5th 1-ms sample


def _figure(rows, cols, size=(11, 7)):
    fig = Figure(figsize=size)
    fig.subplots_adjust(hspace=0.45, wspace=0.25)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, squeeze=False)


def _style(ax, ylabel, title):
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")      # "best" scans every vertex: slow


def validation_figure(study, mj, ode, loads):
    """Figure 5-2: roll, 1st-axle tire compression, 2nd-axle spring force and 3rd-axle deflection (left side, from
    static equilibrium), MuJoCo rig and eq. 49-57."""
    f0 = loads.spring["middle_left"]
    panels = (("(a) roll (deg)", lambda r: np.degrees(r["roll_rad"])),
              ("(b) tire compression, 1st axle left (mm)", lambda r: -1e3 * r["unsprung_m"][:, 0]),
              ("(c) spring force - F0, 2nd axle left (kN)", lambda r: 1e-3 * (r["spring_force_n"][:, 2] - f0)),
              ("(d) suspension deflection, 3rd axle left (mm)", lambda r: 1e3 * r["deflection_m"][:, 4]))
    fig, axes = _figure(2, 2)
    for ax, (title, fn) in zip(axes.flat, panels):
        ax.plot(mj["time_s"][::EVERY], fn(mj)[::EVERY], color="tab:blue", label="MuJoCo rig")
        ax.plot(ode["time_s"][::EVERY], fn(ode)[::EVERY], color="k", ls="--", label="eq. 49-57, Radau")
        _style(ax, title.split(" ", 1)[1], title)
    fig.suptitle("9-DOF truck, 0.2 g sinusoidal lateral acceleration at 0.5 Hz (seed Figure 5-2)")
    study.save_figure(fig, "ninedof_validation.png")


def _per_side(study, name, title, corner, sturn, values, ylabel):
    """2 x 2: cornering / S-turn x left / right, both layouts, middle and rear axle."""
    fig, axes = _figure(2, 2)
    for (label, row), runs in zip(MANEUVERS, (corner, sturn)):
        for col, side in enumerate(("left", "right")):
            ax = axes[row, col]
            for kind, res in runs.items():
                v = values(res)
                for axle in ("middle", "rear"):
                    ax.plot(res["time_s"], v[f"{axle}_{side}"], ls=AXLE_LINE[axle], label=f"{kind} {axle}",
                            **STYLE[kind])
            _style(ax, ylabel, f"{label}, {side} side")
    fig.suptitle(title)
    study.save_figure(fig, name)


def study_figures(study, corner, sturn, pressures):
    """Figures 5-6 (pressures), 5-7 (airspring forces), 5-8 (deflections), 5-9 (valve flows), 5-10 (roll, pitch)."""
    def by_corner(key, scale):
        return lambda res: {c: scale * res[key][:, i] for i, c in enumerate(CORNERS)}
    _per_side(study, "ninedof_pressures.png", "Drive airspring pressures (seed Figure 5-6)", corner, sturn,
              lambda res: {c: 1e-3 * p for c, p in pressures(res).items()}, "gauge pressure (kPa)")
    _per_side(study, "ninedof_forces.png", "Drive airspring forces (seed Figure 5-7)", corner, sturn,
              by_corner("spring_force_n", 1e-3), "force (kN)")
    _per_side(study, "ninedof_deflections.png", "Drive suspension deflections, + = compression (seed Figure 5-8)",
              corner, sturn, by_corner("deflection_m", 1e3), "deflection (mm)")
    fig, axes = _figure(1, 2, (11, 4))
    for (label, col), runs in zip(MANEUVERS, (corner, sturn)):
        ax = axes[0, col]
        for kind, res in runs.items():
            for j, v in enumerate(res["valve_names"]):
                ax.plot(res["time_s"], 1e3 * res["air_valve_flow"][:, j], ls="-" if v.endswith("left") else "--",
                        label=f"{kind} {v.split('_')[-1]} valve", **STYLE[kind])
        _style(ax, "flow into the airsprings (g/s)", label)
    fig.suptitle("Leveling-valve flows (seed Figure 5-9)")
    study.save_figure(fig, "ninedof_valve_flows.png")
    fig, axes = _figure(2, 2)
    for (label, col), runs in zip(MANEUVERS, (corner, sturn)):
        for row, key in enumerate(("roll_rad", "pitch_rad")):
            ax = axes[row, col]
            for kind, res in runs.items():
                ax.plot(res["time_s"], np.degrees(res[key]), label=kind, **STYLE[kind])
            _style(ax, f"{key.split('_')[0]} (deg)", f"{label}: {key.split('_')[0]}")
    fig.suptitle("Roll (+ left side up) and pitch (+ nose down) (seed Figure 5-10)")
    study.save_figure(fig, "ninedof_roll_pitch.png")
