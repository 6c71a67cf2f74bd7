"""``[[output.probes]]`` of a 2-D or 3-D run: the sampler the run loop calls after every step (:class:`Probes`),
and the file's probe series (:func:`create_probe_vars`, :func:`write_probe_series`, :func:`read_probes`), one
for both dimensions.

In the file: dimensions ``probe`` and ``probe_time`` (unlimited: the probes' samples, at every step or every
``output.probe_interval``, far denser than the records); each probe a variable ``probe_<name>`` over
``probe_time`` (Pa for a pressure point, m for a height gauge) with its position in attributes (``point``:
x, y[, z]; ``line``: x[, z]); ``probe_time`` the sample times."""

from __future__ import annotations

import math

import numpy as np

from ..kernels import probes as kp

GAUGE_METHODS = ("column", "top", "volume", "fraction")  # output.probes[].method: codes of the gauge kernels
FRACTION = GAUGE_METHODS.index("fraction")


def _point(pb, dim: int) -> list[float]:
    return [pb.x, pb.y, pb.z] if dim == 3 else [pb.x, pb.y]


def _line(pb, dim: int) -> list[float]:
    return [pb.x, pb.z] if dim == 3 else [pb.x]


class Probes:
    """Pressure points and water-height gauges of ``[[output.probes]]``, sampled into a buffer; the model's
    dimension picks the points' (x, y[, z]) and the gauges' lines (x[, z])."""

    def __init__(self, cfg, model):
        pbs = cfg.output.probes
        dim = int(model.pos.shape[1])
        self.names = [pb.name for pb in pbs]
        self.types = [pb.type for pb in pbs]
        l0 = cfg.particles.l0
        self.l0 = l0
        self._p_idx = [i for i, pb in enumerate(pbs) if pb.type == "pressure"]
        self._g_idx = [i for i, pb in enumerate(pbs) if pb.type == "gauge"]
        self._points = np.array([_point(pbs[i], dim) for i in self._p_idx], float).reshape(-1, dim)
        self._p_rad = np.array([(pbs[i].radius or cfg.kernel.re_n) * l0 for i in self._p_idx], float)
        self._gauges = np.array([_line(pbs[i], dim) for i in self._g_idx], float).reshape(-1, dim - 1)
        self._g_method = [GAUGE_METHODS.index(pbs[i].method) for i in self._g_idx]
        # the gauge's horizontal reach (fraction: the kernel's radius), l0
        self._g_rad = np.array([(pbs[i].radius or (2.0 if pbs[i].method == "fraction" else 1.5)) * l0
                                for i in self._g_idx], float)
        self._g_gap = [(pbs[i].gap if pbs[i].gap is not None else 2.0) * l0 for i in self._g_idx]
        self.interval = cfg.output.probe_interval
        self.model = model
        self.times: list[float] = []
        self.values: list[np.ndarray] = []
        self._next = 0.0
        self._one = np.zeros(1)

    def __len__(self):
        return len(self.names)

    def sample(self) -> np.ndarray:
        """The probes' values now, in config order (Pa for pressure, m for gauges)."""
        m = self.model
        out = np.empty(len(self.names))
        for q, i in enumerate(self._p_idx):
            kp.probe_pressure(m.pos, m.kind, m.p, self._points[q:q + 1], self._p_rad[q], self._one)
            out[i] = self._one[0]
        for q, i in enumerate(self._g_idx):
            if self._g_method[q] == FRACTION:
                kp.gauge_fraction(m.pos, m.kind, self._gauges[q:q + 1], self._g_rad[q], 0.0, self.l0, 0.5,
                                  self._one)
            else:
                kp.gauge_height(m.pos, m.kind, self._gauges[q:q + 1], self._g_rad[q], 0.0, self.l0,
                                self._g_method[q], self._g_gap[q], self._one)
            out[i] = self._one[0]
        return out

    def restart(self, t: float) -> None:
        """Sample next as the run that reached time t (s) without a stop would have."""
        self.times, self.values = [], []
        self._next = self._after(t)

    def _after(self, t: float) -> float:
        """The time of the sample after one at t (s): the next multiple of the interval; 0: every step."""
        return (math.floor(t / self.interval + 1e-9) + 1) * self.interval if self.interval > 0 else t

    def maybe_sample(self) -> None:
        t = self.model.t
        if t >= self._next - 1e-12:
            self.times.append(t)
            self.values.append(self.sample())
            self._next = self._after(t)

    def drain(self):
        """(times (k,), values (k, probes)) buffered since the last drain."""
        t = np.array(self.times, float)
        v = np.array(self.values, float).reshape(len(t), len(self.names))
        self.times, self.values = [], []
        return t, v


def create_probe_vars(ds, probes, dim: int) -> None:
    """The probe dimensions and series of a new file (nothing without probes)."""
    if not probes:
        return
    ds.createDimension("probe", len(probes))
    names = ds.createVariable("probe", str, ("probe",))  # the coordinate: the probes' names, as in the config
    names.long_name = "probe name (output.probes; each one's series is probe_<name>)"
    names[:] = np.array([pb.name for pb in probes], dtype=object)
    ds.createDimension("probe_time", None)
    pt = ds.createVariable("probe_time", "f8", ("probe_time",))
    pt.units = "s"
    pt.long_name = "time of the probe samples"
    for pb in probes:
        v = ds.createVariable(f"probe_{pb.name}", "f8", ("probe_time",))
        if pb.type == "pressure":
            pt_ = _point(pb, dim)
            v.units = "Pa"
            v.long_name = f"pressure at probe {pb.name} ({', '.join(f'{c:g}' for c in pt_)}) m"
            v.point = np.array(pt_)
        else:
            ln = _line(pb, dim)
            where = f"x = {pb.x:g}, z = {pb.z:g} m" if dim == 3 else f"x = {pb.x:g} m"
            v.units = "m"
            v.long_name = f"water height above the floor at gauge {pb.name} ({where})"
            v.line = np.array(ln)
            v.method = pb.method
        v.probe_type = pb.type


def write_probe_series(ds, series, j0: int) -> int:
    """The samples ``series`` = (times (k,), values (k, probes)) from sample ``j0`` on; returns the next sample's
    index."""
    if series is None or not len(series[0]):
        return j0
    t, vals = series
    j1 = j0 + len(t)
    ds.variables["probe_time"][j0:j1] = t
    names = [n for n in ds.variables if n.startswith("probe_") and n != "probe_time"]
    for q, name in enumerate(names):
        ds.variables[name][j0:j1] = vals[:, q]
    return j1


def read_probes(path_or_ds) -> dict:
    """{"time": (k,), name: (k,) ...} of a run file's probes (names without the ``probe_`` prefix); {} without."""
    import netCDF4

    own = not hasattr(path_or_ds, "variables")
    ds = netCDF4.Dataset(path_or_ds) if own else path_or_ds
    try:
        if "probe_time" not in ds.variables:
            return {}
        out = {"time": np.asarray(ds["probe_time"][:], float)}
        for name in ds.variables:
            if name.startswith("probe_") and name != "probe_time":
                a = ds[name][:]
                out[name[len("probe_"):]] = np.asarray(np.ma.filled(a.astype(float), np.nan), float)
        return out
    finally:
        if own:
            ds.close()
