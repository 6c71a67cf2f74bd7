"""CF-style NetCDF4 time series: the output contract of mpsflood.

Dimensions: ``time`` (unlimited), ``particle`` (every particle the scene ever has, fixed at the start),
``station`` (depth stations), ``timber``. Every variable has ``units`` and ``long_name``; the full TOML text is
in the global attribute ``config_toml``. Each record is flushed to disk as soon as it is written.
"""

from __future__ import annotations

import datetime as _dt
import os

# readers (a plot, xarray) can open the file while the run still writes it
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np

from .. import __version__
from .. import kinds as K

PARTICLE_VARS = {
    "x": ("m", "particle x (bed-aligned, downstream)"),
    "y": ("m", "particle y (normal to the bed, upward)"),
    "u": ("m s-1", "particle x velocity"),
    "v": ("m s-1", "particle y velocity"),
    "p": ("Pa", "particle pressure"),
}

SERIES_VARS = {
    "dt": ("s", "time step at the record"),
    "ppe_iterations": ("1", "Krylov iterations of the last pressure solve"),
    "ppe_residual": ("1", "relative residual of the last pressure solve"),
    "n_fluid": ("1", "number of fluid particles"),
    "steps": ("1", "time steps taken since the start"),
}

CHANNEL_SERIES = {
    "bridge_force_x": ("N m-1", "pressure force on the bridge deck per metre of width, x"),
    "bridge_force_y": ("N m-1", "pressure force on the bridge deck per metre of width, y"),
    "discharge_in": ("m2 s-1", "discharge per metre width measured 0.5-1.5 m below the inflow line"),
    "discharge_under": ("m2 s-1", "discharge per metre width under the bridge deck, at its middle (1 m column)"),
    "discharge_over": ("m2 s-1", "discharge per metre width over the bridge deck, at its middle (1 m column)"),
    "n_removed": ("1", "particles removed through the outflow"),
}

TIMBER_VARS = {
    "timber_x": ("m", "timber centroid x"),
    "timber_y": ("m", "timber centroid y"),
    "timber_angle": ("rad", "timber angle, counter-clockwise from the bed direction"),
    "timber_u": ("m s-1", "timber centroid x velocity"),
    "timber_v": ("m s-1", "timber centroid y velocity"),
    "timber_omega": ("rad s-1", "timber angular velocity, counter-clockwise"),
    "timber_trapped": ("1", "timber held fixed by a trap rule (1) or free (0)"),
}


class Writer:
    def __init__(self, path, cfg, scene, n_timbers: int, write_particles: bool = True, mode: str = "w"):
        import netCDF4

        self.path = str(path)
        self.write_particles = write_particles
        if mode == "a":
            self.ds = netCDF4.Dataset(self.path, "a")
            self.n = len(self.ds.dimensions["time"])
            return
        ds = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        self.ds = ds
        self.n = 0
        ds.Conventions = "CF-1.8"
        ds.title = cfg.title
        ds.source = f"mpsflood {__version__} (MPS, Koshizuka & Oka 1996; Gotoh, Sakai & Hayashi 2002)"
        ds.history = f"{_dt.datetime.now(_dt.UTC).isoformat(timespec='seconds')} created"
        ds.config_toml = cfg.text
        ds.config_source = cfg.source
        ds.l0 = cfg.particles.l0
        ds.frame = "bed-aligned: x down the bed, y normal to it; gravity tilted by the slope"
        ds.status = "running"
        npart = len(scene.pos)
        ds.createDimension("time", None)
        ds.createDimension("particle", npart)
        ds.createDimension("station", len(scene.stations))
        t = ds.createVariable("time", "f8", ("time",))
        t.units = "s"
        t.long_name = "simulated time"
        t.standard_name = "time"
        t.axis = "T"
        xs = ds.createVariable("x_station", "f8", ("station",))
        xs.units = "m"
        xs.long_name = "x of depth stations along the bed"
        xs[:] = scene.stations
        d = ds.createVariable("depth", "f4", ("time", "station"), zlib=True, complevel=1)
        d.units = "m"
        d.long_name = "water depth normal to the bed (fluid area per station width)"
        um = ds.createVariable("depth_mean_u", "f4", ("time", "station"), zlib=True, complevel=1)
        um.units = "m s-1"
        um.long_name = "depth-mean x velocity at the station"
        if write_particles:
            for name, (units, ln) in PARTICLE_VARS.items():
                v = ds.createVariable(name, "f4", ("time", "particle"), zlib=True, complevel=1, shuffle=True,
                                      chunksizes=(1, npart))
                v.units = units
                v.long_name = ln
            kv = ds.createVariable("kind", "i1", ("time", "particle"), zlib=True, complevel=1,
                                   chunksizes=(1, npart))
            kv.units = "1"
            kv.long_name = "particle kind"
            kv.flag_values = np.arange(len(K.NAMES), dtype=np.int8)
            kv.flag_meanings = " ".join(K.NAMES)
            bv = ds.createVariable("body", "i2", ("particle",))
            bv.units = "1"
            bv.long_name = "timber number (0-based) of the particle, -1 for none"
            bv[:] = scene.body
        for name, (units, ln) in SERIES_VARS.items():
            v = ds.createVariable(name, "f8" if name in ("dt", "ppe_residual") else "i8", ("time",))
            v.units = units
            v.long_name = ln
        if scene.open_domain:
            for name, (units, ln) in CHANNEL_SERIES.items():
                v = ds.createVariable(name, "i8" if name == "n_removed" else "f8", ("time",))
                v.units = units
                v.long_name = ln
        if n_timbers:
            ds.createDimension("timber", n_timbers)
            tv = ds.createVariable("timber", "i4", ("timber",))
            tv.units = "1"
            tv.long_name = "timber number (1-based, as in the config)"
            tv[:] = np.arange(1, n_timbers + 1)
            for name, (units, ln) in TIMBER_VARS.items():
                v = ds.createVariable(name, "i1" if name == "timber_trapped" else "f8", ("time", "timber"))
                v.units = units
                v.long_name = ln
        ds.sync()

    def write(self, rec: dict) -> None:
        """Write one record (a dict of arrays and scalars keyed by variable name) and flush it."""
        k = self.n
        ds = self.ds
        for name, val in rec.items():
            if name not in ds.variables:
                continue
            var = ds.variables[name]
            if var.ndim == 1:
                var[k] = val
            else:
                var[k, :] = val
        ds.variables["time"][k] = rec["time"]
        self.n += 1
        ds.sync()

    def set_attrs(self, **attrs) -> None:
        for key, val in attrs.items():
            setattr(self.ds, key, val)
        self.ds.sync()

    def close(self) -> None:
        if self.ds is not None and self.ds.isopen():
            self.ds.close()
