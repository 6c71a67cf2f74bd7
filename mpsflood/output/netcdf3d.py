"""The NetCDF4 output of a 3-D run (``scene.dimension = 3``): the 2-D file's layout with ``z`` and ``w`` (across)
and the probe series; 2-D files are written by :mod:`.netcdf`, unchanged.

Dimensions: ``time`` (unlimited, the records), ``particle``, ``probe`` and ``probe_time`` (unlimited: the probes'
samples, at every step or every ``output.probe_interval``, which is far denser than the records). Each probe is a
variable ``probe_<name>`` over ``probe_time`` (Pa for a pressure point, m for a height gauge) with its position in
attributes; ``probe_time`` holds the sample times. The full TOML is in ``config_toml``; ``dimension = 3``; the
versions, numba thread count and platform as in a 2-D file (:func:`.netcdf.provenance`).
"""

from __future__ import annotations

import datetime as _dt
import os

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np

from .. import __version__
from .. import kinds as K
from .netcdf import SERIES_VARS, provenance
from .probes import read_probes  # noqa: F401  (the 3-D file's probes, read as any run file's)

# a 3-D channel's flow series (mpsflood.simulation3d.channel_series), each over the channel's width
CHANNEL_SERIES_3D = {
    "discharge_in": ("m2 s-1", "discharge over the width per metre of width, 0.5-1.5 m below the inflow line"),
    "discharge_under": ("m2 s-1", "discharge under the bridge deck per metre of the channel's width, at the deck's "
                        "middle (1 m column)"),
    "discharge_over": ("m2 s-1", "discharge over the bridge deck per metre of the channel's width, at the deck's "
                       "middle (1 m column)"),
}

# a 3-D channel's forces on each bridge part (dimension bridge_part: deck, pier_0, ...; attribute bridge_parts), N:
# each name with _x, _y, _z
PART_FORCE_VARS = {
    "bridge_part_force": "pressure force of the water on each bridge part (deck, pier_0, ...: attribute "
                         "bridge_parts), at the record",
    "bridge_part_contact": "contact force of the timbers on each bridge part (deck, pier_0, ...: attribute "
                           "bridge_parts): the momentum the timbers lost to it by collisions with its wall "
                           "particles and by the rigid guard, over the time since the previous record (0 at the "
                           "first record)",
    "bridge_part_total": "total force on each bridge part (deck, pier_0, ...: attribute bridge_parts): "
                         "bridge_part_force plus bridge_part_contact",
}

PARTICLE_VARS_3D = {
    "x": ("m", "particle x (along the tank)"),
    "y": ("m", "particle y (upward)"),
    "z": ("m", "particle z (across the tank)"),
    "u": ("m s-1", "particle x velocity"),
    "v": ("m s-1", "particle y velocity"),
    "w": ("m s-1", "particle z velocity"),
    "p": ("Pa", "particle pressure"),
}


# per timber (dimension timber), one value per record; y up, z across; the angles of R = R_y(yaw) R_z(pitch) R_x(roll)
TIMBER_VARS_3D = {
    "timber_x": ("m", "timber centroid x"),
    "timber_y": ("m", "timber centroid y"),
    "timber_z": ("m", "timber centroid z"),
    "timber_u": ("m s-1", "timber centroid x velocity"),
    "timber_v": ("m s-1", "timber centroid y velocity"),
    "timber_w": ("m s-1", "timber centroid z velocity"),
    "timber_omega_x": ("rad s-1", "timber angular velocity, x component (right-handed)"),
    "timber_omega_y": ("rad s-1", "timber angular velocity, y component (right-handed)"),
    "timber_omega_z": ("rad s-1", "timber angular velocity, z component (right-handed)"),
    "timber_yaw": ("rad", "timber yaw, about y (heading of the body x axis)"),
    "timber_pitch": ("rad", "timber pitch, about z (elevation of the body x axis; the 2-D angle)"),
    "timber_roll": ("rad", "timber roll, about x (twist about the body x axis)"),
}


class Writer3D:
    def __init__(self, path, cfg, scene, n_timbers: int = 0, write_particles: bool = True, mode: str = "w"):
        import netCDF4

        self.path = str(path)
        self.write_particles = write_particles
        self.checkpoint_record = -1  # the record of the newest checkpoint written by this writer
        if mode == "a":
            self.ds = netCDF4.Dataset(self.path, "a")
            self.n = len(self.ds.dimensions["time"])
            self.np_ = len(self.ds.dimensions["probe_time"]) if "probe_time" in self.ds.dimensions else 0
            return
        ds = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        self.ds = ds
        self.n = 0
        self.np_ = 0
        ds.Conventions = "CF-1.8"
        ds.title = cfg.title
        ds.source = f"mpsflood {__version__} (MPS, Koshizuka & Oka 1996; Gotoh, Sakai & Hayashi 2002)"
        ds.history = f"{_dt.datetime.now(_dt.UTC).isoformat(timespec='seconds')} created"
        ds.config_toml = cfg.text
        ds.config_source = cfg.source
        ds.l0 = cfg.particles.l0
        ds.dimension = 3
        channel = bool(scene.info.get("channel3d"))
        ds.frame = "x down the bed, y normal to it, z across" if channel else "x along the tank, y up, z across"
        ds.status = "running"
        for key, val in provenance().items():  # the versions, thread count and platform, as in a 2-D file
            setattr(ds, key, val)
        npart = len(scene.pos)
        ds.createDimension("time", None)
        ds.createDimension("particle", npart)
        t = ds.createVariable("time", "f8", ("time",))
        t.units = "s"
        t.long_name = "simulated time"
        t.standard_name = "time"
        t.axis = "T"
        pv = ds.createVariable("particle", "i4", ("particle",))
        pv.units = "1"
        pv.long_name = "particle index (0-based, fixed for the whole run)"
        pv[:] = np.arange(npart, dtype=np.int32)
        if write_particles:
            out = cfg.output
            comp = {"zlib": True, "complevel": int(out.complevel), "shuffle": True} if out.compress else {}
            for name, (units, ln) in PARTICLE_VARS_3D.items():
                v = ds.createVariable(name, "f4", ("time", "particle"), chunksizes=(1, npart), **comp)
                v.units = units
                v.long_name = ln
            kv = ds.createVariable("kind", "i1", ("time", "particle"), chunksizes=(1, npart), **comp)
            kv.units = "1"
            kv.long_name = "particle kind"
            names = K.NAMES[: K.DORMANT]
            kv.flag_values = np.arange(len(names), dtype=np.int8)
            kv.flag_meanings = " ".join(names)
            bv = ds.createVariable("body", "i2", ("particle",))
            bv.units = "1"
            bv.long_name = "body number (0-based) of the particle, -1 for none"
            bv[:] = scene.body
        if n_timbers:
            ds.createDimension("timber", n_timbers)
            ds.createDimension("quaternion", 4)
            tv = ds.createVariable("timber", "i4", ("timber",))
            tv.units = "1"
            tv.long_name = "timber number (1-based, as in the config)"
            tv[:] = np.arange(1, n_timbers + 1)
            for name, (units, ln) in TIMBER_VARS_3D.items():
                v = ds.createVariable(name, "f8", ("time", "timber"))
                v.units = units
                v.long_name = ln
            v = ds.createVariable("timber_q", "f8", ("time", "timber", "quaternion"))
            v.units = "1"
            v.long_name = "timber orientation, unit quaternion (w, x, y, z), body frame to world"
            ds.euler_convention = "R = R_y(yaw) R_z(pitch) R_x(roll); x along, y up, z across"
        for name, (units, ln) in SERIES_VARS.items():
            v = ds.createVariable(name, "f8" if name in ("dt", "ppe_residual") else "i8", ("time",))
            v.units = units
            v.long_name = ln
        v = ds.createVariable("n_removed", "i8", ("time",))
        v.units = "1"
        v.long_name = ("particles removed at the outflow past the weir" if channel else
                       "fluid particles removed after leaving over the top of the walls")
        if channel:
            self._channel_vars(ds, scene)
        parts = scene.info.get("force_parts") or []
        if parts:  # a 3-D channel: the pressure force on the deck and on each pier
            ds.createDimension("bridge_part", len(parts))
            ds.bridge_parts = " ".join(name for name, _, _ in parts)
            for ax in "xyz":
                for name, ln in PART_FORCE_VARS.items():
                    v = ds.createVariable(f"{name}_{ax}", "f8", ("time", "bridge_part"))
                    v.units = "N"
                    v.long_name = f"{ln}, {ax} component"
        from .netcdf import create_checkpoint_vars

        create_checkpoint_vars(ds, n_timbers, dim=3)
        from .probes import create_probe_vars

        create_probe_vars(ds, cfg.output.probes, 3)
        ds.sync()

    @staticmethod
    def _channel_vars(ds, scene) -> None:
        """The width-mean depth at the stations and the discharges (mpsflood.simulation3d.channel_series)."""
        ds.createDimension("x_station", len(scene.stations))
        xs = ds.createVariable("x_station", "f8", ("x_station",))
        xs.units = "m"
        xs.long_name = "x of depth stations along the bed (station centres)"
        xs.axis = "X"
        xs[:] = scene.stations
        d = ds.createVariable("depth", "f4", ("time", "x_station"), zlib=True, complevel=1)
        d.units = "m"
        d.long_name = ("water depth normal to the bed, the mean over the width (fluid volume per station bin over "
                       "its bed area)")
        names = ["discharge_in"] if scene.inflow else []
        if scene.info.get("bridge") is not None:
            names += ["discharge_under", "discharge_over"]
        for name in names:
            units, ln = CHANNEL_SERIES_3D[name]
            v = ds.createVariable(name, "f8", ("time",))
            v.units = units
            v.long_name = ln

    def write(self, rec: dict) -> None:
        """One record (and the probe samples buffered since the last one), flushed."""
        k = self.n
        ds = self.ds
        for name, val in rec.items():
            if name == "probe_series" or name not in ds.variables:
                continue
            var = ds.variables[name]
            if var.ndim == 1:
                var[k] = val
            elif var.ndim == 2:
                var[k, :] = val
            else:
                var[k, :, :] = val
        ds.variables["time"][k] = rec["time"]
        from .probes import write_probe_series

        self.np_ = write_probe_series(ds, rec.get("probe_series"), self.np_)
        self.n += 1
        ds.sync()

    def checkpoint(self, model, record_index: int) -> None:
        """The state to resume from after record ``record_index`` (:func:`mpsflood.output.netcdf.write_checkpoint`
        with the 3-D scalars and timbers: :data:`~mpsflood.output.netcdf.CKPT_STATE_3D`)."""
        from .netcdf import write_checkpoint

        bodies = None
        if model.timbers is not None:
            bodies = [[*b.centre, *b.quat, *b.vel, *b.omega] for b in model.timbers.bodies]
        write_checkpoint(self.ds, model, record_index, extra=(*model.checkpoint_counts(), self.np_), bodies=bodies)
        self.checkpoint_record = record_index

    def truncate_to(self, n: int) -> None:
        """Continue writing at record ``n`` and at the probe sample the checkpoint of record n - 1 had written."""
        from .netcdf import read_checkpoint

        self.n = n
        ck = read_checkpoint(self.ds)
        if ck is not None and len(ck["state"]) > 7:
            self.np_ = int(ck["state"][7])

    def set_attrs(self, **attrs) -> None:
        for key, val in attrs.items():
            setattr(self.ds, key, val)
        self.ds.sync()

    def close(self) -> None:
        if self.ds is not None and self.ds.isopen():
            self.ds.close()

    def write_events(self, cfg):
        """A 3-D channel with a bridge: the outcomes (:func:`mpsflood.events.detect`, the one detector of both
        dimensions) from every record so far, written into the file under the 2-D file's names; None (nothing
        written) for a tank."""
        from .netcdf import write_run_events

        if self.n == 0:
            return None
        return write_run_events(self.ds, cfg, self.n)
