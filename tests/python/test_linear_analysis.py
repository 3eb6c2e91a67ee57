"""The closed-loop linear analysis (`fmu-export analyze`) against co-simulations of the two FMUs with
the averaged amplifier, test stand and RSM, at 0 and 3600 rpm:

- after a small kick, the dominant mode fitted from the sensor signals by the matrix pencil method
  (written here) has the frequency (within 1%) and growth rate (within 5%) of the linear loop's
  least damped eigenvalue, at three gain points near each machine's flexible stability boundary
  per speed. At standstill the kick is a current pulse on the first radial channel and the fit's
  window starts when the least damped mode has outgrown the others by 1e3; at speed it is a
  current burst that whirls with the mode at its frequency, exciting it alone, and the fit takes
  the first window in which no other pole carries a hundredth of its energy (the inner damping's
  friction law does not superpose: a mode of comparable size beside it, its whirl partner above
  all, changes its decay);
- the linear sensitivity G_s peaks within 0.5 dB and 2% in frequency of the stepped-sine
  measurement (rotoramb.scenarios.sensitivity) around the peak, test stand and RSM;
- the eigenvalue stability map of each machine equals the co-simulated one (the stability-map
  scenario's quick grid) except within one grid cell of the boundary;
- bad input is refused naming the option, and an unstable loop is a result naming its modes.

The co-simulations use `integrator.max_step` = 10 us: the rotor FMU's integrator converges to the
exact flow as the step shrinks, and at its default step (T2) it adds numerical damping to the
flexible modes (test stand, 852 Hz mode near the boundary: growth rate -7.3 1/s at 100 us, -6.4 at
20 us, the exact loop's -6.0). The kicks are small (3 mA for 1 ms; 1 mA for four periods) so that
the amplifier's voltage limit, which the linear model leaves out, is never reached.
"""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
from conftest import EXAMPLES, exported
from rotoramb import fmus, linear
from rotoramb.cosim import cosimulate
from rotoramb.scenarios import sensitivity as sens
from rotoramb.scenarios.common import Machine

MAX_STEP = 1e-5
KICK = (3e-3, 1e-3)
BURST = (1e-3, 4)
"""A whirling current burst: its amplitude (A) on each axis and its length in periods."""


def matrix_pencil(y: np.ndarray, dt: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Poles s (1/s) and their energies of a sum of `order` damped exponentials fitted to the rows
    of `y` (channels x samples, spacing dt), by the matrix pencil method (Hua and Sarkar 1990):
    the Hankel matrices of every channel stacked, the dominant right singular subspace V (order
    columns), z = eig(pinv(V[:-1]) V[1:]), s = ln(z) / dt; the amplitudes by least squares."""
    n = y.shape[1]
    L = n // 3
    H = np.vstack([np.lib.stride_tricks.sliding_window_view(row, L + 1) for row in y])
    v = np.linalg.svd(H, full_matrices=False)[2][:order].conj().T
    z = np.linalg.eigvals(np.linalg.pinv(v[:-1]) @ v[1:]).astype(complex)
    Z = z[None, :] ** np.arange(n)[:, None]
    amp = np.linalg.lstsq(Z, y.T.astype(complex), rcond=None)[0]
    energy = (np.abs(amp) ** 2).sum(axis=1) * (np.abs(Z) ** 2).sum(axis=0)
    return np.log(z) / dt, energy


def test_matrix_pencil_recovers_known_damped_sinusoids():
    dt = 1e-4
    t = np.arange(1500) * dt
    s_true = [complex(-6.0, 2 * math.pi * 852.0), complex(-15.3, 2 * math.pi * 72.85)]
    y = np.vstack([1e-6 * np.exp(s_true[0].real * t) * np.cos(s_true[0].imag * t + 0.3)
                   + 3e-5 * np.exp(s_true[1].real * t) * np.sin(s_true[1].imag * t),
                   2e-6 * np.exp(s_true[0].real * t) * np.cos(s_true[0].imag * t - 1.0)])
    s, e = matrix_pencil(y, dt, 8)
    for st in s_true:
        found = s[np.argmin(np.abs(s - st))]
        assert abs(found - st) < 1e-6 * abs(st), (found, st)


def gain_settings(machine: Machine, a_pr: float, b_dif: float) -> dict:
    out = {}
    for b in machine.radial:
        for ax in ("y", "z"):
            out.update({f"{b.name}.{ax}.A_pr": a_pr, f"{b.name}.{ax}.B_dif": b_dif, f"{b.name}.{ax}.C_int": 0.0})
    return out


def kicked_response(name: str, settings: dict, rpm: float, stop: float, whirl: str = "planar",
                    frequency: float = 0.0) -> tuple[np.ndarray, np.ndarray, float]:
    """The sensor signals of every radial channel after the kick: (time, signals, step). The kick
    is a pulse on the first radial channel's y axis; for a forward or backward `whirl` at
    `frequency` (Hz) it is a current burst on both axes of the first bearing that whirls that way
    at that frequency (BURST), so that the mode the fit is after starts alone, its whirl partner
    (the same rotor mode whirling the other way) far below it: the friction law does not
    superpose, and a partner of comparable size changes the mode's decay."""
    m = Machine(EXAMPLES[name])
    fm = exported(name)
    step = m.T2 / 2 if any(b.t0 % m.T2 for b in m.radial) else m.T2
    params = {"amplifier.averaged": True, "imbalance.scale": 0.0, "integrator.max_step": MAX_STEP, **settings}
    w = rpm * math.pi / 30
    if w:
        params.update({"spin.prescribed": True, "spin.initial_speed": w, "drive.speed": w})
    ky, kz = (f"{m.radial[0].name}.{ax}.I_exc" for ax in ("y", "z"))

    def pulse(t0: float, t1: float) -> dict:
        return {ky: KICK[0] if t0 < KICK[1] * (1 - 1e-9) else 0.0}

    def burst(t0: float, t1: float) -> dict:
        t, sign = 0.5 * (t0 + t1), 1.0 if whirl == "forward" else -1.0
        if t >= BURST[1] / frequency:
            return {ky: 0.0, kz: 0.0}
        phase = 2 * math.pi * frequency * t
        return {ky: BURST[0] * math.cos(phase), kz: sign * BURST[0] * math.sin(phase)}

    channels = [f"{b.name}.{ax}" for b in m.radial for ax in ("y", "z")]
    stop = math.ceil(stop / step - 1e-9) * step
    res = cosimulate([fm.rotor, fm.amb], stop_time=stop, step_size=step, record=[f"{c}.Ys" for c in channels], parameters=params,
                     inputs=burst if whirl in ("forward", "backward") else pulse)
    return res.time, np.vstack([res[f"{c}.Ys"] for c in channels]), step


def fitted_dominant(t: np.ndarray, y: np.ndarray, dt: float, start: float, order: int = 16, every: int = 1) -> tuple[complex, float]:
    """The oscillating pole carrying the most fitted energy from `start` on (the kick and the fast
    modes gone), from every `every`-th sample, and the largest energy of another oscillating pole
    relative to its own."""
    sel = t >= start
    s, e = matrix_pencil(y[:, sel][:, ::every], dt * every, order)
    ok = s.imag > 2 * math.pi * 1.0
    s, e = s[ok], e[ok]
    i = np.argmax(e)
    return s[i], max((e[j] / e[i] for j in range(len(s)) if j != i), default=0.0)


# Gain points just inside each machine's flexible boundary (from its linear stability map), per
# speed, where a flexible mode is the least damped one: the test stand's bending modes at 850-1330 Hz
# decay at 2.8 to 9 1/s, the RSM's 381 Hz mode at standstill at 0.5 to 1.5 1/s (its rigid-body modes
# at 9-12 Hz, the least damped ones at its own gains, are next); at 3600 rpm the RSM's least damped
# mode is the 377 Hz backward one (1.0 to 3.5 1/s), 9 Hz from its forward partner.
POINTS = {
    "test-stand": {0.0: [(13500.0, 5.0), (22000.0, 10.0), (26500.0, 15.0)], 3600.0: [(11000.0, 4.0), (14000.0, 6.0), (18000.0, 8.0)]},
    "rsm": {0.0: [(10000.0, 60.0), (20000.0, 60.0), (30000.0, 63.0)], 3600.0: [(10000.0, 50.0), (10000.0, 58.0), (12000.0, 62.0)]},
}

# The fit's sample spacing: at least 2.5 samples per period of the fitted mode's frequency.
FIT_SPACING = {"test-stand": 1e-4, "rsm": 5e-4}


WHIRLING_STARTS = (0.1, 0.2, 0.4, 0.8, 1.6)
"""After a whirling burst the fit starts at the first of these (s) where the mode dominates."""


def fit_window(modes: list[dict], least: dict) -> tuple[float, float]:
    """(start, length) of the fit after a pulse: from when the least damped mode has outgrown the
    others by 1e3 (the inner damping's friction law does not superpose: while another mode is
    comparable in size, it changes the least damped one's apparent decay), for 1.5 time constants
    or 20 periods."""
    others = [m["growth_rate_per_s"] for m in modes
              if m["frequency_hz"] > 0 and abs(m["frequency_hz"] - least["frequency_hz"]) > 0.01 * least["frequency_hz"]]
    gap = least["growth_rate_per_s"] - max(others)
    return min(max(math.log(1e3) / gap, 0.03), 2.0), fit_length(least)


def fit_length(least: dict) -> float:
    return min(max(1.5 / -least["growth_rate_per_s"], 20 / least["frequency_hz"]), 0.5)


def fit_after_burst(t: np.ndarray, y: np.ndarray, dt: float, every: int, length: float) -> tuple[complex, float, float]:
    """After a whirling burst, which excites the mode far above the others (its whirl partner
    among them): the dominant pole of the first window of WHIRLING_STARTS in which no other
    fitted pole carries a hundredth of its energy (a tenth of its amplitude), with that share and
    the window's start; the last window's when none does."""
    for start in WHIRLING_STARTS:
        sel = t <= start + length
        s, second = fitted_dominant(t[sel], y[:, sel], dt, start=start, every=every)
        if second < 1e-2:
            break
    return s, second, start


@pytest.mark.parametrize("name,rpm", [(n, r) for n in POINTS for r in POINTS[n]])
def test_least_damped_mode_matches_the_kicked_cosimulation(name, rpm, tmp_path):
    m = Machine(EXAMPLES[name])
    for a_pr, b_dif in POINTS[name][rpm]:
        settings = gain_settings(m, a_pr, b_dif)
        res = linear.analyze(m.path, tmp_path / f"{a_pr:g}-{b_dif:g}", speeds=f"{rpm}:{rpm}:1", freqs="1:2:2",
                             settings={**settings, "integrator.max_step": MAX_STEP})
        least = res.least_damped(rpm)
        sigma, f = least["growth_rate_per_s"], least["frequency_hz"]
        assert sigma < 0, f"{name} {rpm} rpm ({a_pr}, {b_dif}): the point must be stable: {least}"
        assert f > 100, f"{name} {rpm} rpm ({a_pr}, {b_dif}): a flexible mode must be the least damped one: {least}"
        whirl = least["whirl"] if rpm else "planar"
        if whirl in ("forward", "backward"):
            length = fit_length(least)
            t, y, dt = kicked_response(name, settings, rpm, WHIRLING_STARTS[-1] + length, whirl, f)
            s, second, start = fit_after_burst(t, y, dt, max(1, round(FIT_SPACING[name] / dt)), length)
            assert second < 1e-2, f"{name} {rpm} rpm ({a_pr}, {b_dif}): another pole carries {second:.2e} of the mode's energy"
        else:
            start, length = fit_window([r for r in res.modes if r["speed_rpm"] == rpm], least)
            t, y, dt = kicked_response(name, settings, rpm, start + length, whirl, f)
            s, second = fitted_dominant(t, y, dt, start=start, every=max(1, round(FIT_SPACING[name] / dt)))
        f_fit, sigma_fit = s.imag / (2 * math.pi), s.real
        assert abs(f_fit - f) < 0.01 * f, f"{name} {rpm} rpm ({a_pr}, {b_dif}): {f_fit:.3f} Hz vs linear {f:.3f} Hz"
        assert abs(sigma_fit - sigma) < 0.05 * abs(sigma), \
            f"{name} {rpm} rpm ({a_pr}, {b_dif}): growth rate {sigma_fit:.3f} vs linear {sigma:.3f} 1/s at {f:.1f} Hz"
        print(f"{name} {rpm:g} rpm ({a_pr:g}, {b_dif:g}): fitted {f_fit:.3f} Hz {sigma_fit:.3f} 1/s, "
              f"linear {f:.3f} Hz {sigma:.3f} 1/s {least['whirl']}, window {start:.2f} s + {length:.2f} s, next pole's energy {second:.1e}")


def settle_time(modes: list[dict], rpm: float, f_peak: float) -> float:
    """Five time constants of the least damped mode within a factor 1.5 of the peak frequency (at
    least the scenario's default 0.12 s): the stepped sine's transient after each frequency step
    decays with the loop's own modes (the RSM's 15 Hz modes at about 3.5 1/s need 1.4 s)."""
    near = [m["growth_rate_per_s"] for m in modes
            if m["speed_rpm"] == rpm and f_peak / 1.5 < m["frequency_hz"] < 1.5 * f_peak]
    return max(0.12, 5.0 / -max(near)) if near else 0.12


@pytest.mark.parametrize("name", ["test-stand", "rsm"])
def test_linear_sensitivity_peak_matches_the_stepped_sine(name, tmp_path):
    """Around the linear peak of the first axis (the peak +/- 4%), the stepped sine of the
    sensitivity scenario, settled for five time constants of the loop's modes near the peak: the
    measured peak within 0.5 dB and 2% in frequency of the linear one. The scenario steps at T2,
    which samples a bearing with an offset t0 at the communication point before it (the
    controller FMU warns): both sides take every t0 = 0 here. The peaks lie at the rigid-body
    modes, where the integrator's default step is accurate."""
    from rotoramb.scenarios.common import Context

    m = Machine(EXAMPLES[name])
    axis = f"{m.radial[0].name}.y"
    offsets = {f"{b.name}.t0": 0.0 for b in m.radial if b.t0}
    for rpm in (0.0, 3600.0):
        res = linear.analyze(m.path, tmp_path / f"lin-{rpm:g}", speeds=f"{rpm}:{rpm}:1", freqs="5:4000:400:log", settings=offsets)
        f, g = res.sensitivity_of(rpm, axis)
        k = int(np.argmax(g))
        freqs = list(f[k] * np.linspace(0.96, 1.04, 9))
        settle = settle_time(res.modes, rpm, f[k])
        ctx = Context(machine=m.path, out=tmp_path / f"sine-{rpm:g}", quick=True, progress=False)
        rows = sens.measure(ctx, m, exported(name), axis, freqs, rpm * math.pi / 30, 0.02 * m.radial[0].magnet.I0,
                            {"amplifier.averaged": True, **offsets}, settle=settle, max_run=max(1.5, 2 * settle + 0.5))
        measured = max(rows, key=lambda r: r["Gs_abs"])
        # The linear response at the stepped sine's exact frequencies (moved to whole samples).
        exact = linear.analyze(m.path, tmp_path / f"lin-exact-{rpm:g}", speeds=f"{rpm}:{rpm}:1",
                               freqs=",".join(repr(r["f_hz"]) for r in rows), settings=offsets)
        fe, ge = exact.sensitivity_of(rpm, axis)
        for r, gl in zip(rows, ge):
            assert abs(r["Gs_db"] - 20 * math.log10(gl)) < 0.5, f"{name} {rpm} rpm {r['f_hz']:.1f} Hz: {r['Gs_db']:.2f} dB vs linear {20 * math.log10(gl):.2f} dB"
        assert abs(measured["Gs_db"] - 20 * math.log10(g[k])) < 0.5, (measured, g[k])
        assert abs(measured["f_hz"] - f[k]) < 0.02 * f[k], (measured["f_hz"], f[k])
        print(f"{name} {rpm:g} rpm: stepped sine {measured['Gs_db']:.2f} dB at {measured['f_hz']:.2f} Hz "
              f"(settled {settle:.2f} s), linear {20 * math.log10(g[k]):.2f} dB at {f[k]:.2f} Hz")


@pytest.mark.parametrize("name", ["test-stand", "rsm"])
def test_linear_stability_map_equals_the_cosimulated_one_but_at_the_boundary(name, tmp_path):
    """Each machine's map on the scenario's quick grid (9 x 7, averaged amplifiers): the
    eigenvalue map classifies every point as the co-simulations do, except within one grid cell of
    the eigenvalue boundary."""
    from rotoramb.scenarios import stability_map as sm
    from rotoramb.scenarios.common import Context

    m = Machine(EXAMPLES[name])
    a, b = sm.default_grid(m, quick=True)
    params = {"amplifier.averaged": True}
    ctx = Context(machine=m.path, out=tmp_path / "out", progress=False)
    sim = sm.as_grid(sm.simulate_map(ctx, m, sm.MapSettings(a, b, stop_time=0.15, parameters=params)), a, b)
    lin = sm.linear_map(m, tmp_path / "linear", a, b, params) < 1.0
    assert 3 <= lin.sum() <= lin.size - 3, lin.astype(int)
    assert sm.disagreements(sim, lin) == [], (sim.astype(int), lin.astype(int))


def run_analyze(*args: str) -> subprocess.CompletedProcess:
    fmus.build()
    return subprocess.run([str(fmus.EXPORTER), "analyze", *args], capture_output=True, text=True)


def test_an_unstable_loop_is_a_result_and_bad_options_are_named(tmp_path):
    machine = str(EXAMPLES["test-stand"])
    proc = run_analyze(machine, "--speeds", "0:0:1", "--freqs", "1:2:2", "--set", "lower.y.A_pr=2000", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert "UNSTABLE" in proc.stdout and "unstable:" in proc.stdout, proc.stdout
    res = linear.read(tmp_path)
    assert res.radius[0]["spectral_radius"] > 1 and not res.radius[0]["stable"]
    for option, value, needle in [("--speeds", "0:100", "--speeds"), ("--map", "1:2:3", "--map"), ("--set", "A_pr", "--set"),
                                  ("--freqs", "0:10:5", "--freqs"), ("--set", "nosuch.var=1", "neither FMU")]:
        proc = run_analyze(machine, option, value)
        assert proc.returncode != 0 and needle in proc.stderr, (option, value, proc.stderr)
    proc = run_analyze(machine, "--set", "upper.z.I0=5")
    assert proc.returncode != 0 and "bearing `upper`" in proc.stderr, proc.stderr


@pytest.mark.parametrize("f_probe", [75.0, 20.0])
def test_the_controllers_probe_measures_the_linear_sensitivity(f_probe, tmp_path):
    """The controller FMU's sine generator on the test stand's lower.y (2% of I0, linear regime)
    through a campaign case at 3300 rpm, its I* line fitted by the features (`Ys`/`I` probe
    lines, Hann-tapered least squares beside 1x-3x): |I*(f_p)| / amplitude is the ISO 14839-3
    sensitivity G_s, against the exact discrete-time loop of `analyze` at f_p within 1% (the
    window starts 0.7 s after the probe, 20 time constants of the loop's slowest mode near
    these frequencies)."""
    from rotoramb import features as feats
    from rotoramb.campaign import tasks
    from rotoramb.campaign.spec import expand, load_spec

    m = Machine(EXAMPLES["test-stand"])
    offsets = {f"{b.name}.t0": 0.0 for b in m.radial if b.t0}
    amplitude = 0.02 * m.radial[0].magnet.I0
    spec = tmp_path / "probe.toml"
    params = "\n".join(f'"{k}" = {v}' for k, v in {**offsets, "lower.y.probe.amplitude": amplitude,
                                                      "lower.y.probe.frequency": f_probe}.items())
    spec.write_text(f'name = "probe"\nmachine = "{m.path}"\n[signature]\nrun_in = 0.5\nduration = 0.9\nsettle = 0.2\n'
                    f'[signature.parameters]\n{params}\n[operating]\nspeed_rpm = [3300]\n')
    fm = exported("test-stand")
    case = expand(load_spec(spec), (fm.rotor, fm.amb)).cases[0]
    res = tasks.run_case_from_start(case, (fm.rotor, fm.amb), m.path.read_text(), keep_recording=True)
    measured = res["signature"]
    gs_probe = measured["lower.y.I_probe1_amp_A"] / amplitude
    lin = linear.analyze(m.path, tmp_path / "lin", speeds="3300:3300:1", freqs=f"{f_probe!r},{2 * f_probe!r}", settings=offsets)
    _, g = lin.sensitivity_of(3300.0, "lower.y")
    assert gs_probe == pytest.approx(float(g[0]), rel=0.01), (gs_probe, float(g[0]))
    assert feats.probes_of(case.group.start_values) == (feats.Probe("lower.y", amplitude, f_probe),)
    print(f"probe {f_probe} Hz: |G_s| measured {gs_probe:.4f}, linear {float(g[0]):.4f}")
