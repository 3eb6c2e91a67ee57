"""The ROSS side of scripts/bench: the rotors of rotor-model/benches/ross_cases.rs built in ROSS
(ross-rotordynamics) and timed with time.perf_counter, printing the same machine-readable lines:

    modal case=<name> elements=<n> dofs=<n> runs=<n> median_s=<t> min_s=<t> max_s=<t>
    campbell case=<name> speeds=<n> runs=<n> median_s=<t> ...
    freq case=<name> rpm=<r> w=<w1>,...,<w6>   (the first six lateral natural frequencies, rad/s)
    linear case=friswell48 path=<default|pseudomodal> modes=<n> runs=<n> median_s=<t> ... <amplitudes>

The linear case is the unbalance time response of examples/bench/friswell-linear.toml (see
LINEAR below): `run_time_response` on the full model (its default, scipy's lsim) and with
Newmark on the pseudo-modal reduction that keeps the same 14 lateral modes per plane as ours;
the amplitudes are the 1x harmonic of y and z at both disks over the last quarter second.

Runs under the .venv-ross interpreter (Python >= 3.13) that scripts/bench makes:

    .venv-ross/bin/python scripts/rotoramb/bench_ross.py [case ...]

Each figure is the median of at least five runs after a warm-up; runs that take less than a
couple of seconds in all are repeated up to that budget.
"""
import os
import sys
import time
import warnings

import numpy as np

from machine_load import Load  # scripts/rotoramb/, this script's folder

# ross imports ccp, whose CoolProp complains (from C, on both streams) about a missing REFPROP
# library on import: silence the two file descriptors while importing.
_saved = [os.dup(1), os.dup(2)]
_null = os.open(os.devnull, os.O_WRONLY)
sys.stdout.flush()
sys.stderr.flush()
os.dup2(_null, 1)
os.dup2(_null, 2)
try:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import ross as rs
        from ross.materials import steel  # E = 211 GPa, G = 81.2 GPa, rho = 7810 kg/m^3
finally:
    sys.stdout.flush()
    sys.stderr.flush()
    os.dup2(_saved[0], 1)
    os.dup2(_saved[1], 2)
    os.close(_null)

warnings.simplefilter("ignore")  # ross's mode classification divides by zero on some modes

BUDGET = 2.0
CASES = [("friswell6", (2, 2, 2)), ("friswell48", (16, 16, 16)), ("uniform500", (167, 167, 166))]


def friswell(elements):
    """Friswell 5.9.1 as ross/tests/test_examples.py builds it (rotor_example1), with the shaft as
    three 0.5 m sections of the given element counts so that the disks sit on nodes."""
    shaft = []
    for count in elements:
        shaft += [rs.ShaftElement(L=0.5 / count, idl=0, odl=0.05, material=steel) for _ in range(count)]
    for i, e in enumerate(shaft):
        e.n = i
    n0, n1 = elements[0], elements[0] + elements[1]
    disks = [
        rs.DiskElement.from_geometry(n=n0, material=steel, width=0.07, i_d=0.05, o_d=0.28),
        rs.DiskElement.from_geometry(n=n1, material=steel, width=0.07, i_d=0.05, o_d=0.35),
    ]
    bearings = [
        rs.BearingElement(n=0, kxx=1e6, kyy=1e6, cxx=0, cyy=0),
        rs.BearingElement(n=len(shaft), kxx=1e6, kyy=1e6, cxx=0, cyy=0),
    ]
    return rs.Rotor(shaft, disks, bearings)


def timed(rotor, f, warm=True):
    """Times f() after a warm-up (numba compiles ross's orbit code on its first call). Rotor.run_modal
    is memoized (methodtools.lru_cache), and run_campbell calls it at each speed, so the cache is
    cleared before every run, outside the timed interval: each run computes from the Rotor."""
    if warm:
        rotor.run_modal.cache_clear()
        f()
    times = []
    load = Load()
    start = time.perf_counter()
    while len(times) < 5 or (time.perf_counter() - start < BUDGET and len(times) < 1001):
        rotor.run_modal.cache_clear()
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return sorted(times), load.fields()


def stats(timing):
    """The fields of a timed line from timed()'s (sorted times, load fields)."""
    times, load = timing
    return f"runs={len(times)} median_s={np.median(times):.6e} min_s={times[0]:.6e} max_s={times[-1]:.6e} {load}"


def is_lateral(shape):
    """Most of the mode's |vector|^2 on the lateral dofs (x, y, alpha, beta of each 6-dof node).
    ROSS's own Shape.mode_type counts entries above 0.08 of the norm, which none reaches on a fine
    mesh (500 elements): every mode there, the torsional one too, comes out "Lateral"."""
    v = np.abs(np.asarray(shape.vector)) ** 2
    n = len(v) // 6 * 6
    per_dof = v[:n].reshape(-1, 6).sum(axis=0)
    return per_dof[[0, 1, 3, 4]].sum() > 0.5 * per_dof.sum()


def lateral(modal, count=6):
    w = [wn for wn, s in zip(modal.wn, modal.shapes) if is_lateral(s)]
    return sorted(w)[:count]


# The linear time-response case, as examples/bench/friswell-linear.toml and
# tests/benches/fmu_suite.rs set it up: 48 elements, bearings of 1 MN/m and LINEAR_DAMPING at both
# ends, 10 um eccentricity on the 350 mm disk, 4000 rpm, 1 s at a 10 kHz output step from rest.
LINEAR = dict(elements=(16, 16, 16), damping=1e4, eccentricity=10e-6, rpm=4000.0, duration=1.0, step=1e-4, modes_per_plane=14)


def friswell_damped(elements, damping):
    rotor = friswell(elements)
    bearings = [rs.BearingElement(n=b.n, kxx=1e6, kyy=1e6, cxx=damping, cyy=damping) for b in rotor.bearing_elements]
    return rs.Rotor(rotor.shaft_elements, rotor.disk_elements, bearings)


def unbalance_force(rotor, t, speed, eccentricity):
    """The disk 2 eccentricity's force m e w^2 (cos w t, sin w t) on x and y of its node (ROSS's spin
    takes x toward y, as ours takes y toward z)."""
    disk = rotor.disk_elements[1]
    force = np.zeros((len(t), rotor.ndof))
    amplitude = disk.m * eccentricity * speed**2
    force[:, rotor.number_dof * disk.n + 0] = amplitude * np.cos(speed * t)
    force[:, rotor.number_dof * disk.n + 1] = amplitude * np.sin(speed * t)
    return force


def harmonic(t, x, w):
    """Amplitude and phase of x = A cos(w t + phase), least squares over the samples."""
    basis = np.column_stack([np.cos(w * t), np.sin(w * t)])
    (a, b), *_ = np.linalg.lstsq(basis, x, rcond=None)
    return np.hypot(a, b), np.arctan2(-b, a)


def disk_amplitudes(rotor, t, yout, speed):
    """1x amplitude and phase of the lateral displacements at both disks over the last quarter second."""
    tail = t >= t[-1] - 0.25
    fields = []
    for i, disk in enumerate(rotor.disk_elements, start=1):
        for axis, name in ((0, "y"), (1, "z")):
            amplitude, phase = harmonic(t[tail], yout[tail, rotor.number_dof * disk.n + axis], speed)
            fields.append(f"amp_disk{i}_{name}={amplitude:.9e} phase_disk{i}_{name}={phase:.9f}")
    return " ".join(fields)


def pseudomodal_modes(rotor, speed, lateral_per_plane):
    """ROSS's pseudo-modal num_modes that keeps the lowest `lateral_per_plane` lateral modes in each
    plane: its basis (the undamped modes on the bearings, ross.model_reduction.PseudoModal) also
    holds axial and torsional modes, which are counted in."""
    from ross.model_reduction import ModelReduction

    basis = ModelReduction(rotor=rotor, speed=speed, method="pseudomodal", num_modes=rotor.ndof).transf_matrix
    energy = np.abs(basis) ** 2
    per_dof = energy[: energy.shape[0] // 6 * 6].reshape(-1, 6, energy.shape[1]).sum(axis=0)
    lateral = per_dof[[0, 1, 3, 4]].sum(axis=0) > 0.5 * per_dof.sum(axis=0)
    return int(np.searchsorted(np.cumsum(lateral), 2 * lateral_per_plane) + 1)


def steady_state(rotor, speed, eccentricity, basis=None):
    """The exact steady 1x response of the model (reduced onto `basis` when given), from
    (K + i w (C + w G) - w^2 M) X = F in the frequency domain: the reference without time
    discretisation. Returns the disk amplitude fields as `disk_amplitudes` prints them."""
    m, c, k = rotor.M(speed), rotor.C(speed) + speed * rotor.G(), rotor.K(speed)
    disk = rotor.disk_elements[1]
    force = np.zeros(rotor.ndof, dtype=complex)
    force[rotor.number_dof * disk.n + 0] = disk.m * eccentricity * speed**2
    force[rotor.number_dof * disk.n + 1] = -1j * disk.m * eccentricity * speed**2
    if basis is None:
        basis = np.eye(rotor.ndof)
    dynamic = basis.T @ (k + 1j * speed * c - speed**2 * m) @ basis
    x = basis @ np.linalg.solve(dynamic, basis.T @ force)
    fields = []
    for i, d in enumerate(rotor.disk_elements, start=1):
        for axis, name in ((0, "y"), (1, "z")):
            value = x[rotor.number_dof * d.n + axis]
            fields.append(f"amp_disk{i}_{name}={abs(value):.9e} phase_disk{i}_{name}={np.angle(value):.9f}")
    return " ".join(fields)


def quiet(f):
    """f() with ROSS's progress prints ("Running direct method") on stdout discarded."""
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        return f()


def linear_case():
    c = LINEAR
    rotor = friswell_damped(c["elements"], c["damping"])
    speed = rpm(c["rpm"])
    t = np.arange(round(c["duration"] / c["step"]) + 1) * c["step"]
    force = unbalance_force(rotor, t, speed, c["eccentricity"])
    modes = pseudomodal_modes(rotor, speed, c["modes_per_plane"])
    paths = {
        "default": lambda: rotor.run_time_response(speed, force, t),
        "pseudomodal": lambda: rotor.run_time_response(
            speed, force, t, method="newmark", model_reduction={"method": "pseudomodal", "num_modes": modes}
        ),
    }
    from ross.model_reduction import ModelReduction

    basis = ModelReduction(rotor=rotor, speed=speed, method="pseudomodal", num_modes=modes).transf_matrix
    print(f"linear case=friswell48 path=steady_full modes={rotor.ndof} dofs={rotor.ndof} "
          f"{steady_state(rotor, speed, c['eccentricity'])}", flush=True)
    print(f"linear case=friswell48 path=steady_reduced modes={modes} dofs={rotor.ndof} "
          f"{steady_state(rotor, speed, c['eccentricity'], basis)}", flush=True)
    for path, run in paths.items():
        result = quiet(run)
        times = timed(rotor, lambda: quiet(run))
        kept = modes if path == "pseudomodal" else rotor.ndof
        print(f"linear case=friswell48 path={path} modes={kept} dofs={rotor.ndof} {stats(times)} "
              f"{disk_amplitudes(rotor, t, result.yout, speed)}", flush=True)


def rpm(r):
    return r * np.pi / 30


def main(argv):
    wanted = lambda name: not argv or any(a in name for a in argv)  # noqa: E731
    print(f"version ross={rs.__version__} numpy={np.__version__} python={sys.version.split()[0]}", flush=True)
    for name, elements in CASES:
        if not wanted(name):
            continue
        rotor = friswell(elements)
        # The frequency checks (enough modes that six lateral ones remain after the torsional and
        # axial ones) are the warm-up of the timed runs.
        for r in (0.0, 4000.0):
            w = lateral(rotor.run_modal(rpm(r), num_modes=24))
            print(f"freq case={name} rpm={r:g} w={','.join(f'{x:.6f}' for x in w)}", flush=True)
        times = timed(rotor, lambda: rotor.run_modal(0.0), warm=False)
        print(f"modal case={name} elements={sum(elements)} dofs={rotor.ndof} {stats(times)}", flush=True)
    if wanted("campbell") or wanted("friswell6"):
        rotor = friswell((2, 2, 2))
        for count in (20, 100):
            speeds = np.linspace(0, rpm(4000), count)
            times = timed(rotor, lambda: rotor.run_campbell(speeds, frequencies=6))
            print(f"campbell case=friswell6 speeds={count} {stats(times)}", flush=True)
    if wanted("linear"):
        linear_case()


if __name__ == "__main__":
    main(sys.argv[1:])
