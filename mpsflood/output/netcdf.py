"""CF-style NetCDF4 time series: the output contract of mpsflood.

Dimensions: ``time`` (unlimited), ``particle`` (every particle the scene ever has, fixed at the start),
``x_station`` (depth stations), ``timber``. Each dimension has a coordinate variable of its name (``x_station``
holds the stations' x, so xarray indexes the depth series by it: ``ds.depth.sel(x_station=40.0,
method="nearest")``). Every variable has ``units`` and ``long_name``; the full TOML text is in the global
attribute ``config_toml``; the versions, numba thread count and platform of the run in ``<name>_version``,
``numba_threads`` and ``platform`` (:func:`provenance`); a 3-D scene's mesh files (``scene.solids.mesh``) in
``mesh_sources`` (JSON: per solid the path read and the file's SHA-256 and size). Each record is flushed to disk
as soon as it is written. ``output.compress`` (default on, level ``output.complevel`` = 1) stores the per-particle
fields with lossless zlib and shuffle.
"""

from __future__ import annotations

import datetime as _dt
import os
import time
from pathlib import Path

# readers (a plot, xarray) can open the file while the run still writes it
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np

from .. import __version__
from .. import kinds as K
from .space import NO_ROOM, OutputError, OutputSpaceError, reserve, trim

# the particle fields of a record in each dimension (2-D bed-aligned; 3-D: y up, z across)
PARTICLE_VARS = {
    "x": ("m", "particle x (bed-aligned, downstream)"),
    "y": ("m", "particle y (normal to the bed, upward)"),
    "u": ("m s-1", "particle x velocity"),
    "v": ("m s-1", "particle y velocity"),
    "p": ("Pa", "particle pressure"),
}
PARTICLE_VARS_3D = {
    "x": ("m", "particle x (along the tank or down the bed)"),
    "y": ("m", "particle y (upward, normal to the bed)"),
    "z": ("m", "particle z (across)"),
    "u": ("m s-1", "particle x velocity"),
    "v": ("m s-1", "particle y velocity"),
    "w": ("m s-1", "particle z velocity"),
    "p": ("Pa", "particle pressure"),
}

SERIES_VARS = {
    "dt": ("s", "time step at the record"),
    "ppe_iterations": ("1", "Krylov iterations of the last pressure solve"),
    "ppe_residual": ("1", "relative residual of the last pressure solve"),
    "n_fluid": ("1", "number of fluid particles"),
    "steps": ("1", "time steps taken since the start"),
    "n_escaped": ("1", "fluid particles removed after leaving the domain elsewhere than through the outflow (a "
                  "splash over a wall top or above the domain; escapes.action): kind 'removed', frozen where they "
                  "left"),
}

# a channel's series (mpsflood.simulation.flow_series, force_series); in 3-D the discharges are over the width and
# the forces are each bridge part's (PART_FORCE_VARS)
CHANNEL_SERIES = {
    "bridge_force_x": ("N m-1", "pressure force on the bridge per metre of width, x (the deck's and every "
                       "bridge_part's, summed)"),
    "bridge_force_y": ("N m-1", "pressure force on the bridge per metre of width, y (the deck's and every "
                       "bridge_part's, summed)"),
    "bridge_force_mean_x": ("N m-1", "bridge_force_x's mean over the steps since the previous record (the "
                            "record's own at the first record): without the step-to-step spikes of the MPS "
                            "pressure that a value at one step can carry"),
    "bridge_force_mean_y": ("N m-1", "bridge_force_y's mean over the steps since the previous record (the "
                            "record's own at the first record)"),
    "discharge_in": ("m2 s-1", "discharge per metre width measured 0.5-1.5 m below the inflow line"),
    "discharge_under": ("m2 s-1", "discharge per metre width under the bridge deck, at its middle (1 m column)"),
    "discharge_over": ("m2 s-1", "discharge per metre width over the bridge deck, at its middle (1 m column)"),
}
CHANNEL_SERIES_3D = {
    "discharge_in": ("m2 s-1", "discharge over the width per metre of width, 0.5-1.5 m below the inflow line"),
    "discharge_under": ("m2 s-1", "discharge under the bridge deck per metre of the channel's width, at the deck's "
                        "middle (1 m column)"),
    "discharge_over": ("m2 s-1", "discharge over the bridge deck per metre of the channel's width, at the deck's "
                       "middle (1 m column)"),
}

BRIDGE_SERIES = ("bridge_force_x", "bridge_force_y", "bridge_force_mean_x", "bridge_force_mean_y", "discharge_under",
                 "discharge_over")

# a 3-D channel's forces on each bridge part (dimension bridge_part: deck, pier_1, ...; attribute bridge_parts), N:
# each name with _x, _y, _z
PART_FORCE_VARS = {
    "bridge_part_force": "pressure force of the water on each bridge part (deck, pier_1, ...: attribute "
                         "bridge_parts), at the record",
    "bridge_part_force_mean": "pressure force of the water on each bridge part (deck, pier_1, ...: attribute "
                              "bridge_parts), its mean over the steps since the previous record (the record's own "
                              "at the first record): without the step-to-step spikes of the MPS pressure that a "
                              "value at one step can carry",
    "bridge_part_contact": "contact force of the timbers on each bridge part (deck, pier_1, ...: attribute "
                           "bridge_parts): the momentum the timbers lost to it by collisions with its wall "
                           "particles and by the rigid guard, over the time since the previous record (0 at the "
                           "first record)",
    "bridge_part_total": "total force on each bridge part (deck, pier_1, ...: attribute bridge_parts): "
                         "bridge_part_force plus bridge_part_contact",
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
# a supplied timber (scene.timber_supply, numbered after the [[scene.timbers]]) is NaN in timber_x ... timber_omega
# (and 0 in timber_trapped) until its release

# per timber in 3-D; y up, z across; the angles of R = R_y(yaw) R_z(pitch) R_x(roll); and timber_q (quaternion)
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
    "timber_trapped": ("1", "timber held fixed by a trap rule (1) or free (0)"),
}


SOFTWARE = ("mpsflood", "numba", "numpy", "scipy", "pyamg", "netCDF4")


def provenance() -> dict:
    """What a rerun is judged against, as global attributes: the versions of mpsflood and of the libraries on the
    step's path (``<name>_version``), Python's, the numba thread count and the platform."""
    import platform
    from importlib import metadata

    import numba

    out = {}
    for name in SOFTWARE:
        try:
            out[f"{name}_version"] = __version__ if name == "mpsflood" else metadata.version(name)
        except metadata.PackageNotFoundError:  # pragma: no cover
            out[f"{name}_version"] = "not installed"
    out["python_version"] = platform.python_version()
    out["numba_threads"] = np.int32(numba.get_num_threads())
    out["platform"] = f"{platform.platform()} ({platform.machine()}, {os.cpu_count()} CPUs)"
    return out


def record_bytes(npart: int, nstations: int, n_timbers: int, write_particles: bool, dim: int = 2,
                 n_parts: int = 0) -> tuple[int, int]:
    """(one record's, one checkpoint's) raw (uncompressed) bytes."""
    fields = 2 * dim + 1  # positions, velocities and the pressure, float32, and the kind
    record = ((4 * fields + 1) * npart if write_particles else 0) + 24 * nstations + 8 * (8 + 5 * dim) * n_timbers \
        + 72 * n_parts + 1024
    ckpt = (16 * dim + 9) * npart + 8 * (7 if dim == 2 else 14) * n_timbers + 64
    return record, ckpt


def _room(npart: int, nstations: int, n_timbers: int, write_particles: bool, dim: int = 2,
          n_parts: int = 0) -> int:
    """Bytes one record and one checkpoint may add to the file at most: the raw (uncompressed) values, twice, and
    256 KiB for HDF5's own structures (chunk indices, headers, attributes, the outcomes)."""
    record, ckpt = record_bytes(npart, nstations, n_timbers, write_particles, dim, n_parts)
    return 2 * (record + ckpt) + 2 ** 18


def _variable(ds, name, dtype, dims, units, long_name, **kw):
    v = ds.createVariable(name, dtype, dims, **kw)
    v.units = units
    v.long_name = long_name
    return v


class Writer:
    """The run's NetCDF file, in either dimension (``dimension``: 2 or 3; a 3-D file has ``z`` and ``w``, the
    timbers' quaternions and each bridge part's forces). Every write first reserves on disk the room it may need
    (:mod:`.space`), so a full disk or a file-size limit stops the run with :class:`~.space.OutputSpaceError` before
    the record, the file holding every record before it intact; any other failure of a write raises
    :class:`~.space.OutputError` (the file may then be damaged).

    Probes (``[[output.probes]]``): dimension ``probe_time`` (unlimited: the samples, at every step or every
    ``output.probe_interval``, far denser than the records), a variable ``probe_<name>`` over it each (Pa for a
    pressure point, m for a height gauge) with its position in attributes (:mod:`.probes`)."""

    def __init__(self, path, cfg, scene, n_timbers: int, write_particles: bool = True, mode: str = "w"):
        import netCDF4

        self.path = str(path)
        self.dim = int(scene.pos.shape[1])
        self.write_particles = write_particles
        self.room = _room(len(scene.pos), len(scene.stations), n_timbers, write_particles, self.dim,
                          len(scene.info.get("force_parts") or ()))
        self.checkpoint_record = None  # the record of the newest checkpoint this writer wrote or resumed from
        self.np_ = 0  # probe samples written
        self._opened = time.perf_counter()  # the run's wall time: this writer's, plus a resumed file's before it
        self._wall_before = 0.0
        if mode == "a":
            self.ds = netCDF4.Dataset(self.path, "a")
            self.n = len(self.ds.dimensions["time"])
            self._wall_before = float(getattr(self.ds, "run_wall_s", 0.0))
            return
        self.ds = None
        try:
            self._create(cfg, scene, n_timbers, write_particles)
        except OutputError:
            raise
        except (OSError, RuntimeError) as e:  # the file cannot even be created: nothing committed, nothing kept
            self.abandon()
            raise OutputSpaceError(self.path, "the new file", e, kept=False) if getattr(e, "errno", None) in NO_ROOM \
                else OutputError(self.path, "the new file", e, kept=False) from None

    def _guard(self, what: str, fn, *args):
        """Reserve the room of a record, then do ``fn``; a failure of the write itself is an OutputError."""
        reserve(self.path, self.room, what)
        try:
            return fn(*args)
        except (OSError, RuntimeError) as e:
            raise OutputError(self.path, what, e, kept=False) from None

    # --- the file's layout ---------------------------------------------------------------------------------
    def _create(self, cfg, scene, n_timbers, write_particles):
        import netCDF4

        ds = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        self.ds = ds
        self.n = 0
        three = self.dim == 3
        ds.Conventions = "CF-1.8"
        ds.title = cfg.title
        ds.source = f"mpsflood {__version__} (MPS, Koshizuka & Oka 1996; Gotoh, Sakai & Hayashi 2002)"
        ds.history = f"{_dt.datetime.now(_dt.UTC).isoformat(timespec='seconds')} created"
        ds.config_toml = cfg.text
        ds.config_source = cfg.source
        if three and any(sd.mesh is not None for sd in cfg.scene.solids):
            import json

            from ..scene.common3d import mesh_sources

            ds.mesh_sources = json.dumps(mesh_sources(cfg))  # the drawings read: path, SHA-256, size
        ds.l0 = cfg.particles.l0
        ds.dimension = np.int32(self.dim)
        if not three:
            ds.frame = "bed-aligned: x down the bed, y normal to it; gravity tilted by the slope"
        elif scene.open_domain:
            ds.frame = "x down the bed, y normal to it, z across"
        else:
            ds.frame = "x along the tank, y up, z across"
        ds.status = "running"
        for key, val in provenance().items():
            setattr(ds, key, val)
        npart = len(scene.pos)
        ds.createDimension("time", None)
        ds.createDimension("particle", npart)
        t = _variable(ds, "time", "f8", ("time",), "s", "simulated time")
        t.standard_name = "time"
        t.axis = "T"
        pv = _variable(ds, "particle", "i4", ("particle",), "1", "particle index (0-based, fixed for the whole run)")
        pv[:] = np.arange(npart, dtype=np.int32)
        if len(scene.stations):  # a 3-D tank has none
            self._stations(ds, scene, n_timbers)
        if write_particles:
            self._particles(ds, cfg, scene)
        for name, (units, ln) in SERIES_VARS.items():
            _variable(ds, name, "f8" if name in ("dt", "ppe_residual") else "i8", ("time",), units, ln)
        if scene.open_domain or three:
            _variable(ds, "n_removed", "i8", ("time",), "1",
                      "particles removed through the outflow" if scene.open_domain else
                      "fluid particles removed after leaving over the top of the walls")
        if scene.open_domain:
            self._channel(ds, scene)
        if n_timbers:
            self._timbers(ds, n_timbers)
        self._parts(ds, scene)
        create_solid_force_vars(ds, scene)
        create_checkpoint_vars(ds, n_timbers, supply=getattr(scene, "supply", None) is not None, dim=self.dim)
        if cfg.output.probes:  # the probe series (mpsflood.output.probes)
            from .probes import create_probe_vars

            create_probe_vars(ds, cfg.output.probes, self.dim)
            if not three:  # the samples a checkpoint had written (3-D: the checkpoint's state holds them)
                _variable(ds, "ckpt_probe_samples", "f8", ("ckpt_slot",), "1", "checkpoint: probe samples written",
                          fill_value=np.nan)
        ds.sync()  # the header is small: the file's first room is reserved at its first record

    def _stations(self, ds, scene, n_timbers) -> None:
        """The depth stations and the depth series on them (mpsflood.simulation.flow_series)."""
        ds.createDimension("x_station", len(scene.stations))
        xs = _variable(ds, "x_station", "f8", ("x_station",), "m", "x of depth stations along the bed (station "
                       "centres)")
        xs.axis = "X"
        xs[:] = scene.stations
        over = "; the mean over the width (fluid volume per station bin over its bed area)" if self.dim == 3 else \
            " (fluid area per station width)"
        z = {"zlib": True, "complevel": 1}
        _variable(ds, "depth", "f4", ("time", "x_station"), "m", "water depth normal to the bed" + over, **z)
        if n_timbers:
            _variable(ds, "depth_total", "f4", ("time", "x_station"), "m", "thickness of water and timbers normal "
                      "to the bed" + over.replace("fluid", "fluid + timber"), **z)
        _variable(ds, "depth_mean_u", "f4", ("time", "x_station"), "m s-1", "depth-mean x velocity at the station",
                  **z)

    def _particles(self, ds, cfg, scene) -> None:
        out = cfg.output
        npart = len(scene.pos)
        comp = {"zlib": True, "complevel": int(out.complevel), "shuffle": True} if out.compress else {}
        for name, (units, ln) in (PARTICLE_VARS_3D if self.dim == 3 else PARTICLE_VARS).items():
            _variable(ds, name, "f4", ("time", "particle"), units, ln, chunksizes=(1, npart), **comp)
        kv = _variable(ds, "kind", "i1", ("time", "particle"), "1", "particle kind", chunksizes=(1, npart), **comp)
        names = K.NAMES if getattr(scene, "supply", None) is not None else K.NAMES[: K.DORMANT]  # dormant: a supply
        kv.flag_values = np.arange(len(names), dtype=np.int8)
        kv.flag_meanings = " ".join(names)
        bv = _variable(ds, "body", "i2", ("particle",), "1", "timber number (0-based) of the particle, -1 for none")
        bv[:] = scene.body

    def _channel(self, ds, scene) -> None:
        """The discharges (and in 2-D the bridge's force per metre of width); a bridge's series only with one."""
        has_bridge = scene.info.get("bridge") is not None
        if self.dim == 3:
            names = (["discharge_in"] if scene.inflow else []) + (["discharge_under", "discharge_over"]
                                                                  if has_bridge else [])
            for name in names:
                _variable(ds, name, "f8", ("time",), *CHANNEL_SERIES_3D[name])
            return
        for name, (units, ln) in CHANNEL_SERIES.items():
            if name in BRIDGE_SERIES and not has_bridge:
                continue  # no bridge: no bridge series (absent, not a number that means nothing)
            _variable(ds, name, "f8", ("time",), units, ln, fill_value=np.nan)

    def _timbers(self, ds, n_timbers) -> None:
        ds.createDimension("timber", n_timbers)
        tv = _variable(ds, "timber", "i4", ("timber",), "1", "timber number (1-based, as in the config)")
        tv[:] = np.arange(1, n_timbers + 1)
        for name, (units, ln) in (TIMBER_VARS_3D if self.dim == 3 else TIMBER_VARS).items():
            _variable(ds, name, "i1" if name == "timber_trapped" else "f8", ("time", "timber"), units, ln)
        if self.dim == 3:
            ds.createDimension("quaternion", 4)
            qv = ds.createVariable("quaternion", str, ("quaternion",))  # the coordinate: component names
            qv.long_name = "quaternion component"
            qv[:] = np.array(["w", "x", "y", "z"], dtype=object)
            _variable(ds, "timber_q", "f8", ("time", "timber", "quaternion"), "1",
                      "timber orientation, unit quaternion (w, x, y, z), body frame to world")
            ds.euler_convention = "R = R_y(yaw) R_z(pitch) R_x(roll); x along, y up, z across"

    def _parts(self, ds, scene) -> None:
        """A 3-D channel's bridge parts (deck, pier_1, ...): the pressure, contact and total force on each."""
        parts = scene.info.get("force_parts") or []
        if not parts:
            return
        ds.createDimension("bridge_part", len(parts))
        ds.bridge_parts = " ".join(name for name, _, _ in parts)
        # the coordinate (xarray: .sel(bridge_part="pier_1")), the names as in the attribute
        pv = ds.createVariable("bridge_part", str, ("bridge_part",))
        pv.long_name = "bridge part (deck, pier_1, ... as scene.bridge.piers, then the drawn parts)"
        pv[:] = np.array([name for name, _, _ in parts], dtype=object)
        for ax in "xyz":
            for name, ln in PART_FORCE_VARS.items():
                _variable(ds, f"{name}_{ax}", "f8", ("time", "bridge_part"), "N", f"{ln}, {ax} component")

    # --- writing -------------------------------------------------------------------------------------------
    def write(self, rec: dict) -> None:
        """Write one record (a dict of arrays and scalars keyed by variable name) and flush it."""
        self._guard(f"record {self.n} (t = {rec['time']:.6g} s)", self._write, rec)

    def _write(self, rec: dict) -> None:
        k = self.n
        ds = self.ds
        for name, val in rec.items():
            if name not in ds.variables:
                continue
            var = ds.variables[name]
            if var.ndim == 1:
                var[k] = val
            elif var.ndim == 2:
                var[k, :] = val
            else:
                var[k, :, :] = val
        ds.variables["time"][k] = rec["time"]
        if "probe_series" in rec:
            from .probes import write_probe_series

            self.np_ = write_probe_series(ds, rec["probe_series"], self.np_)
        self.n += 1
        ds.sync()

    def checkpoint(self, model, record_index: int) -> None:
        """The state to resume from after record ``record_index`` (:func:`write_checkpoint`; a 3-D file's state
        also holds the removal counts and the probe samples written: :data:`CKPT_STATE_3D`)."""
        if self.dim == 3:
            extra, probes = (*model.checkpoint_counts(), self.np_), None
        else:
            extra, probes = (), (self.np_ if "ckpt_probe_samples" in self.ds.variables else None)
        bodies = model.timbers.checkpoint_rows() if model.timbers is not None else None
        self._guard(f"the checkpoint of record {record_index}", self._checkpoint, model, record_index, extra, bodies,
                    probes)
        self.checkpoint_record = record_index

    def _checkpoint(self, model, record_index, extra, bodies, probes) -> None:
        self.ds.setncatts(self.wall_attrs(model))  # with the state: a killed run resumes counting its wall from here
        write_checkpoint(self.ds, model, record_index, extra, bodies, probes)

    def wall_attrs(self, model) -> dict:
        """``run_wall_s`` (the wall seconds of every run that wrote this file, a resumed one's earlier parts from
        their newest checkpoint or end) and ``run_steps`` (the model's steps, which a resume restores)."""
        return {"run_wall_s": self._wall_before + time.perf_counter() - self._opened, "run_steps": int(model.steps)}

    def truncate_to(self, n: int) -> None:
        """Continue writing at record ``n`` (records after it are overwritten), resuming from the checkpoint of
        record n - 1 (and at the probe sample it had written)."""
        self.n = n
        self.checkpoint_record = n - 1
        ck = read_checkpoint(self.ds)
        if ck is not None and "probe_samples" in ck:
            self.np_ = int(ck["probe_samples"])
        elif ck is not None and len(ck["state"]) > 7:
            self.np_ = int(ck["state"][7])

    def set_attrs(self, **attrs) -> None:
        self._guard("the run's status", self._set_attrs, attrs)

    def _set_attrs(self, attrs) -> None:
        for key, val in attrs.items():
            setattr(self.ds, key, val)
        self.ds.sync()

    def close(self) -> None:
        """Close the file and give back the room reserved past its end."""
        if self.ds is not None and self.ds.isopen():
            self.ds.close()
            trim(self.path)

    def abandon(self) -> None:
        """Close after a failed write, writing nothing more (what the close itself cannot write is let go)."""
        try:
            self.close()
        except (OSError, RuntimeError):
            pass

    def write_events(self, cfg):
        """Detect the outcomes of the run from its records so far (all ``self.n`` of them, a resumed run's
        included) and write them into the file; None (and nothing written) for a run without a bridge."""
        return self._guard("the run's outcomes", write_run_events, self.ds, cfg, self.n)


# --- checkpoints: two alternating float64 slots, so a crash while writing one leaves the other intact -----------
# a 3-D file's checkpoint: positions over xyz, the timbers' 13 numbers, and four more
# scalars (particles removed over the walls, escaped, removed at the outflow, probe samples written)
CKPT_STATE_3D = ("time (s), steps, inflow particles converted, record index, removed over the walls, escaped, "
                 "removed at the outflow, probe samples written")
CKPT_BODY_3D = ("checkpoint: timber centroid x, y, z, quaternion w, x, y, z, velocity u, v, w, omega x, y, z, "
                "trapped")


def create_checkpoint_vars(ds, ntimber: int, supply: bool = False, dim: int = 2) -> None:
    ds.createDimension("ckpt_slot", 2)
    axes = "xy" if dim == 2 else "xyz"
    ds.createDimension(axes, dim)
    specs = {
        "ckpt_pos": ("f8", ("ckpt_slot", "particle", axes), "m", "checkpoint: particle positions"),
        "ckpt_vel": ("f8", ("ckpt_slot", "particle", axes), "m s-1", "checkpoint: particle velocities"),
        "ckpt_p": ("f8", ("ckpt_slot", "particle"), "Pa", "checkpoint: particle pressure (warm start)"),
        "ckpt_kind": ("i1", ("ckpt_slot", "particle"), "1", "checkpoint: particle kind"),
        "ckpt_state": ("f8", ("ckpt_slot", "ckpt_scalar"), "1",
                       "checkpoint: " + ("time (s), steps, inflow particles converted, record index" if dim == 2
                                         else CKPT_STATE_3D)),
        "ckpt_time": ("f8", ("ckpt_slot",), "s", "checkpoint: time of the slot, written last (NaN: empty)"),
    }
    ds.createDimension("ckpt_scalar", 4 if dim == 2 else 8)
    if ntimber:
        ds.createDimension("body_state", 7 if dim == 2 else 14)
        specs["ckpt_body"] = ("f8", ("ckpt_slot", "timber", "body_state"), "1",
                              "checkpoint: timber x, y, angle, u, v, omega, trapped" if dim == 2 else CKPT_BODY_3D)
    if supply:
        ds.createDimension("supply_state", 2)
        specs["ckpt_supply"] = ("f8", ("ckpt_slot", "supply_state"), "1",
                                "checkpoint: drift supply: fluid particles displaced by releases, timbers released")
    for name, (dt, dims, units, ln) in specs.items():  # between checkpoints: missing, not a fill number
        v = ds.createVariable(name, dt, dims, fill_value=np.nan if dt == "f8" else np.int8(-1))
        v.units = units
        v.long_name = ln
    ds["ckpt_time"][:] = np.nan


def _ckpt_times(ds) -> np.ndarray:
    t = ds["ckpt_time"][:]
    return np.asarray(t.filled(np.nan) if np.ma.isMaskedArray(t) else t, float)


def write_checkpoint(ds, model, record_index: int, extra=(), bodies=None, probe_samples=None) -> None:
    """Into the slot of the older checkpoint (an empty slot first), so the newest one stays intact meanwhile.
    ``extra``: more scalars after the four of ``ckpt_state``; ``bodies``: the rows of ``ckpt_body`` (the timbers'
    :meth:`checkpoint_rows`); ``probe_samples``: a 2-D file's probe samples written (``ckpt_probe_samples``)."""
    times = _ckpt_times(ds)
    slot = 0 if not np.isfinite(times[0]) else 1 if not np.isfinite(times[1]) else int(np.argmin(times))
    ds["ckpt_time"][slot] = np.nan
    ds.sync()
    ds["ckpt_pos"][slot] = model.pos
    ds["ckpt_vel"][slot] = model.vel
    ds["ckpt_p"][slot] = model.p
    ds["ckpt_kind"][slot] = model.kind
    conv = model.inflow.converted if model.inflow is not None else 0
    ds["ckpt_state"][slot] = [model.t, model.steps, conv, record_index, *extra]
    if bodies is not None:
        ds["ckpt_body"][slot] = bodies
    if getattr(model, "supply", None) is not None:
        ds["ckpt_supply"][slot] = model.supply.state()
    if probe_samples is not None:
        ds["ckpt_probe_samples"][slot] = probe_samples
    ds.sync()
    ds["ckpt_time"][slot] = model.t
    ds.sync()


CHECKPOINT_DIMS = ("ckpt_slot", "ckpt_scalar", "body_state", "supply_state")


def drop_checkpoint(path, dst=None) -> tuple[int, int]:
    """Rewrite a finished run file without its checkpoint (the ``ckpt_*`` variables: every particle's state, twice;
    most of a 3-D file without particle records), keeping every other variable, attribute and value; into ``dst``
    when given (``path`` left as it is), else in place. The copy replaces the target only once it is whole. Such a
    file can no longer be resumed. Returns (bytes before, after)."""
    import netCDF4

    path = Path(path)
    target = path if dst is None else Path(dst)
    before = path.stat().st_size
    tmp = target.with_name(target.name + ".tmp")
    try:
        with netCDF4.Dataset(path) as a, netCDF4.Dataset(tmp, "w") as b:
            b.setncatts({k: a.getncattr(k) for k in a.ncattrs()})
            for name, d in a.dimensions.items():  # all but the checkpoint's own (readers size things by them)
                if name not in CHECKPOINT_DIMS:
                    b.createDimension(name, None if d.isunlimited() else len(d))
            for name, v in a.variables.items():
                if name.startswith("ckpt_") or set(CHECKPOINT_DIMS) & set(v.dimensions):
                    continue
                fill = v.getncattr("_FillValue") if "_FillValue" in v.ncattrs() else None
                w = b.createVariable(name, v.datatype, v.dimensions, zlib=v.dtype is not str, fill_value=fill)
                w.setncatts({k: v.getncattr(k) for k in v.ncattrs() if k != "_FillValue"})
                for x in (v, w):
                    x.set_auto_maskandscale(False)
                if v.ndim and v.dimensions[0] == "time":  # record by record blocks: particle records are large
                    for k in range(0, v.shape[0], 16):
                        e = min(k + 16, v.shape[0])
                        w[k:e] = v[k:e]
                else:
                    w[...] = v[...]
        tmp.replace(target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return before, target.stat().st_size


def read_checkpoint(ds) -> dict | None:
    """The newest complete checkpoint slot of an open dataset, or None."""
    if "ckpt_time" not in ds.variables:
        return None
    times = _ckpt_times(ds)
    if not np.isfinite(times).any():
        return None
    slot = int(np.nanargmax(times))
    out = {"pos": np.asarray(ds["ckpt_pos"][slot], float), "vel": np.asarray(ds["ckpt_vel"][slot], float),
           "p": np.asarray(ds["ckpt_p"][slot], float), "kind": np.asarray(ds["ckpt_kind"][slot], np.int8),
           "state": np.asarray(ds["ckpt_state"][slot], float)}
    if "ckpt_body" in ds.variables:
        out["body"] = np.asarray(ds["ckpt_body"][slot], float)
    if "ckpt_supply" in ds.variables:
        out["supply"] = np.asarray(ds["ckpt_supply"][slot], float)
    if "ckpt_probe_samples" in ds.variables:
        out["probe_samples"] = float(np.ma.filled(ds["ckpt_probe_samples"][slot], 0.0))
    if "n_escaped" in ds.variables:  # the checkpoint's record holds the escapes up to it
        k = int(out["state"][3])
        if k < len(ds.dimensions["time"]):
            out["escaped"] = int(np.ma.filled(ds["n_escaped"][k], 0))
    return out


# --- outcomes of the run (mpsflood.events): read the records back, write the outcomes --------------------------
EVENT_SERIES = ("timber_x", "timber_y", "timber_z", "timber_angle", "timber_q", "timber_u", "discharge_in",
                "discharge_under", "discharge_over", "bridge_force_x", "bridge_force_y", "bridge_force_mean_x",
                "bridge_force_mean_y", "depth",
                *(f"bridge_part_{kind}_{ax}" for kind in ("force", "force_mean", "contact", "total") for ax in "xyz"))


def read_event_records(ds, n: int | None = None) -> dict:
    """The series the outcome detectors read, from the first ``n`` records of an open dataset (default: all).

    Values not written (a record cut short by a crash) come back as NaN."""
    n = len(ds.dimensions["time"]) if n is None else n

    def get(name, sl):
        a = ds[name][sl]
        return np.ma.filled(a.astype(float), np.nan) if np.ma.isMaskedArray(a) else np.asarray(a, float)

    rec = {"time": get("time", slice(0, n))}
    for name in EVENT_SERIES:
        if name in ds.variables:
            rec[name] = get(name, slice(0, n))
    if "x_station" in ds.variables:
        rec["x_station"] = get("x_station", slice(None))
    return rec


EVENT_VARS = {  # name: (dims, dtype, units, long_name)
    "timber_fate": (("timber",), "i1", "1", "fate of the timber at the end of the run"),
    "timber_deck_time": (("timber",), "f8", "s", "time the timber's downstream end first reaches the deck's "
                         "upstream face (NaN: never)"),
    "timber_hold_time": (("timber",), "f8", "s", "longest time the timber was at the bridge (within "
                         "events.jam_distance of a bridge part or of the jam) and slow, at every record"),
    "jam": ((), "i1", "1", "some timber held at the bridge for events.jam_duration"),
    "jam_time": ((), "f8", "s", "time the first timber held at the bridge stopped there (NaN: no jam)"),
    "jam_cleared": ((), "i1", "1", "a jam that formed and had no timber held at the last record"),
    "jam_clear_time": ((), "f8", "s", "first record after the last one with a timber held (NaN: no jam, or held "
                       "to the end)"),
    "blocked": ((), "i1", "1", "discharge under the deck below events.blocked_fraction of the inflow for "
                "events.blocked_duration"),
    "blocked_time": ((), "f8", "s", "time the section under the deck first became blocked (NaN: never)"),
    "overtopped": ((), "i1", "1", "discharge over the deck above events.overtop_discharge"),
    "overtopped_time": ((), "f8", "s", "time the deck was first overtopped (NaN: never)"),
    "peak_backwater": ((), "f8", "m", "highest mean water depth over events.backwater_reach upstream of the deck"),
    "peak_backwater_time": ((), "f8", "s", "time of peak_backwater"),
    "peak_bridge_force": ((), "f8", "N m-1", "largest magnitude of the pressure force on the deck per metre of "
                          "width, after a moving average over events.average_window"),
    "peak_bridge_force_time": ((), "f8", "s", "time of peak_bridge_force"),
    "peak_bridge_force_mean": ((), "f8", "N m-1", "peak_bridge_force from the force's mean over each record's "
                               "interval (bridge_force_mean): a one-step pressure spike at a record does not set it"),
    "peak_bridge_force_mean_time": ((), "f8", "s", "time of peak_bridge_force_mean"),
}


# a 3-D channel's peaks per bridge part (mpsflood.events.PART_FORCES): written where the run has the part's series
PART_EVENT_VARS = {
    f"peak_part_force_{kind}": ((("bridge_part",), "f8", "N", f"largest magnitude of the {what} on each bridge part "
                                 "(attribute bridge_parts), after a moving average of its components over "
                                 "events.average_window"),
                                (("bridge_part",), "f8", "s", f"time of peak_part_force_{kind}"))
    for kind, what in (("pressure", "water's pressure force (bridge_part_force)"),
                       ("contact", "timbers' contact force (bridge_part_contact)"),
                       ("total", "total force, pressure plus contact (bridge_part_total)"),
                       ("pressure_mean", "water's pressure force averaged over each record's interval "
                                         "(bridge_part_force_mean)"),
                       ("total_mean", "total force, the interval-mean pressure plus contact "
                                      "(bridge_part_force_mean plus bridge_part_contact)"))}


def put_event(ds, name, spec, value) -> None:
    """Write one outcome variable (``spec``: dims, dtype, units, long_name as in EVENT_VARS), creating it with its
    flags the first time (``timber_fate``: the codes of mpsflood.events.FATES; other int8: false / true)."""
    from ..events import FATES

    dims, dtype, units, ln = spec
    if name not in ds.variables:
        v = ds.createVariable(name, dtype, dims, fill_value=np.nan if dtype == "f8" else None)
        v.units = units
        v.long_name = ln
        if name == "timber_fate":
            v.flag_values = np.arange(len(FATES), dtype=np.int8)
            v.flag_meanings = " ".join(FATES)
        elif dtype == "i1":
            v.flag_values = np.array([0, 1], np.int8)
            v.flag_meanings = "false true"
    if dims:
        ds[name][:] = value
    else:
        ds[name].assignValue(value)


# the outcomes each series gives: written only where the run has the series
EVENT_SOURCES = {"timber_x": ("timber_fate", "timber_deck_time", "timber_hold_time"),
                 "discharge_under": ("blocked", "blocked_time", "overtopped", "overtopped_time"),
                 "depth": ("peak_backwater", "peak_backwater_time"),
                 "bridge_force_x": ("peak_bridge_force", "peak_bridge_force_time"),
                 "bridge_force_mean_x": ("peak_bridge_force_mean", "peak_bridge_force_mean_time")}


def write_events(ds, out, thresholds, present=None) -> None:
    """Write the outcomes (an ``mpsflood.events.Outcomes``) into an open dataset, replacing earlier ones;
    ``present``: the record series the run has (EVENT_SOURCES; None: all), the outcomes of the others left out.
    The jam's variable names the parts that hold it (attribute ``held_by``)."""
    vals = {"timber_fate": out.fate, "timber_deck_time": out.deck_time, "timber_hold_time": out.hold_time,
            "jam": int(out.jam), "jam_time": out.jam_time, "jam_cleared": int(out.jam_cleared),
            "jam_clear_time": out.jam_clear_time, "blocked": int(out.blocked),
            "blocked_time": out.blocked_time, "overtopped": int(out.overtopped),
            "overtopped_time": out.overtopped_time, "peak_backwater": out.peak_backwater,
            "peak_backwater_time": out.peak_backwater_time, "peak_bridge_force": out.peak_bridge_force,
            "peak_bridge_force_time": out.peak_bridge_force_time,
            "peak_bridge_force_mean": out.peak_bridge_force_mean,
            "peak_bridge_force_mean_time": out.peak_bridge_force_mean_time}
    has_timbers = "timber" in ds.dimensions and len(out.fate) == len(ds.dimensions["timber"]) and len(out.fate)
    skip = {v for src, names in EVENT_SOURCES.items() if present is not None and src not in present
            for v in names}
    for name, spec in EVENT_VARS.items():
        if (spec[0] and not has_timbers) or name in skip:
            continue
        put_event(ds, name, spec, vals[name])
    if "bridge_part" in ds.dimensions:
        for kind, (peak, when) in out.peak_part_force.items():
            name = f"peak_part_force_{kind}"
            if len(peak) != len(ds.dimensions["bridge_part"]) or name not in PART_EVENT_VARS:
                continue
            put_event(ds, name, PART_EVENT_VARS[name][0], peak)
            put_event(ds, f"{name}_time", PART_EVENT_VARS[name][1], when)
    ds["jam"].held_by = " ".join(out.jam_parts)
    for key, val in vars(thresholds).items():
        setattr(ds, f"events_{key}", val)
    ds.events_records = out.n_records
    ds.events_t_end = out.t_end
    ds.sync()


def write_run_events(ds, cfg, n: int | None = None):
    """Read the first ``n`` records of an open dataset (2-D or 3-D), detect the outcomes and write them; returns
    them (None for a run without a bridge or with ``events.enabled = false``)."""
    from ..events import detect, settings_from_config

    settings = settings_from_config(cfg)
    n = len(ds.dimensions["time"]) if n is None else n
    if settings is None or n == 0:
        return None
    rec = read_event_records(ds, n)
    out = detect(rec, settings)
    write_events(ds, out, settings.thresholds, present=set(rec))
    return out

# --- drawn solids (scene.solids with force = true): one pair of force series each ---------------------------------
def create_solid_force_vars(ds, scene) -> None:
    for sd in getattr(scene, "polygons", ()):
        if not sd.force:
            continue
        for axis in ("x", "y"):
            v = ds.createVariable(f"{sd.name}_force_{axis}", "f8", ("time",), fill_value=np.nan)
            v.units = "N m-1"
            v.long_name = f"pressure force on solid {sd.name!r} per metre of width, {axis}"
