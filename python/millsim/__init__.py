"""Read millsim run files (HDF5): the summary with units, the impacts of a window, the spectra,
the energy series and the frames.

    import millsim
    run = millsim.open("out/spex8000_soft.h5")
    run.summary["E_d_W"]            # 1.234 (a float; .unit == "W")
    run.impacts(real=True)          # the window's real impacts: a pandas DataFrame when pandas
                                    # is installed, else a numpy structured array

A file whose run was killed opens too (in SWMR read mode): it has impacts and frames up to the
last flush, and no summary.
"""
import numpy as np

try:
    import h5py
except ImportError as e:  # not declared in pyproject.toml (see there): say what to install
    raise ImportError("millsim needs h5py: on Debian apt-get install python3-h5py (and use /usr/bin/python3), "
                      "elsewhere pip install h5py") from e

__version__ = "0.2.0"
__all__ = ["open", "Run", "Quantity", "Count", "KIND_NAMES", "NOT_REAL_FLAGS", "RENAMED_FIELDS"]

#: /impacts' `kind` codes.
KIND_NAMES = {0: "ball_ball", 1: "ball_side", 2: "ball_cap"}
#: `flags` bits of the contacts each engine treated as the same contact going on: 2 a soft contact's
#: reload without separating, 4 a collision the event engine's TC rule made elastic. Real impacts
#: are told by their approach speed (the summary's `real_impact_speed_m_s`); files written before
#: that key existed told them by these flags, and are read so.
NOT_REAL_FLAGS = 2 | 4
#: Fields renamed in millsim 0.2.0 (old name -> new): files of 0.1.0 read with the new names.
RENAMED_FIELDS = {"v_n": "v_n_m_s", "v_t": "v_t_m_s"}


def _text(x):
    if isinstance(x, bytes):
        return x.decode("utf-8")
    if isinstance(x, np.ndarray) and x.dtype.kind in "SO":
        return [_text(v) for v in x.tolist()]
    return x


class Quantity(float):
    """A summary number with its unit (`.unit`, e.g. "W"; "1" for a ratio)."""

    def __new__(cls, value, unit):
        q = super().__new__(cls, value)
        q.unit = unit
        return q

    def __repr__(self):
        return f"{float(self)!r} {self.unit}"


class Count(int):
    """A summary count (`.unit` is "1")."""

    def __new__(cls, value, unit="1"):
        q = super().__new__(cls, value)
        q.unit = unit
        return q


def _open_h5(path):
    try:
        return h5py.File(path, "r")
    except OSError:  # a killed run's file is still marked open for writing
        pass
    try:
        return h5py.File(path, "r", swmr=True)  # killed while streaming: in SWMR mode, readable as it is
    except OSError as e:
        if "not already open for SWMR writing" not in str(e):
            raise
        # Killed after streaming, while the summary was written (docs/usage.md, crash safety):
        # consistent, but marked open for writing outside SWMR mode, which HDF5 will not open.
        raise OSError(
            f"{path}: the run was killed while writing its summary, and HDF5 still marks the file open for "
            f"writing; clear the mark with `h5clear -s {path}` to read what it holds, or finish the run with "
            f"`millsim run --resume {path}`"
        ) from e


def _columns(group):
    return {k: group[k][()] for k in group if isinstance(group[k], h5py.Dataset)}


class Run:
    """One run file. Attributes are read when the file is opened; impacts and frames on demand."""

    def __init__(self, path):
        self.path = str(path)
        with _open_h5(self.path) as f:
            if "impacts" not in f:
                raise ValueError(f"{self.path}: not a millsim run file (no /impacts)")
            #: the root attributes: engine, millsim_version, millsim_commit, compiler, seed, scene_toml, ...
            self.attrs = {k: _text(v) for k, v in f.attrs.items()}
            #: every summary value by name (Quantity, Count or str); empty if the run did not finish
            self.summary = {}
            #: the unit of every summary value
            self.units = {}
            for k, d in f.get("summary", {}).items():
                v, unit = d[()], _text(d.attrs.get("units", "1"))
                if isinstance(v, bytes) or (isinstance(v, np.ndarray) and v.dtype.kind == "S"):
                    self.summary[k] = _text(v)
                    continue
                self.units[k] = unit
                self.summary[k] = Count(int(v), unit) if np.issubdtype(np.asarray(v).dtype, np.integer) else Quantity(float(v), unit)
            #: /spectra: {"energy": {"edges_J": ..., "fraction_of_impacts": ...}, "angle": {...}}
            self.spectra = {k: _columns(g) for k, g in f.get("spectra", {}).items()}
            #: /series: time_s and the energies at sample times
            self.series = _columns(f["series"]) if "series" in f else {}
            self.impact_count = f["impacts"].shape[0]
            self.impact_units = dict(zip(f["impacts"].dtype.names, _text(f["impacts"].attrs["units"])))\
                if "units" in f["impacts"].attrs else {}
            self.failure = _columns(f["failure"]) if "failure" in f else {}
        self._frames = None

    @property
    def finished(self):
        """True when the run wrote its summary (it ended, or was stopped with one)."""
        return bool(self.summary)

    @property
    def window(self):
        """The measuring window (start, end) in s, from the summary."""
        if not self.summary:
            raise ValueError(f"{self.path}: the run has no summary (it did not finish), so no window")
        end = float(self.summary["simulated_s"])
        return end - float(self.summary["measured_s"]), end

    def impacts(self, start=None, stop=None, real=False, as_frame=None):
        """The impacts with start time t in [start, stop) (default: the measuring window).

        real=True keeps real impacts only (normal approach speed `v_n_m_s` at least the summary's
        `real_impact_speed_m_s`), as the collision frequency, the spectra and the per-impact
        averages count them. Returns a pandas
        DataFrame when pandas is installed (as_frame=None) or asked for (True), else a numpy
        structured array (with `kind` as its int code; KIND_NAMES has the names).
        """
        if start is None or stop is None:
            w = self.window if self.summary else (0.0, np.inf)
            start = w[0] if start is None else start
            stop = np.nextafter(w[1], np.inf) if stop is None else stop  # the window's end is in it
        with _open_h5(self.path) as f:
            if not int(f.attrs.get("impacts_kept", 1)):
                raise ValueError(f"{self.path}: the impacts were tallied but not stored (a study cell run without "
                                 "--keep-impacts); its summary, spectra and series are here, or run the study with "
                                 "--keep-impacts")
            a = f["impacts"][()]
        names = [RENAMED_FIELDS.get(n, n) for n in a.dtype.names]
        if names != list(a.dtype.names):
            a = a.astype(np.dtype([(n, a.dtype[k]) for k, n in enumerate(names)]))
        keep = (a["t"] >= start) & (a["t"] < stop)
        if real:
            if self.summary and "real_impact_speed_m_s" in self.summary:
                keep &= a["v_n_m_s"] >= float(self.summary["real_impact_speed_m_s"])
            elif self.summary or "v_n_m_s" not in a.dtype.names:
                keep &= (a["flags"] & NOT_REAL_FLAGS) == 0  # a file from before the speed
            else:
                raise ValueError(f"{self.path}: the run has no summary (it did not finish), so no real-impact speed")
        a = a[keep]
        if as_frame is None or as_frame:
            try:
                import pandas as pd
            except ImportError:
                if as_frame:
                    raise
                return a
            df = pd.DataFrame({n: a[n] for n in a.dtype.names})
            df["kind"] = pd.Categorical.from_codes(a["kind"].astype(int), [KIND_NAMES[k] for k in sorted(KIND_NAMES)])
            return df
        return a

    # The milling literature's names (the stress model's stress frequency and stress energy) for
    # what the summary and the spectra hold.
    @property
    def stress_frequency(self):
        """Real impacts per second over the window (the summary's `collision_rate_per_s`) [1/s]."""
        return self.summary["collision_rate_per_s"]

    @property
    def stress_energy_distribution(self):
        """The impact-energy spectrum: {"edges_J": bin edges [J], "fraction_of_impacts": the share
        of real impacts per bin} (the file's /spectra/energy)."""
        return self.spectra["energy"]

    @property
    def specific_power(self):
        """E_d per kg of balls [W/kg] and per g of powder [W/g] (NaN without powder)."""
        return {"W_per_kg_balls": self.summary["specific_power_balls_W_per_kg"],
                "W_per_g_powder": self.summary["specific_power_powder_W_per_g"]}

    def energy_dose(self, minutes):
        """The energy dose [J/g] per g of powder over `minutes` of milling, from E_d over the
        window (NaN without powder)."""
        return Quantity(float(self.summary["energy_dose_per_hour_J_per_g"]) * minutes / 60.0, "J/g")

    @property
    def frames(self):
        """/frames as a dict of arrays (time_s, position_m, velocity_m_s, ...), or {} if none."""
        if self._frames is None:
            with _open_h5(self.path) as f:
                self._frames = _columns(f["frames"]) if "frames" in f else {}
            t = self._frames.get("time_s")
            if t is not None and np.isnan(t).any():  # a run still going (or killed): rows not yet written
                n = int((~np.isnan(t)).sum())
                self._frames = {k: (v[:n] if v.shape[:1] == t.shape else v) for k, v in self._frames.items()}
        return self._frames

    def __repr__(self):
        e = self.summary.get("E_d_W")
        head = f"E_d = {float(e):.4g} W" if e is not None else "no summary"
        return f"<millsim.Run {self.path}: engine {self.attrs.get('engine')}, {self.impact_count} impacts, {head}>"


def open(path):  # noqa: A001 - the module's one entry point, as in h5py.File / tarfile.open
    """Opens the run file at `path` (see Run)."""
    return Run(path)
