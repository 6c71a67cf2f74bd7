"""The terminal summary of an ensemble and its figures (fragility curve, peak distributions)."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np

from .stats import EVENTS, QUANTILES


def _show(v) -> str:
    return str(v) if isinstance(v, str) else f"{float(v):g}"


def _pct(p, lo, hi) -> str:
    if not math.isfinite(p):
        return "-"
    return f"{100 * p:.0f} % [{100 * lo:.0f}-{100 * hi:.0f}]"


def summary_table(pl, stats: list[dict]) -> str:
    """One row per grid point: swept values, members completed / failed, P(event) [95 % Wilson], peak medians (a
    3-D channel's piers: the median of the members' peak pier force, pressure plus contact, where some member has
    one, and beside it the same from the pressure's interval mean where the members have it)."""
    keys = pl.sweeps
    i50, i05, i95 = QUANTILES.index(0.5), QUANTILES.index(0.05), QUANTILES.index(0.95)

    def has(name):
        return any(np.isfinite(st.get(f"{name}_q", [math.nan] * len(QUANTILES))[i50]) for st in stats)

    piers = [n for n in ("peak_pier_force", "peak_pier_force_mean") if has(n)]
    pier_heads = {"peak_pier_force": "pier force kN (median, 5-95 %)",
                  "peak_pier_force_mean": "pier force kN, interval mean (median, 5-95 %)"}
    bridge_mean = has("peak_bridge_force_mean")
    bridge = has("peak_bridge_force")  # the 2-D deck's, per metre (a 3-D summary has its piers')
    head = [*keys, "done/failed", *(f"P({e})" for e in EVENTS), "backwater m (median, 5-95 %)"]
    head += (["bridge force kN/m (median)"] if bridge else []) + (["the same, interval mean"] if bridge_mean else [])
    head += [pier_heads[n] for n in piers]
    lines = []
    for point, st in zip(pl.points, stats, strict=True):
        bw, fq = st["peak_backwater_q"], st.get("peak_bridge_force_q", [math.nan] * len(QUANTILES))
        row = [f"{point[k]:g}" if isinstance(point[k], float) else str(point[k]) for k in keys]
        row += [f"{st['n_completed']}/{st['n_failed']}"]
        row += [_pct(st[f"p_{e}"], st[f"p_{e}_low"], st[f"p_{e}_high"]) for e in EVENTS]
        row += [f"{bw[i50]:.2f} ({bw[i05]:.2f}-{bw[i95]:.2f})" if np.isfinite(bw[i50]) else "-"]
        if bridge:
            row.append(f"{fq[i50] / 1e3:.1f}" if np.isfinite(fq[i50]) else "-")
        if bridge_mean:
            mq = np.asarray(st["peak_bridge_force_mean_q"], float)
            row.append(f"{mq[i50] / 1e3:.1f}" if np.isfinite(mq[i50]) else "-")
        for name in piers:
            pq = np.asarray(st[f"{name}_q"], float) / 1e3
            row.append(f"{pq[i50]:.2f} ({pq[i05]:.2f}-{pq[i95]:.2f})" if np.isfinite(pq[i50]) else "-")
        lines.append(row)
    widths = [max(len(h), *(len(r[j]) for r in lines)) for j, h in enumerate(head)]
    fmt = "  ".join(f"{{:{w}s}}" for w in widths)
    return "\n".join([fmt.format(*head), fmt.format(*("-" * w for w in widths))] + [fmt.format(*r) for r in lines])


def is_ensemble_file(path) -> bool:
    import netCDF4

    try:
        with netCDF4.Dataset(path) as ds:
            return str(getattr(ds, "source", "")).endswith("ensemble") and "member" in ds.dimensions
    except OSError:
        return False


def fragility_axis(ds):
    """The x axis of an ensemble summary's figures: (the swept key or None, its values per point, the label). The
    first numeric sweep; where the summary has ``gap_over_length`` and one key is swept (a 3-D pier study), the
    ratio instead (the swept key stays the curves' key); without a numeric sweep, the point numbers."""
    swept = [k for k in str(getattr(ds, "swept_keys", "")).split() if k in ds.variables]
    numeric = [k for k in swept if ds[k].dtype != str]
    if not numeric:
        return None, np.arange(len(ds.dimensions["point"]), dtype=float), "point"
    xkey = numeric[0]
    if "gap_over_length" in ds.variables and len(swept) == 1:
        return xkey, np.asarray(ds["gap_over_length"][:], float), "clear gap between the piers / log length"
    return xkey, np.asarray(ds[xkey][:], float), f"{xkey} ({ds[xkey].units})"


def plot_ensemble(path, outdir) -> list[str]:
    """``fragility.png`` (each probability with its 95 % interval against the first swept key, when there is a
    sweep; against ``gap_over_length`` where the summary has it and one key is swept) and ``peaks.png`` (the
    members' peak backwater and bridge force per grid point; the peak pier force where the members have one)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import netCDF4

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    with netCDF4.Dataset(path) as ds:
        swept = [k for k in str(getattr(ds, "swept_keys", "")).split() if k in ds.variables]
        npnt = len(ds.dimensions["point"])
        xkey, x, xlabel = fragility_axis(ds)
        others = [k for k in swept if k != xkey]
        label_of = [", ".join(f"{k} = {_show(ds[k][p])}" for k in others) for p in range(npnt)]
        groups = list(dict.fromkeys(label_of))
        n = np.asarray(ds["n_completed"][:])
        fig, ax = plt.subplots(figsize=(6.5, 4), layout="constrained")
        colours = ("#d62728", "#1f77b4", "#2ca02c")
        if xkey is None:  # no numeric sweep (one point, or a sweep of names): the probabilities as bars
            w = 0.8 / max(npnt, 1)
            for p in range(npnt):
                pv = np.array([float(ds[f"p_{ev}"][p]) for ev in EVENTS])
                lo = np.array([float(ds[f"p_{ev}_low"][p]) for ev in EVENTS])
                hi = np.array([float(ds[f"p_{ev}_high"][p]) for ev in EVENTS])
                pos = np.arange(len(EVENTS)) + (p - 0.5 * (npnt - 1)) * w
                ax.bar(pos, pv, w * 0.9, yerr=[pv - lo, hi - pv], capsize=4, color=colours if npnt == 1 else None,
                       alpha=0.8, label=label_of[p] if label_of[p] else None)
                ax.plot(pos, pv, "o", color="black", markersize=4)  # visible at 0 too
                for xb, v, h in zip(pos, pv, hi, strict=True):
                    ax.text(xb, min(h + 0.02, 0.97), f"{v:.2f}", ha="center", va="bottom", fontsize=7)
            ax.set_xticks(np.arange(len(EVENTS)), [f"P({ev})" for ev in EVENTS])
            if any(label_of):
                ax.legend(fontsize=7)
        styles = ("o-", "s--", "^:", "d-.")
        for g, group in enumerate(groups if xkey is not None else ()):
            sel = np.array([lab == group for lab in label_of])
            order = np.argsort(x[sel])
            for j, (ev, c) in enumerate(zip(EVENTS, colours, strict=True)):
                p = np.asarray(ds[f"p_{ev}"][:], float)[sel][order]
                lo = np.asarray(ds[f"p_{ev}_low"][:], float)[sel][order]
                hi = np.asarray(ds[f"p_{ev}_high"][:], float)[sel][order]
                dx = (j - 1) * 0.01 * (np.ptp(x) or 1.0)  # side by side, so the intervals do not hide each other
                label = f"P({ev})" + (f", {group}" if group else "")
                # clipped at 0: a summary written before wilson() was exact at 0 of n has low a hair above p
                err = [np.clip(p - lo, 0.0, None), np.clip(hi - p, 0.0, None)]
                ax.errorbar(x[sel][order] + dx, p, yerr=err, fmt=styles[g % len(styles)], color=c,
                            capsize=3, label=label)
        ax.set_ylim(-0.03, 1.03)
        if xkey is not None:
            ax.set_xlabel(xlabel)
            ax.legend(fontsize=7)
        ax.set_ylabel("probability (95 % Wilson interval)")
        counts = f"{int(n.min())}" if n.min() == n.max() else f"{int(n.min())} to {int(n.max())}"
        ax.set_title(textwrap.fill(f"{ds.title}: {counts} completed members per point", 75), fontsize=8)
        fig.savefig(out / "fragility.png", dpi=150)
        plt.close(fig)
        files.append(str(out / "fragility.png"))
        member_point = np.asarray(ds["member_point"][:])
        status = np.asarray(ds["status"][:])
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
        def finite(name):
            return name in ds.variables and np.isfinite(np.asarray(ds[name][:], float)).any()

        force = ("peak_bridge_force", 1e-3, "peak bridge force (kN/m)")
        if finite("peak_pier_force"):
            force = ("peak_pier_force", 1e-3, "peak force on a pier (kN; pressure and contact)")  # 3-D piers
        elif "peak_bridge_force" not in ds.variables and "peak_part_force" in ds.variables:
            force = ("peak_part_force", 1e-3, "peak force on a bridge part (kN; pressure and contact)")  # 3-D
        for ax, (name, scale, label) in zip(axes, (("peak_backwater", 1.0, "peak backwater depth (m)"), force),
                                            strict=True):
            vals = np.asarray(ds[name][:], float) * scale
            data = [vals[(member_point == p) & (status == 0) & np.isfinite(vals)] for p in range(npnt)]
            keep = [j for j, d in enumerate(data) if len(d)]
            if keep:
                gaps = np.diff(np.unique(x))
                ax.boxplot([data[j] for j in keep], positions=[x[j] for j in keep],
                           widths=0.5 * (float(gaps.min()) if len(gaps) else 1.0), manage_ticks=False)
                for j in keep:
                    ax.plot(np.full(len(data[j]), x[j]), data[j], ".", color="#555555", alpha=0.6)
            if xkey is None:  # the points by name (one point: its members)
                ax.set_xticks(x, [label_of[p] or ("members" if npnt == 1 else f"point {p}") for p in range(npnt)])
                ax.set_xlim(x.min() - 0.75, x.max() + 0.75)
            else:
                ax.set_xlabel(xlabel)
            ax.set_ylabel(label)
        fig.savefig(out / "peaks.png", dpi=150)
        plt.close(fig)
        files.append(str(out / "peaks.png"))
    return files


def ensemble_info(path) -> str:
    """``mpsflood info`` of an ensemble.nc: members by status and the probabilities per grid point."""
    import netCDF4

    from .stats import STATUSES

    with netCDF4.Dataset(path) as ds:
        status = np.asarray(ds["status"][:])
        counts = ", ".join(f"{n} {name}" for code, name in enumerate(STATUSES) if (n := int(np.sum(status == code))))
        swept = [k for k in str(getattr(ds, "swept_keys", "")).split() if k in ds.variables]
        lines = [f"{path}: {ds.source}", f"  title       {ds.title}",
                 f"  members     {len(status)} ({counts}); seed {ds.seed}, {ds.members_per_point} per grid point",
                 f"  drawn       {getattr(ds, 'drawn_keys', '') or '-'}", f"  swept       {' '.join(swept) or '-'}"]
        for p in range(len(ds.dimensions["point"])):
            at = ", ".join(f"{k} = {_show(ds[k][p])}" for k in swept) or "all members"
            if "gap_over_length" in ds.variables:  # a 3-D pier study: the ratio users read
                at += f" (gap / log length {float(ds['gap_over_length'][p]):.3g})"
            probs = "; ".join(
                f"P({e}) = " + _pct(*(float(ds[f"p_{e}{side}"][p]) for side in ("", "_low", "_high"))) for e in EVENTS)
            lines.append(f"  {at}: {int(ds['n_completed'][p])} completed; {probs}")
    return "\n".join(lines)
