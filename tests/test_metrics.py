"""The metrics study's models and measures: the leveling valve's pure delay, the ramp-steer maneuver, the static
rollover threshold (SRT) and rearward amplification (RA) functions, and the quick study's files."""
import dataclasses
import json

import numpy as np
import pytest

from semiroll.pneumatics import solver as S
from semiroll.pneumatics.layout import LevelingValve, unit_layout
from semiroll.pneumatics.leveling_valve import DELAY_SAMPLE_DT, delay_capacity
from semiroll.pneumatics.network import Network
from semiroll.pneumatics.units import IN, PSI

DT = 1e-3
H0 = 11 * IN


def _oe_tractor(delay):
    """The OE tractor plumbing (one valve) with the valve's pure delay set to `delay` s."""
    lay = unit_layout("tractor", "oe")
    lay.elements = [dataclasses.replace(e, type=dataclasses.replace(e.type, delay=delay))
                    if isinstance(e, LevelingValve) else e for e in lay.elements]
    net = Network(lay)
    net.initialize([H0] * 4, net.gas.p_atm + 60 * PSI)
    return net


def _drive(net, xs):
    """Step the network 1 ms per deflection in xs; per step: (fill-branch area, spool input, spring pressures)."""
    fill = int(net._fill[0])
    out = []
    for x in xs:
        net.step(DT, [H0] * 4, [0.0] * 4, [x])
        out.append((net.v.br_aeff[fill], net.v.x_in[0], net.spring_pressures.copy()))
    return out


def test_delay_step_reaches_the_flow_area_exactly_delay_later():
    """A step in deflection (beyond the dead band) at step n0: with a pure delay of d steps the valve's whole
    response -- spool input, fill area, airspring pressures -- is the undelayed response to the same step d steps
    later, bit for bit (the network is at rest before), and the fill area stays exactly 0 until then."""
    d, n0, n = 250, 20, 400
    step = 0.5 * IN
    delayed = _drive(_oe_tractor(d * DT), [0.0] * n0 + [step] * (d + n))
    undelayed = _drive(_oe_tractor(0.0), [0.0] * (n0 + d) + [step] * n)
    for k in range(n0 + d + n):
        a, b = delayed[k], undelayed[k]
        assert a[0] == b[0] and a[1] == b[1] and np.array_equal(a[2], b[2]), f"step {k}"
    assert all(r[0] == 0.0 for r in delayed[:n0 + d]) and delayed[n0 + d - 1][1] == 0.0
    assert delayed[n0 + d][1] == step and delayed[-1][0] > 0.0          # the spool sees it at n0 + d, and opens


def test_delay_interpolates_between_samples_and_keeps_long_histories():
    """A delay that is not a multiple of the step (0.3705 s) gives the input x(t - delay) by linear interpolation of
    the stored 1-ms samples: for a sine the spool input equals the sine at t - delay to its second-order
    interpolation error (|x''| dt^2 / 8); before t = delay the valve sees the initial deflection. The ring holds
    exactly what that delay needs."""
    delay = 0.3705
    net = _oe_tractor(delay)
    assert net.v.vlv_ring_n[0] == delay_capacity(delay) == int(np.ceil(delay / DELAY_SAMPLE_DT * (1 + 1e-6))) + 3
    amp, f = 0.05 * IN, 1.5          # inside the dead band: the network stays at rest, only the input matters
    t = DT * np.arange(1, 1201)
    x = amp * np.sin(2 * np.pi * f * t)
    got = np.array([r[1] for r in _drive(net, x)])
    want = np.where(t > delay, amp * np.sin(2 * np.pi * f * (t - delay)), 0.0)
    err = np.max(np.abs(got - want))
    assert err <= amp * (2 * np.pi * f * DT) ** 2 / 8 * 1.01 and err > 0.0


def test_zero_delay_allocates_no_history():
    """Delay 0 (the shipped valves): no ring buffer, the spool input is the deflection itself (the undelayed
    arithmetic; tests/test_reference.py checks whole traces bit for bit)."""
    net = _oe_tractor(0.0)
    assert net.v.vlv_ring_n[0] == 0 and net.v.vlv_ring.size == 0
    _drive(net, [0.1 * IN, 0.2 * IN])
    assert net.v.x_in[0] == 0.2 * IN
    assert S.N_VPAR == 5 and net.v.vlv_par[S.V_DELAY] == 0.0
