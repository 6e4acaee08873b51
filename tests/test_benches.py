"""Physics checks of the chapter-4 benches (pneumatics/benches.py) and of the `semiroll bench` CLI."""
import numpy as np
import pytest

from maneuvers.cli import main
from pneumatics import benches as B
from pneumatics.airspring import TRACTOR_AIRSPRING, area
from pneumatics.gas import Gas
from pneumatics.units import IN, PSI

GAS = Gas()
AIRSPRING_HEADER = "time_s,height_m,pressure_pa,temperature_k,force_n,volume_m3"


# ------------------------------------------------------------------------------------------------ airspring
def test_airspring_adiabatic_keeps_p_V_gamma():
    r = B.airspring(ks=0.0)
    inv = r["pressure_pa"] * r["volume_m3"] ** GAS.gamma
    assert np.max(np.abs(inv / inv[0] - 1.0)) < 1e-6
    assert r.meta["pressure_swing_psi"] > 20.0          # the test is not vacuous: 1 in on 10.5 in moves p a lot


def test_airspring_isothermal_keeps_p_V():
    r = B.airspring(ks=1e6)
    inv = r["pressure_pa"] * r["volume_m3"]
    assert np.max(np.abs(inv / inv[0] - 1.0)) < 1e-4
    assert np.max(np.abs(r["temperature_k"] - GAS.T_ext)) < 0.05


def test_airspring_force_is_gauge_pressure_times_effective_area():
    r = B.airspring()
    c = TRACTOR_AIRSPRING.coeffs()
    Ae = np.array([area(c, h) for h in r["height_m"]])
    expect = (r["pressure_pa"] - GAS.p_atm) * Ae
    np.testing.assert_allclose(r["force_n"], expect, rtol=1e-12, atol=1e-9)
    # Table 4-2 set-up: 12001 samples at 1 ms, start at 70 psig and 10.5 in
    assert len(r["time_s"]) == 12001
    assert r["pressure_pa"][0] == pytest.approx(GAS.p_atm + 70 * PSI)
    assert r["height_m"][0] == pytest.approx(10.5 * IN)


def test_airspring_default_heat_transfer_shows_hysteresis_shrinking_with_frequency():
    loops = B.airspring_loops(freqs=(0.1, 1.0), periods=2)
    hy = loops.meta["hysteresis_lbf"]
    assert hy["f0.1"] > hy["f1"] > 0.0     # seed §4.2.4 / eq. 46: larger loops at lower frequency


# ------------------------------------------------------------------------------------------------ valve
def test_valve_dead_band_and_hadley_asymmetry():
    r = B.valve()
    x = r["deflection_m"]
    for vname, db in r.meta["dead_band_m"].items():
        inside = np.abs(x) <= 0.5 * db
        assert inside.sum() >= 3
        for pg in r.meta["pressures_psig"]:
            m = r[f"mdot_{vname}_{pg:g}psig_kgs"]
            assert np.all(m[inside] == 0.0)
            assert np.all(m >= 0.0)                       # positive out of port A on both sides
            assert np.all(m[np.abs(x) > 0.5 * db + 0.01 * IN] > 0.0)
    i_plus = np.argmin(np.abs(x - IN))
    i_minus = np.argmin(np.abs(x + IN))
    for pg in r.meta["pressures_psig"]:
        m = r[f"mdot_hadley_500_{pg:g}psig_kgs"]
        assert m[i_minus] > m[i_plus] > 0.0               # Hadley exhausts faster than it fills
    m36, m65 = r["mdot_hadley_500_36psig_kgs"], r["mdot_hadley_500_65psig_kgs"]
    assert np.all(m65[m36 > 0] > m36[m36 > 0])            # more flow at higher port-A pressure


# ------------------------------------------------------------------------------------------------ pipes
def test_pipe_step_fills_tank_and_wider_pipe_fills_faster():
    cases = ((0.004, 2.0), (0.006, 2.0), (B.BORE_BALANCED, 2.0))
    r = B.pipe_step(cases=cases)
    p_src = r["source_pa"][-1]
    assert p_src == pytest.approx(GAS.psig(100.0))
    cols = [c["column"] for c in r.meta["cases"]]
    wide = r[cols[-1]]
    assert abs(wide[-1] - p_src) / p_src < 0.005          # 10.16 mm x 2 m: within 0.5 % at 3 s
    assert np.all(wide <= p_src * (1 + 1e-9))             # no overshoot into a rigid tank through a resistive pipe
    # larger diameter fills faster: the tank pressure is ordered at every time and the times to 10/50/90 % are
    # monotone (inf = not reached within 3 s)
    P = np.vstack([r[c] for c in cols])
    assert np.all(np.diff(P, axis=0) >= -1e-6)
    frac = (P - GAS.p_atm) / (p_src - GAS.p_atm)
    t = r["time_s"]
    for lvl in (0.1, 0.5, 0.9):
        tl = [t[np.argmax(f >= lvl)] if np.any(f >= lvl) else np.inf for f in frac]
        assert tl[0] >= tl[1] >= tl[2]
        assert np.isfinite(tl[2])
    t90 = [r.meta["t90_s"][c[len("tank_pa_"):]] for c in cols]
    assert t90[0] >= t90[1] > t90[2]
    t10 = [t[np.argmax(f >= 0.1)] for f in frac]
    assert t10[0] > t10[1] > t10[2]


def test_pipe_sine_outlet_amplitude_not_above_inlet():
    r = B.pipe_sine(t_end=4.0)
    amp = r.meta["amp_kgs"]
    assert np.max(np.abs(r["inflow_kgs"])) == pytest.approx(amp, rel=1e-6)
    last = r["time_s"] >= 0.5                                # past the start-up of the pipe (ms)
    assert np.max(np.abs(r["outlet_mdot_kgs"][last])) <= amp * (1 + 1e-9)
    assert r.meta["outlet_amplitude_ratio"] <= 1.0
    # the tank (port 2) swings as much as the inlet at 0.25 Hz: the pipe is quasi-static
    assert r.meta["outlet_pressure_swing_psi"] == pytest.approx(r.meta["inlet_pressure_swing_psi"], rel=0.01)
    # started at 43.3 psig (taken as gauge)
    assert r["inlet_pa"][0] == pytest.approx(GAS.psig(43.3))


def test_pipe_attenuation_grows_with_length():
    r = B.pipe_attenuation(lengths=(1.0, 5.0, 20.0))
    for f in r.meta["freqs_hz"]:
        ratio = r[f"ratio_{f:g}hz"]
        assert np.all(ratio <= 1.0)
        assert np.all(np.diff(ratio) < 0.0)
    # at 0.25 Hz the pipe only stores gas: the ratio is close to V_tank / (V_tank + V_pipe)
    np.testing.assert_allclose(r["ratio_0.25hz"], r["quasi_static_ratio"], atol=0.02)
    # at 5 Hz a 20 m pipe attenuates more than at 0.25 Hz
    assert r["ratio_5hz"][-1] < r["ratio_0.25hz"][-1]


# ------------------------------------------------------------------------------------------------ suspension
def test_half_suspension_bump_raises_middle_then_rear_pressure():
    r = B.half_suspension()
    t = r["time_s"]
    p0 = GAS.psig(70.0)
    pm, pr = r["pressure_mid_pa"], r["pressure_rear_pa"]
    before = t < 0.5
    assert np.max(np.abs(pm[before] - p0)) < 1.0             # static equilibrium holds (Pa)
    assert np.max(np.abs(r["deflection_mid_m"][before])) < 1e-9
    on_mid = (t >= 0.5) & (t <= 0.56)
    assert np.max(pm[on_mid]) > p0 + 10 * PSI                # the middle airspring is compressed
    assert np.max(r["deflection_mid_m"][on_mid]) > 1.0 * IN
    between = (t > 0.5) & (t < 0.82)
    assert np.max(pr[between]) > p0 + 1 * PSI                 # air flows into the interconnected rear spring
    assert np.max(r["valve_mdot_kgs"][between]) > 0.0         # the valve fills past its dead band
    on_rear = (t >= 0.82) & (t <= 0.88)
    assert np.max(pr[on_rear]) > p0 + 10 * PSI
    # both springs end balanced with each other (interconnected through the valve's port A)
    assert abs(pm[-1] - pr[-1]) < 0.05 * PSI


def test_raise_lower_moves_body_and_ends_at_other_pressure():
    r = B.raise_lower(t_end=12.0)
    h0 = TRACTOR_AIRSPRING.design_height
    p0 = r["raise_pressure_pa"][0]
    assert r["raise_height_m"][-1] > h0 + 1.0 * IN
    assert r["lower_height_m"][-1] < h0 - 0.5 * IN
    # static start: 8000 lb on four springs at 11 in
    assert (p0 - GAS.p_atm) / PSI == pytest.approx(r.meta["p0_psig"])
    # the seed's observation: the end pressure differs from the start because A_e changes with height
    c = TRACTOR_AIRSPRING.coeffs()
    for run in ("raise", "lower"):
        h_end = r[f"{run}_height_m"][-1]
        F = 4 * (r[f"{run}_pressure_pa"][-1] - GAS.p_atm) * area(c, h_end)
        assert F == pytest.approx(r.meta["sprung_mass_kg"] * 9.80665, rel=0.01)   # body at rest again
    assert r["raise_pressure_pa"][-1] > p0 > r["lower_pressure_pa"][-1]


# ------------------------------------------------------------------------------------------------ CLI
def test_cli_airspring_writes_csv(tmp_path, capsys):
    assert main(["bench", "airspring", "--out", str(tmp_path)]) == 0
    path = tmp_path / "airspring.csv"
    lines = path.read_text().splitlines()
    assert lines[0] == AIRSPRING_HEADER
    assert len(lines) == 1 + 12001                          # 3 periods of 0.25 Hz at 1 ms, t = 0 included
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (12001, 6)
    assert data[-1, 0] == pytest.approx(12.0)
    assert (tmp_path / "airspring.png").stat().st_size > 10000
    assert (tmp_path / "airspring_loops.csv").exists()
    assert str(path) in capsys.readouterr().out


def test_cli_airspring_overrides(tmp_path):
    assert main(["bench", "airspring", "--freq", "1", "--amp-in", "0.5", "--h0-in", "11", "--p0-psig", "40",
                 "--ks", "0", "--out", str(tmp_path)]) == 0
    data = np.loadtxt(tmp_path / "airspring.csv", delimiter=",", skiprows=1)
    assert data.shape == (3001, 6)
    assert data[0, 1] == pytest.approx(11 * IN)
    assert data[0, 2] == pytest.approx(GAS.psig(40.0))


@pytest.mark.parametrize("args, option", [
    (["--freq", "0"], "--freq"),
    (["--freq", "nan"], "--freq"),
    (["--amp-in", "-1"], "--amp-in"),
    (["--h0-in", "16"], "--h0-in"),            # 16 + 1 > 16.5
    (["--h0-in", "8.0"], "--h0-in"),           # 8 - 1 < 7.6
    (["--p0-psig", "-14.7"], "--p0-psig"),
    (["--ks", "-2"], "--ks"),
    (["--freq", "abc"], "--freq"),
])
def test_cli_bad_values_exit_2_with_one_line(tmp_path, capsys, args, option):
    with pytest.raises(SystemExit) as e:
        main(["bench", "airspring", *args, "--out", str(tmp_path)])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert option in err
    assert "Traceback" not in err
    if option != "--freq" or args[1] == "0":
        assert "range" in err
    assert not (tmp_path / "airspring.csv").exists()


def test_cli_freq_zero_exit_code(tmp_path):
    with pytest.raises(SystemExit) as e:
        main(["bench", "airspring", "--freq", "0", "--out", str(tmp_path)])
    assert e.value.code == 2


def test_cli_override_on_other_bench_is_rejected(tmp_path):
    with pytest.raises(SystemExit) as e:
        main(["bench", "valve", "--freq", "1", "--out", str(tmp_path)])
    assert e.value.code == 2
