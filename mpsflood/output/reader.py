"""Reading an mpsflood run back: the records, their times and the scene's fixed parts.

Used by ``mpsflood export``, ``animate`` and ``info``. :class:`RunFileError` carries a one-line message that says
what was wrong and what is allowed (the CLI prints it and exits 2).
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass

import numpy as np

from .. import kinds as K

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")


class RunFileError(ValueError):
    """The file is not a readable mpsflood run, or a request does not fit it."""


def var_values(var) -> np.ndarray:
    """A netCDF4 variable's values (or an already read array) as a plain array, masked values filled."""
    a = var[...] if hasattr(var, "dimensions") else var
    if np.ma.isMaskedArray(a):
        a = a.filled(np.nan) if a.dtype.kind == "f" else a.filled(0)
    return np.asarray(a)


@dataclass(frozen=True)
class Bridge:
    """The deck as a rectangle in the bed-aligned frame (m)."""

    x0: float
    x1: float
    y0: float
    y1: float


class Run:
    """An open mpsflood NetCDF run (read-only). Use as a context manager."""

    def __init__(self, path):
        import netCDF4

        self.path = str(path)
        if not os.path.isfile(self.path):
            raise RunFileError(f"{self.path}: no such file")
        try:
            self.ds = netCDF4.Dataset(self.path, "r")
        except OSError as e:
            raise RunFileError(f"{self.path}: not a NetCDF file ({e}); expected the output of `mpsflood run`") from None
        src = str(getattr(self.ds, "source", ""))
        if not src.startswith("mpsflood") or "time" not in self.ds.variables:
            self.ds.close()
            raise RunFileError(f"{self.path}: not an mpsflood run (no 'source = mpsflood ...' attribute and time "
                               "series); expected the output of `mpsflood run`")
        try:
            t = var_values(self.ds["time"]).astype(float)
            self.n_records = int(np.count_nonzero(np.isfinite(t)))
            self.times = t[: self.n_records]
            self.config = tomllib.loads(str(getattr(self.ds, "config_toml", "")))
        except (tomllib.TOMLDecodeError, ValueError, OSError) as e:
            self.ds.close()
            raise RunFileError(f"{self.path}: an mpsflood run this version cannot read ({e})") from None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        if self.ds.isopen():
            self.ds.close()

    # --- what the run holds -----------------------------------------------------------------------------------
    @property
    def title(self) -> str:
        return str(getattr(self.ds, "title", ""))

    @property
    def status(self) -> str:
        return str(getattr(self.ds, "status", "unknown"))

    @property
    def has_particles(self) -> bool:
        return "x" in self.ds.variables and "kind" in self.ds.variables

    @property
    def n_particles(self) -> int:
        return len(self.ds.dimensions["particle"]) if "particle" in self.ds.dimensions else 0

    @property
    def n_timbers(self) -> int:
        return len(self.ds.dimensions["timber"]) if "timber" in self.ds.dimensions else 0

    @property
    def body(self) -> np.ndarray:
        if "body" in self.ds.variables:
            return var_values(self.ds["body"]).astype(np.int16)
        return np.full(self.n_particles, -1, np.int16)

    @property
    def l0(self) -> float:
        return float(getattr(self.ds, "l0", self.config.get("particles", {}).get("l0", 0.02)))

    def bridge(self) -> Bridge | None:
        """The deck rectangle of a channel run, from the stored config (the config's defaults where it is silent)."""
        sc = self.config.get("scene", {})
        if sc.get("type", "tank") != "channel":
            return None
        cfg = self.cfg()
        if cfg is None:
            return None
        b = cfg.scene.bridge
        if not b.enabled:
            return None
        return Bridge(b.x, b.x + b.length, b.clearance, b.clearance + b.thickness)

    def cfg(self):
        """The stored config, validated and with defaults filled in (None if this version cannot read it)."""
        if not hasattr(self, "_cfg"):
            from ..config import from_embedded
            from ..errors import ConfigError

            try:  # the run's own values: the file's text with its --set overrides applied again
                self._cfg = from_embedded(str(getattr(self.ds, "config_toml", "")), source=self.path)
            except ConfigError:  # a file from another version: fewer decorations rather than no output
                self._cfg = None
        return self._cfg

    def timber_outlines(self, k: int) -> list[np.ndarray]:
        """Outline polygons (m) of the timbers at record ``k``, from their centroid, angle and size: 4 corners of a
        rectangle, 24 of a round timber."""
        cfg = self.cfg()
        if self.n_timbers == 0 or cfg is None or "timber_angle" not in self.ds.variables:
            return []  # (a 3-D run's timbers are drawn by their particles)
        cx = var_values(self.ds["timber_x"][k])
        cy = var_values(self.ds["timber_y"][k])
        ang = var_values(self.ds["timber_angle"][k])
        out = []
        from ..scene.supply import timber_shapes

        for b, tb in enumerate(timber_shapes(cfg)[: self.n_timbers]):
            if getattr(tb, "shape", "rectangle") == "round":  # a log across the flow: a disk, 24 corners
                phi = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
                r = 0.5 * tb.diameter
                out.append(np.column_stack([cx[b] + r * np.cos(phi), cy[b] + r * np.sin(phi)]))
                continue
            hx, hy = 0.5 * tb.length, 0.5 * tb.thickness
            c, s = np.cos(ang[b]), np.sin(ang[b])
            loc = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
            out.append(np.column_stack([cx[b] + c * loc[:, 0] - s * loc[:, 1], cy[b] + s * loc[:, 0] + c * loc[:, 1]]))
        return out

    @property
    def dimension(self) -> int:
        return int(getattr(self.ds, "dimension", 2))

    def require_particles(self, what: str) -> None:
        if not self.has_particles:
            raise RunFileError(f"{self.path}: {what} needs per-particle fields, but this run was written with "
                               "output.particles = false")
        if self.n_records == 0:
            raise RunFileError(f"{self.path}: holds no records")

    # --- choosing records --------------------------------------------------------------------------------------
    def select(self, times=None, every: int = 1, option: str = "--times") -> list[int]:
        """Record indices: the records nearest to ``times`` (s, each within the run's span), else every
        ``every``-th record."""
        if self.n_records == 0:
            raise RunFileError(f"{self.path}: holds no records")
        if every < 1:
            raise RunFileError(f"--every {every}: allowed is an integer >= 1")
        t0, t1 = float(self.times[0]), float(self.times[-1])
        if times is None:
            return list(range(0, self.n_records, every))
        half = 0.5 * float(np.min(np.diff(self.times))) if self.n_records > 1 else 0.0
        out = []
        for t in times:
            if not (t0 - half <= t <= t1 + half):
                raise RunFileError(f"{option} {t:g}: outside the run; allowed is {t0:g} to {t1:g} s")
            k = int(np.argmin(np.abs(self.times - t)))
            if k not in out:
                out.append(k)
        return out

    def record(self, k: int) -> dict:
        """Particle fields of record ``k``: x, y, u, v, p (float64), kind (int8), speed; z and w in 3-D."""
        ds = self.ds
        rec = {name: var_values(ds[name][k]).astype(float) for name in ("x", "y", "u", "v", "p")}
        rec["kind"] = var_values(ds["kind"][k]).astype(np.int8)
        rec["speed"] = np.hypot(rec["u"], rec["v"])
        if "z" in ds.variables:  # a 3-D run (output.netcdf, dimension = 3): the across coordinate and velocity
            rec["z"] = var_values(ds["z"][k]).astype(float)
            rec["w"] = var_values(ds["w"][k]).astype(float)
            rec["speed"] = np.sqrt(rec["u"] ** 2 + rec["v"] ** 2 + rec["w"] ** 2)
        rec["time"] = float(self.times[k])
        return rec

    def kind_counts(self, k: int) -> dict[str, int]:
        kind = var_values(self.ds["kind"][k])
        return {name: int(np.count_nonzero(kind == code)) for code, name in enumerate(K.NAMES)}
