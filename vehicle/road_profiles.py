"""ISO 8608 random road profiles: two wheel tracks generated from the standard's displacement PSD, as a GridRoad.

Displacement PSD (ISO 8608:2016 §5, Table 3), one-sided in the spatial frequency n (cycles/m):
    G_d(n) = G_d(n0) (n / n0)^-w,   n0 = 0.1 cycles/m,  w = 2,
classes A..H with G_d(n0) at the class's geometric mean 16e-6 * 4^k m^3 (A: 16e-6 ... H: 262144e-6) and the
class limits a factor 2 below and above it. The profile is generated over the standard's classification band
0.011 <= n <= 2.83 cycles/m (wavelengths 90 m to 0.35 m) as a sum of harmonics with random phases,
    z(x) = sum_k A_k cos(2 pi n_k x + phi_k),   A_k = sqrt(2 G_d(n_k) dn),   n_k = k dn,  dn = 1/(N dx),
by one inverse FFT (the profile is periodic over N dx; its PSD equals G_d at every generated n_k).

Left and right tracks (B = TRACK_SPACING apart):
  identical    the same profile under both (the grid has one row: no roll input);
  independent  a second set of phases (no coherence);
  coherent     the isotropic-surface model (Dodds & Robson 1973, "The description of road surface roughness",
               J. Sound Vib. 31(2) 175-183; Robson 1979): a surface whose 2-D PSD depends on |k| only, with the
               1-D profile PSD ~ n^-2, has 2-D PSD ~ |k|^-3 and cross-spectrum between parallel tracks B apart
               G_LR(n) = G_d(n) * gamma(n),  gamma(n) = 2 pi n B K_1(2 pi n B)
               (integral of (k1^2 + k2^2)^-3/2 cos(k2 B) over k2; K_1 the modified Bessel function: gamma -> 1 for
               n B -> 0, the long waves common to both tracks, and -> 0 for short ones). Generated as
               Z_R = gamma Z_L + sqrt(1 - gamma^2) Z_indep (Z the complex harmonic amplitudes), which has exactly
               that cross-spectrum and the same auto-spectrum.
Placement: the profile starts at START_X ahead of the steer axle's start position and fades in (and out at its
end) over FADE_M with a raised cosine, so the vehicle starts on flat ground; beyond the profile the road is flat.

The `roadprofile` package (PyPI, an ISO 8608 generator) was evaluated and not used: its class values are the
class upper limits (A = 32e-6 m^3 is the A/B boundary, not A's 16e-6), it has classes A..F only, draws phases from
numpy's global random state (no seed), sums the harmonics in a Python loop (O(N^2): hours for a 2-km road at
5 cm) and generates one track only (no left/right model); GPL-3 licensed against this project's MIT.
"""
import numpy as np
from scipy.special import k1

from .road import GridRoad, envelope as envelope_filter

N0 = 0.1                    # cycles/m, reference spatial frequency
WAVINESS = 2.0              # w, the exponent of the displacement PSD
BAND = (0.011, 2.83)        # cycles/m, ISO 8608's classification band: generated content
CLASSES = {c: 16e-6 * 4.0 ** k for k, c in enumerate("ABCDEFGH")}     # m^3, G_d(n0), geometric class mean
CLASS_FACTOR = 2.0          # class limits: mean / 2 .. mean * 2
TRACKS = ("identical", "independent", "coherent")
TRACK_SPACING = 1.9         # m, assumed: between the wheel paths, the dual centres of the drive (1.84 m) and
#                             trailer (1.97 m) axles (seed Table C-1); the steer axle's 2.12 m is within 0.12 m
DX = 0.05                   # m, grid spacing along the road
START_X = 5.0               # m, the profile's first point ahead of the steer axle's start
FADE_M = 15.0               # m, raised-cosine fade at either end


def psd(iso_class, n):
    """ISO 8608 displacement PSD G_d(n) (m^3) of class `iso_class` (A..H) at spatial frequencies n (cycles/m)."""
    return CLASSES[iso_class] * (np.asarray(n, np.float64) / N0) ** -WAVINESS


def coherence(n, separation=TRACK_SPACING):
    """gamma(n) = 2 pi n B K_1(2 pi n B): the isotropic surface's cross-spectrum over auto-spectrum (module doc)."""
    a = 2.0 * np.pi * np.asarray(n, np.float64) * separation
    with np.errstate(invalid="ignore", over="ignore"):
        g = a * k1(a)
    return np.where(a > 0.0, np.nan_to_num(g, nan=0.0), 1.0)


def profile(iso_class, length, seed, tracks="coherent", dx=DX, separation=TRACK_SPACING):
    """(x, z_left, z_right) (m) of a random ISO 8608 profile of class `iso_class`, `length` m long at spacing dx,
    from x = 0, unfaded (see `road` for the placed, faded surface)."""
    if iso_class not in CLASSES:
        raise ValueError(f"iso_class = {iso_class!r} is not an ISO 8608 class: valid classes are {list(CLASSES)}")
    if tracks not in TRACKS:
        raise ValueError(f"tracks = {tracks!r} is not known: valid values are {list(TRACKS)}")
    n_pts = int(np.ceil(length / dx)) + 1
    n_fft = n_pts + n_pts % 2
    dn = 1.0 / (n_fft * dx)
    n = np.arange(n_fft // 2 + 1) * dn
    inside = (n >= BAND[0]) & (n <= BAND[1])
    amp = np.zeros_like(n)
    amp[inside] = np.sqrt(2.0 * psd(iso_class, n[inside]) * dn)
    rng = np.random.default_rng(seed)
    left = np.exp(2j * np.pi * rng.random(n.size))
    if tracks == "identical":
        right = left
    else:
        other = np.exp(2j * np.pi * rng.random(n.size))
        g = coherence(n, separation) if tracks == "coherent" else np.zeros_like(n)
        right = g * left + np.sqrt(1.0 - g * g) * other
    scale = 0.5 * n_fft * amp       # irfft(c)[m] = (1/N) sum c_k e^(i 2 pi k m / N) (+ conjugates)
    z_l = np.fft.irfft(scale * left, n_fft)[:n_pts]
    z_r = np.fft.irfft(scale * right, n_fft)[:n_pts]
    return np.arange(n_pts) * dx, z_l, z_r


def road(iso_class, length, seed, tracks="coherent", dx=DX, separation=TRACK_SPACING, envelope=0.0):
    """GridRoad of an ISO 8608 profile: `length` m from START_X, faded in and out over FADE_M (module doc),
    averaged over the tire's contact length `envelope` (m; vehicle/road.py envelope; 0: the point contact).
    The grid's rows are the right and left wheel paths at y = -/+ 0.5 m, held beyond (every tire of the vehicle
    runs at |y| >= 0.75 m: each sees its own track's profile); identical tracks: one row."""
    x, z_l, z_r = profile(iso_class, length, seed, tracks, dx, separation)
    fade = np.ones_like(x)
    for edge in (x, x[-1] - x):
        ramp = edge < FADE_M
        fade[ramp] *= 0.5 * (1.0 - np.cos(np.pi * edge[ramp] / FADE_M))
    z = (z_l * fade)[:, None] if tracks == "identical" else np.column_stack([z_r * fade, z_l * fade])
    return GridRoad(START_X, dx, -0.5, 1.0, envelope_filter(z, dx, envelope))


def measured_psd(z, dx, segment_m=200.0):
    """(n cycles/m, one-sided PSD m^3) of a profile z sampled every dx m: Welch's method, Hann windows of
    segment_m with half overlap (scipy.signal.welch)."""
    from scipy.signal import welch
    nper = min(z.size, int(round(segment_m / dx)))
    return welch(z, fs=1.0 / dx, nperseg=nper, detrend="constant")


def fitted_gd_n0(n, g, band=BAND):
    """G_d(n0) (m^3) of the fixed-slope (w = 2) line through a measured PSD g(n) over `band`: the mean of
    g(n) (n/n0)^w over the band's frequency bins (unbiased, unlike a mean of logs of a noisy estimate)."""
    sel = (n >= band[0]) & (n <= band[1])
    return float(np.mean(g[sel] * (n[sel] / N0) ** WAVINESS))


def classify(gd_n0):
    """The ISO 8608 class whose limits contain G_d(n0) (m^3) (class limits at a factor 2 around each mean)."""
    for c, mean in CLASSES.items():
        if gd_n0 < mean * CLASS_FACTOR:
            return c
    return "H"
