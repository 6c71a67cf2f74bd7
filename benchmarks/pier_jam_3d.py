"""configs/pier_jam_3d.toml against the same stream without timbers: where each log goes and when, the backwater
the jam raises at the gauge 1 m upstream of the deck, and the pressure force on the piers; side and plan
snapshots and the logs' x and yaw against time.

    python benchmarks/pier_jam_3d.py --run        # both runs into out/pier_jam_3d/ (about 15 min each on 2 cores)
    python benchmarks/pier_jam_3d.py              # the summary and figures from the runs already there

Writes benchmarks/results/pier_jam_3d.json and benchmarks/figures/pier_jam_3d_{side,plan,logs}.png.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import netCDF4
import numpy as np

from mpsflood import config
from mpsflood import kinds as K

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "configs" / "pier_jam_3d.toml"
OUT = ROOT / "out" / "pier_jam_3d"
FIG = ROOT / "benchmarks" / "figures"
RES = ROOT / "benchmarks" / "results"


def _baseline_toml() -> str:
    raw = tomllib.loads(CFG.read_text())
    raw["scene"].pop("timbers", None)
    raw["title"] = "pier_jam_3d without timbers (the backwater's baseline)"
    return config.dumps(raw)


def _run(cfg_path: Path, out: Path) -> None:
    exe = Path(sys.executable).with_name("mpsflood")  # the CLI of the environment running this script
    subprocess.run([str(exe), "run", str(cfg_path), "-o", str(out), "--overwrite"], check=True)


def fates(ds) -> list[dict]:
    """Per log: its fate and times as the run wrote them (mpsflood.events: timber_fate, timber_deck_time,
    timber_hold_time) and where it ends."""
    from mpsflood.events import FATES

    t = ds["time"][:]
    late = t >= t[-1] - 0.5 - 1e-9
    out = []
    for k in range(ds["timber_x"].shape[1]):
        out.append({"timber": k + 1, "fate": FATES[int(ds["timber_fate"][k])],
                    "deck_time_s": float(ds["timber_deck_time"][k]), "hold_time_s": float(ds["timber_hold_time"][k]),
                    "x_end_m": float(ds["timber_x"][-1, k]), "y_end_m": float(ds["timber_y"][-1, k]),
                    "z_end_m": float(ds["timber_z"][-1, k]),
                    "yaw_end_deg": float(np.degrees(np.unwrap(ds["timber_yaw"][:, k])[-1])),
                    "u_last_0.5s_max_m_s": float(np.abs(ds["timber_u"][late, k]).max())})
    return out


def _last(v):
    """The last value written of a series (None when none was: a file from before the series was recorded)."""
    a = np.ma.masked_invalid(np.ma.asarray(v, float)).compressed()
    return int(a[-1]) if a.size else None


def _window(ds, name, t0):
    t = ds["probe_time"][:]
    v = ds[f"probe_{name}"][:]
    return float(np.mean(v[t >= t0])), float(np.max(v[t >= t0]))


def summary(jam: Path, base: Path) -> dict:
    with netCDF4.Dataset(jam) as dj, netCDF4.Dataset(base) as db:
        t_end = float(dj["time"][-1])
        t0 = t_end - 1.0
        res = {"t_end_s": t_end, "jam": bool(dj["jam"][...]), "jam_time_s": float(dj["jam_time"][...]),
               "fates": fates(dj), "n_escaped": _last(dj["n_escaped"][:]),
               "window_s": [t0, t_end]}
        for name in ("upstream", "approach"):
            mj, xj = _window(dj, name, t0)
            mb, xb = _window(db, name, t0)
            res[f"gauge_{name}"] = {"jam_mean_m": mj, "jam_max_m": xj, "baseline_mean_m": mb, "baseline_max_m": xb,
                                    "backwater_mean_m": mj - mb}
        parts = dj.bridge_parts.split()
        tt = dj["time"][:]
        late = tt >= t0 - 1e-9
        for ds, key in ((dj, "jam"), (db, "baseline")):
            fx = ds["bridge_part_force_x"][:]
            res[f"force_x_{key}_N"] = {p: float(np.mean(fx[late, i])) for i, p in enumerate(parts)}
    return res


def snapshots(run: Path, cfg_path: Path, name: str, times, z_wall: float) -> list[str]:
    """Side and plan snapshots of a 3-D channel run at ``times`` (s; the nearest records), the water coloured by
    its speed, the timbers brown, the walls grey (from the side: the wall particles within l0 / 2 of z =
    ``z_wall``); and the timbers' x and yaw against time. Writes benchmarks/figures/<name>_{side,plan,logs}.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cfg = config.load(cfg_path)
    b = cfg.scene.bridge
    h = 0.5 * cfg.particles.l0 + 0.01
    FIG.mkdir(parents=True, exist_ok=True)
    paths = []
    with netCDF4.Dataset(run) as ds:
        t = ds["time"][:]
        ks = [int(np.argmin(np.abs(t - s))) for s in times]
        for view, (a, bax, lab) in {"side": ("x", "y", "y (m)"), "plan": ("x", "z", "z (m)")}.items():
            fig, axs = plt.subplots(len(ks), 1, figsize=(9, 2.2 * len(ks)), sharex=True)
            for ax, k in zip(axs, ks, strict=True):
                kind = ds["kind"][k]
                X, Y = ds[a][k], ds[bax][k]
                fl = kind == K.FLUID
                if view == "plan":  # the top view: the water's highest layers only, the walls above the bed
                    fl &= ds["y"][k] > 0.5
                sp = np.hypot(ds["u"][k], ds["v"][k])
                sc = ax.scatter(X[fl], Y[fl], c=sp[fl], s=0.3, cmap="viridis", vmin=0, vmax=5, rasterized=True)
                wl = (kind == K.WALL) & ((ds["y"][k] > -0.05) if view == "plan" else (np.abs(ds["z"][k] - z_wall) < h))
                ax.scatter(X[wl], Y[wl], c="0.6", s=0.3, rasterized=True)
                tm = kind == K.TIMBER
                ax.scatter(X[tm], Y[tm], c="saddlebrown", s=0.8, rasterized=True)
                ax.set_ylabel(lab)
                ax.set_title(f"t = {t[k]:.1f} s", fontsize=9)
                ax.set_xlim(0, cfg.scene.channel.length + 1.0)
                ax.set_aspect("equal")
            axs[-1].set_xlabel("x (m)")
            fig.colorbar(sc, ax=axs, label="speed in x-y (m/s)", shrink=0.6)
            fig.suptitle(f"{name}, {view} view (deck x = {b.x:g}-{b.x + b.length:g} m)", fontsize=10)
            p = FIG / f"{name}_{view}.png"
            fig.savefig(p, dpi=110)
            plt.close(fig)
            paths.append(str(p))
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        for k in range(ds["timber_x"].shape[1]):
            a1.plot(t, ds["timber_x"][:, k], label=f"timber {k + 1}")
            a2.plot(t, np.degrees(np.unwrap(ds["timber_yaw"][:, k])), label=f"timber {k + 1}")
        a1.axhline(b.x, color="k", lw=0.8, ls="--")
        a1.set_ylabel("centroid x (m)")
        a1.legend(fontsize=8)
        a2.set_ylabel("yaw (deg, unwrapped)")
        a2.set_xlabel("t (s)")
        p = FIG / f"{name}_logs.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(str(p))
    return paths


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", action="store_true", help="run both cases first (into out/pier_jam_3d/)")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    jam, base = OUT / "pier_jam_3d.nc", OUT / "baseline.nc"
    if args.run:
        bt = OUT / "baseline.toml"
        bt.write_text(_baseline_toml())
        _run(CFG, jam)
        _run(bt, base)
    res = summary(jam, base)
    RES.mkdir(parents=True, exist_ok=True)
    (RES / "pier_jam_3d.json").write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps(res, indent=2))
    with netCDF4.Dataset(jam) as ds:
        t_end = float(ds["time"][-1])
    for p in snapshots(jam, CFG, "pier_jam_3d", (0.0, 1.0, 2.0, t_end), 1.5):
        print("wrote", p)


if __name__ == "__main__":
    main()
