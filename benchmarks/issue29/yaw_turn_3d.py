"""The log of benchmarks/issue29/yaw_turn_3d.toml (or of its variants there: yaw_turn_walls_3d, yaw_turn_profile_3d,
across_turn_profile_3d): its yaw, pitch and roll against time, its angle to the stream, and the flow's velocity
across the channel (docs/three_d.md, "Does a log turn into the flow?").

    mpsflood run benchmarks/issue29/yaw_turn_3d.toml -o out/yaw_turn_3d.nc
    python benchmarks/issue29/yaw_turn_3d.py out/yaw_turn_3d.nc [-o benchmarks/figures/yaw_turn_3d.png]
"""

from __future__ import annotations

import argparse

import netCDF4
import numpy as np

from mpsflood import kinds as K
from mpsflood.config import from_embedded


def across_profile(ds, k, W, x0=5.0, x1=9.0, nbin=6):
    """The mean stream velocity u of the fluid in x0 < x < x1 in nbin bands across the width W (m) at record k:
    (z, u)."""
    x, z, u, kind = (np.asarray(ds[v][k]) for v in ("x", "z", "u", "kind"))
    sel = (kind == K.FLUID) & (x > x0) & (x < x1)
    edges = np.linspace(0.0, W, nbin + 1)
    idx = np.digitize(z[sel], edges) - 1
    return 0.5 * (edges[1:] + edges[:-1]), np.array([u[sel][idx == b].mean() for b in range(nbin)])


def stream_angle(yaw_deg):
    """The angle between the log's axis (body x, heading ``yaw``) and the stream, 0 to 90 degrees: an axis is a
    line, so a heading of 180 degrees lies along the stream too."""
    return np.abs((np.asarray(yaw_deg) + 90.0) % 180.0 - 90.0)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("-o", "--out", default=None)
    a = ap.parse_args(argv)
    with netCDF4.Dataset(a.run) as ds:
        t = np.asarray(ds["time"][:])
        ang = {n: np.degrees(np.asarray(ds[f"timber_{n}"][:, 0])) for n in ("yaw", "pitch", "roll")}
        x = np.asarray(ds["timber_x"][:, 0])
        zl = np.asarray(ds["timber_z"][:, 0])
        title = from_embedded(ds.config_toml).title.split(":")[0]
        k = int(np.searchsorted(t, 1.0))
        zc, uc = across_profile(ds, k, from_embedded(ds.config_toml).scene.channel.width)
    off = stream_angle(ang["yaw"])
    for i in range(0, len(t), 5):
        print(f"t {t[i]:4.1f} s  x {x[i]:5.2f} m  z {zl[i]:5.2f} m  yaw {ang['yaw'][i]:7.2f}  to the stream "
              f"{off[i]:5.2f}  pitch {ang['pitch'][i]:5.2f}  roll {ang['roll'][i]:6.1f} deg")
    print(f"stream velocity across the width at t = {t[k]:.1f} s (x 5-9 m): "
          + ", ".join(f"z {z:.2f}: {u:.3f}" for z, u in zip(zc, uc, strict=True)) + " m/s")
    if a.out:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [2, 1]})
        for n, st in (("yaw", "-"), ("pitch", "--"), ("roll", ":")):
            ax.plot(t, ang[n], st, label=n)
        ax.plot(t, off, "-", lw=2.2, color="k", alpha=0.35, label="axis to the stream")
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("angle (deg)")
        ax.set_title(f"{title}: released at {off[0]:.0f} deg to the stream")
        ax.legend()
        bx.plot(zc, uc, "o-")
        bx.set_ylim(0.0, 1.15 * float(np.max(uc)))  # from zero: every run on one scale
        bx.set_xlabel("z across (m)")
        bx.set_ylabel("u (m/s), x 5-9 m")
        bx.set_title(f"stream velocity across, t = {t[k]:.1f} s")
        fig.tight_layout()
        fig.savefig(a.out, dpi=110)
        print(f"figure: {a.out}")


if __name__ == "__main__":
    main()
