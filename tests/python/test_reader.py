"""The Python reader (python/millsim) against the run file it reads, through h5py directly:
   test_reader.py RUN.h5 WORKDIR   (millsim importable: installed, or PYTHONPATH=python)"""
import os
import shutil
import signal
import subprocess
import sys

import h5py
import numpy as np

import millsim

path, work = sys.argv[1], sys.argv[2]
run = millsim.open(path)
with h5py.File(path, "r") as f:
    raw = f["impacts"][()]
    e_d = f["summary/E_d_W"][()]
    real_in_window = int(f["summary/impacts"][()])
    measured = f["summary/measured_s"][()]

# The summary: the file's numbers, with their units.
assert run.summary["E_d_W"] == e_d and run.summary["E_d_W"].unit == "W"
assert run.summary["collision_rate_per_s"].unit == "1/s" and run.summary["n_balls"].unit == "1"
assert isinstance(run.summary["engine"], str) and run.attrs["engine"] == run.summary["engine"]
assert run.attrs["millsim_commit"] and run.attrs["compiler"]
assert run.finished

# The window: its real impacts are the summary's count, and all its impacts give E_d.
t0, t1 = run.window
real = run.impacts(real=True, as_frame=False)
assert len(real) == real_in_window, (len(real), real_in_window)
assert (real["v_n_m_s"] >= float(run.summary["real_impact_speed_m_s"])).all()
every = run.impacts(as_frame=False)
assert abs(every["dissipated_J"].sum() / measured - e_d) <= 1e-9 * e_d
assert every["t"].min() >= t0 and every["t"].max() <= t1
assert len(run.impacts(start=0.0, stop=np.inf, as_frame=False)) == len(raw)
assert run.impact_units["v_n_m_s"] == "m/s" and run.impact_units["t"] == "s"

# The users' words: the stress frequency is the collision rate, the stress-energy distribution the
# energy spectrum, the specific power E_d per kg of balls, the dose E_d t per g of powder.
assert run.stress_frequency == run.summary["collision_rate_per_s"]
assert run.stress_energy_distribution is run.spectra["energy"]
m_b_kg = float(run.summary["total_ball_mass_g"]) / 1e3
assert abs(run.specific_power["W_per_kg_balls"] - e_d / m_b_kg) <= 1e-12 * e_d / m_b_kg
m_p_g = float(run.summary["powder_mass_g"])
if m_p_g > 0:
    dose = run.energy_dose(30)
    assert dose.unit == "J/g" and abs(dose - e_d * 1800 / m_p_g) <= 1e-9 * dose, (dose, e_d * 1800 / m_p_g)

# Spectra sum to one; frames have one row per time.
assert abs(run.spectra["energy"]["fraction_of_impacts"].sum() - 1) < 1e-12
assert run.frames["position_m"].shape == (len(run.frames["time_s"]), run.summary["n_balls"], 3)

# A file of millsim 0.1.0 (v_n, v_t) reads with the new names; a killed run's file (frames not
# yet written are NaN, no summary) reads what it has.
old = os.path.join(work, "old.h5")
shutil.copy(path, old)
with h5py.File(old, "a") as f:
    a = f["impacts"][()]
    names = ["v_n" if n == "v_n_m_s" else "v_t" if n == "v_t_m_s" else n for n in a.dtype.names]
    del f["impacts"]
    f["impacts"] = a.astype(np.dtype([(n, a.dtype[k]) for k, n in enumerate(names)]))
    del f["summary"]
    t = f["frames/time_s"]
    t[-2:] = np.nan
o = millsim.open(old)
assert not o.finished and o.summary == {}
b = o.impacts(as_frame=False)
assert "v_n_m_s" in b.dtype.names and (b["v_n_m_s"] == raw["v_n_m_s"]).all()
assert len(o.frames["time_s"]) == len(run.frames["time_s"]) - 2 and o.frames["position_m"].shape[0] == len(o.frames["time_s"])
try:
    o.window
    raise AssertionError("a run without a summary has no window")
except ValueError as e:
    assert "did not finish" in str(e)

# A file killed after streaming (marked open for writing, not in SWMR mode): the error names
# h5clear and --resume. Made by a process that writes a file as HDF5's latest format and dies
# without closing it.
marked = os.path.join(work, "killed_after_streaming.h5")
script = f"import h5py, os, signal; f = h5py.File({marked!r}, 'w', libver='latest'); f['impacts'] = [1.0]; f.flush(); os.kill(os.getpid(), signal.SIGKILL)"
assert subprocess.run([sys.executable, "-c", script]).returncode == -signal.SIGKILL
try:
    millsim.open(marked)
    raise AssertionError("a file marked open for writing outside SWMR mode opened")
except OSError as e:
    assert f"h5clear -s {marked}" in str(e) and f"millsim run --resume {marked}" in str(e), str(e)

try:
    import pandas  # noqa: F401
    df = run.impacts(real=True)
    assert len(df) == real_in_window and set(df["kind"].unique()) <= set(millsim.KIND_NAMES.values())
    print("pandas: DataFrame checked")
except ImportError:
    assert isinstance(run.impacts(), np.ndarray)
print(f"python reader ok: {run!r}")
