"""Ride and road-loading measures of a run: ISO 2631-1 W_k weighting, dynamic load coefficients, load sharing.

ISO 2631-1:1997 Annex A (parameters as ISO 8041:2005 Table 3.1 lists them), weighting W_k (vertical, seated):
    H(s) = H_h H_l H_t H_s,  s = j 2 pi f
    band limits    H_h = s^2 / (s^2 + w1 s / Q1 + w1^2),  H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2),
                   f1 = 0.4 Hz, f2 = 100 Hz, Q1 = Q2 = 1/sqrt(2)
    a-v transition H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2),  f3 = f4 = 12.5 Hz, Q4 = 0.63
    upward step    H_s = (1 + s / (Q5 w5) + s^2 / w5^2) / (1 + s / (Q6 w6) + s^2 / w6^2) * (w5 / w6)^2,
                   f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91
(w_i = 2 pi f_i). `weighted` applies H to a sampled signal in the frequency domain (the signal's mean removed;
circular over the record: the record is long against 1/f1). The weighted r.m.s. acceleration a_w is ISO 2631-1's
basic evaluation (eq. 1).

Tire-force measures over a record of one wheel's (here: one axle side's, the duals summed) vertical force F(t):
  DLC = std(F) / mean(F) (dynamic load coefficient, Sweatman 1983; Cebon, Handbook of Vehicle-Road Interaction,
  1999, §8); peak and 95th percentile of F; the fourth-power damage factor mean((F / mean F)^4) (the "weighted
  stress factor" of the fourth-power law, Cebon 1999 §10: 1 for a static load, ~1 + 6 DLC^2 for small DLC).
Load sharing in a tandem (axles i = 1..N of a group, N = 2): LSC_i = N mean(F_i) / sum_j mean(F_j) (Sweatman
1983; 1 = equal shares); its dynamic part: the standard deviation of the instantaneous share N F_1(t) / sum F_j(t).
"""
import math

import numpy as np

DRIVER_SEAT = (-0.5, 0.5, 1.5)    # m, tractor frame (origin on the ground under the steer axle), assumed: a US
#                                   conventional cab's driver seat, 0.5 m behind the steer axle, left of centre,
#                                   at the cab floor; the seat's own suspension is not modelled

F1, F2, Q12 = 0.4, 100.0, 1.0 / math.sqrt(2.0)
F3, F4, Q4 = 12.5, 12.5, 0.63
F5, Q5, F6, Q6 = 2.37, 0.91, 3.35, 0.91


def ride_points(vehicle, tire_radius):
    """{point: (unit, (x, y, z) in the unit body's frame, m)} of the channels' RIDE_POINTS: the driver's seat on
    the tractor frame, and the trailer floor on the centre line midway between its axles (the trailer body's
    frame has its origin at the kingpin); a tank trailer's floor is its shell's bottom, tank_bottom_above_axle
    over the axles (at the tires' radius, m)."""
    r = vehicle.trailer
    floor = r.body.floor_z if r.tank is None else tire_radius + r.tank.tank_bottom_above_axle
    return {"driver_seat": ("tractor", DRIVER_SEAT),
            "trailer_floor": ("trailer", (-0.5 * (r.axle_x[0] + r.axle_x[1]), 0.0, floor - r.kingpin_z))}


def wk(f):
    """Complex ISO 2631-1 W_k weighting H(j 2 pi f) at frequencies f (Hz)."""
    s = 2j * np.pi * np.asarray(f, np.float64)
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * x for x in (F1, F2, F3, F4, F5, F6))
    hh = s ** 2 / (s ** 2 + w1 * s / Q12 + w1 ** 2)
    hl = w2 ** 2 / (s ** 2 + w2 * s / Q12 + w2 ** 2)
    ht = (1 + s / w3) / (1 + s / (Q4 * w4) + (s / w4) ** 2)
    hs = (1 + s / (Q5 * w5) + (s / w5) ** 2) / (1 + s / (Q6 * w6) + (s / w6) ** 2) * (w5 / w6) ** 2
    return hh * hl * ht * hs


def weighted(a, rate):
    """The W_k-weighted signal of acceleration samples a (m/s^2) at `rate` Hz (module doc)."""
    a = np.asarray(a, np.float64)
    if a.size < 2:
        return np.zeros_like(a)
    spec = np.fft.rfft(a - a.mean())
    return np.fft.irfft(spec * wk(np.fft.rfftfreq(a.size, 1.0 / rate)), a.size)


def rms(x):
    x = np.asarray(x, np.float64)
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def tire_force_measures(f):
    """{dlc, mean_n, peak_n, p95_n, fourth_power} of one tire-force record f (N)."""
    f = np.asarray(f, np.float64)
    mean = float(np.mean(f))
    return {"dlc": float(np.std(f)) / mean, "mean_n": mean, "peak_n": float(np.max(f)),
            "p95_n": float(np.percentile(f, 95.0)), "fourth_power": float(np.mean((f / mean) ** 4))}


def load_sharing(front, rear):
    """(LSC of the front axle, std of its instantaneous share) of a two-axle group's force records (N); the share
    over the samples where the group carries load (all its wheels off the ground: no share)."""
    front, rear = np.asarray(front, np.float64), np.asarray(rear, np.float64)
    total = front + rear
    lsc = 2.0 * float(np.mean(front)) / float(np.mean(total))
    loaded = total > 0.0
    return lsc, float(np.std(2.0 * front[loaded] / total[loaded]))


def running_dlc(f, every):
    """DLC of f[:k] at k = every, 2 every, ... (the estimate's convergence with record length)."""
    f = np.asarray(f, np.float64)
    ks = np.arange(every, f.size + 1, every)
    c1, c2 = np.cumsum(f), np.cumsum(f * f)
    mean = c1[ks - 1] / ks
    return ks, np.sqrt(np.maximum(c2[ks - 1] / ks - mean ** 2, 0.0)) / mean
