"""Command-line interface: ``mpsflood run | check | plot | export | animate | info | ensemble | bench | example |
keys``.

Heavy imports (numpy, numba, netCDF4, matplotlib) live inside the commands so ``mpsflood --help`` is instant.
Exit codes: 0 success, 2 bad config or option, 3 the run blew up (diagnosis printed, file kept), 4 the output
could not be written (a full disk, a file-size limit: the records before kept, resumable), 130 / 143
interrupted by SIGINT / SIGTERM (file closed cleanly).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click

EXIT_CONFIG = 2
EXIT_BLOWUP = 3


def _fail(msg: str, code: int = EXIT_CONFIG):
    click.echo(f"mpsflood: error: {msg}", err=True)
    sys.exit(code)


def _load(config_path, overrides):
    """CONFIG of ``run`` and ``check``: a TOML file; a run file (its config with its recorded overrides, then
    ``overrides``); or, where no such file exists, a shipped config by name (``mpsflood example`` lists them)."""
    from .config import ConfigError, from_embedded, load, loads

    p = Path(config_path)
    try:
        if p.is_file() and _is_netcdf(p):
            return from_embedded(_embedded_config(p), source=str(p), extra=list(overrides))
        if not p.exists():
            from . import resources

            shipped = resources.config(str(config_path))
            if shipped is not None:
                name = shipped.name[:-5]
                if Path(f"{name}.toml").is_file() and str(config_path) != f"{name}.toml":
                    click.echo(f"mpsflood: note: running the shipped config {name}, not ./{name}.toml (name the "
                               "file to run it)", err=True)
                return loads(shipped.read_text(encoding="utf-8"), list(overrides), source=f"{name}.toml (shipped)")
            if os.sep not in str(config_path) and "/" not in str(config_path):
                _fail(f"config file not found: {config_path}, nor a shipped config of that name (mpsflood example "
                      "lists them)")
        return load(config_path, list(overrides))
    except ConfigError as e:
        _fail(str(e))


def _is_netcdf(path) -> bool:
    """A NetCDF-4 (HDF5) or classic NetCDF file, by its first bytes."""
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except OSError:
        return False
    return head.startswith(b"\x89HDF\r\n\x1a\n") or head.startswith(b"CDF")


def _embedded_config(path) -> str:
    """The ``config_toml`` of an mpsflood run file (exit 2 for any other file)."""
    from .ensemble.report import is_ensemble_file

    if is_ensemble_file(path):
        _fail(f"{path} is an ensemble summary; rerun one of its member files (member_NNNN.nc), or run "
              "`mpsflood ensemble` on `mpsflood info ensemble.nc --config`")
    with _open_run(path) as r:
        text = str(getattr(r.ds, "config_toml", ""))
    if not text.strip():
        _fail(f"{path}: an mpsflood run file without its config (no config_toml attribute)")
    return text


def _records_lines(cfg, scene) -> list[str]:
    """``check``'s line on the records: how many, the file's size at most, and warnings where the events cannot
    see what they count (records further apart than the shortest event duration) or the file grows past 2 GiB."""
    from .output.netcdf import record_bytes

    t = cfg.time
    k = int(t.end / t.output_interval + 1e-9)
    n = k + 1 + (t.end - k * t.output_interval > 1e-9 * t.output_interval)  # and one at time.end off the grid
    per, ckpt = record_bytes(len(scene.pos), len(scene.stations), len(scene.bodies), bool(cfg.output.particles),
                             int(scene.pos.shape[1]), len(scene.info.get("force_parts") or ()))
    size = n * per + 2 * ckpt  # the records and the checkpoint's two slots, uncompressed
    out = [f"records: {n} (time.output_interval = {t.output_interval:g} s), file at most {size / 2**20:,.0f} MiB "
           "uncompressed"]
    ev = cfg.events
    shortest = min((d for d in (ev.jam_duration, ev.blocked_duration, ev.average_window) if d > 0), default=0.0)
    has_events = cfg.scene.type == "channel" and (cfg.scene.bridge.enabled or bool(scene.bodies))  # the outcomes
    if has_events and shortest > 0 and t.output_interval > 0.5 * shortest + 1e-12:
        out.append(f"warning: time.output_interval = {t.output_interval:g} s is more than half the shortest event "
                   f"duration ({shortest:g} s, events.*): the outcomes are read from the records and need at least "
                   f"two within it; allowed for outcomes: <= {0.5 * shortest:g} s")
    if size > 2 * 2**30:
        out.append(f"warning: the file may reach {size / 2**30:,.1f} GiB; fewer records (time.output_interval) "
                   "or output.particles = false keep it small")
    return out


def _rerun_notes(path, cfg=None) -> list[str]:
    """What differs between the run that made ``path`` and this rerun (versions, threads, platform; the mesh
    files a 3-D scene reads)."""
    import netCDF4

    from .output.netcdf import provenance

    now = provenance()
    with netCDF4.Dataset(path) as ds:
        was = {k: getattr(ds, k) for k in now if k in ds.ncattrs()}
    notes = []
    if cfg is not None:
        from .scene.common3d import file_mesh_changes

        notes = [f"note: this rerun reads another drawing: {line}" for line in file_mesh_changes(path, cfg)]
    diff = [f"{k} {was[k]} -> {now[k]}" for k in now if k in was and str(was[k]) != str(now[k])]
    if not was:
        return notes + [f"note: {path} does not record its software versions and thread count (made before they "
                        "were recorded)"]
    if diff:
        return notes + [f"note: this rerun differs from the run of {path} in " + "; ".join(diff)
                        + " (the same records bit for bit are checked at the same versions and thread count)"]
    return notes


class _Group(click.Group):
    def main(self, *args, **kwargs):
        kwargs.setdefault("standalone_mode", True)
        try:
            return super().main(*args, **kwargs)
        except click.exceptions.Exit:
            raise


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="mpsflood")
def main():
    """mpsflood: MPS particle simulation of drift-timber floods at bridges (Gotoh, Sakai & Hayashi 2002)."""


@main.command()
@click.argument("config_path", metavar="CONFIG", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="output NetCDF file (default: out/<config name>.nc)")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="override a config value, e.g. --set time.end=0.5 (repeatable)")
@click.option("--overwrite", is_flag=True, help="replace an existing output file")
@click.option("--progress/--no-progress", default=None, help="progress bar (default: on a terminal)")
@click.option("--resume", "resume", type=click.Path(dir_okay=False), default=None,
              help="continue the run in this output file from its last checkpointed record")
def run(config_path, output, overrides, overwrite, progress, resume):
    """Run the scene in CONFIG and write a NetCDF time series.

    CONFIG is a TOML file; a shipped config by name (e.g. sg07; mpsflood example lists them); or a run file
    RUN.nc, to rerun the run that made it: its config with its recorded --set overrides, then these."""
    cfg = _load(config_path, overrides)
    rerun = Path(config_path).is_file() and _is_netcdf(config_path)
    if rerun and not resume:
        if output is None:
            _fail(f"rerunning {config_path}: pass -o NEW.nc (the file to write)")
        if Path(output).resolve() == Path(config_path).resolve():
            _fail(f"-o {output}: that is the run file being rerun; choose another file (or --resume {output} to "
                  "continue it)")
    if rerun:
        for line in _rerun_notes(config_path, cfg):
            click.echo(f"mpsflood: {line}", err=True)
    if resume:
        out = Path(resume)
        if not out.is_file():
            _fail(f"--resume: {out} not found")
    else:
        out = Path(output) if output else Path("out") / (Path(config_path).stem + ".nc")
        if out.exists() and not overwrite:
            _fail(f"output {out} exists; pass --overwrite to replace it, --resume to continue it, or -o to "
                  "choose another file")
        if not out.parent.exists():
            out.parent.mkdir(parents=True, exist_ok=True)
    if progress is None:
        progress = sys.stderr.isatty()
    from .runner import RunRequestError, run_to_file

    try:
        res = run_to_file(cfg, out, resume=bool(resume), progress=progress, config_label=str(config_path),
                          log=lambda line: click.echo(line, err=True))
    except RunRequestError as e:
        _fail(str(e))
    for line in res.messages:
        click.echo(line, err=True)
    sys.exit(res.exit_code)


@main.command()
@click.argument("config_path", metavar="CONFIG", type=click.Path(dir_okay=False))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="override a config value")
def check(config_path, overrides):
    """Validate CONFIG and print the scene: particle counts by kind and the first dt."""
    cfg = _load(config_path, overrides)
    import numpy as np

    from . import kinds as K
    from .scene import build

    scene = build(cfg)
    click.echo(f"{config_path}: valid ({cfg.title})")
    import tomllib

    if not overrides and not tomllib.loads(cfg.text):
        click.echo("  note: the config sets no key: this is every default, a 2-D still-water tank (mpsflood example "
                   "lists configs to start from)")
    click.echo(f"  l0 = {cfg.particles.l0:g} m, particles = {len(scene.pos)}")
    for code, name in enumerate(K.NAMES):
        c = int(np.count_nonzero(scene.kind == code))
        if c:
            click.echo(f"  {name:12s} {c}")
    if scene.bodies:
        sizes = ", ".join(str(len(b.index)) for b in scene.bodies)
        click.echo(f"  timbers      {len(scene.bodies)} ({sizes} particles)")
    from .scene.report import lines as scene_lines  # built faces, timber starts, run length

    for line in scene_lines(cfg, scene):
        click.echo(f"  {line}")
    from .physics.step import Model, water_depth

    m = Model(cfg, scene)
    click.echo(f"  n0 = {m.n0:.4f}, lambda = {m.lam / m.l0 ** 2:.4f} l0^2, first dt = {m.stable_dt():.4g} s, "
               f"end = {cfg.time.end:g} s")
    from .cost import line as cost_line
    from .cost import predict

    click.echo(f"  {cost_line(predict(cfg, m, len(scene.pos)))}")
    if cfg.ensemble.vary:  # an ensemble config: its members on `mpsflood ensemble`'s default local cluster
        from .config import ConfigError
        from .cost import ensemble_line, ensemble_predict, point_lines
        from .ensemble.run import default_workers
        from .ensemble.spec import plan

        try:
            pl = plan(cfg.text, list(overrides), cfg.source)
        except ConfigError as e:
            _fail(str(e))
        ens = ensemble_predict(pl, default_workers(1), 1)
        click.echo(f"  {ensemble_line(ens)}")
        if pl.sweeps:  # a sweep: the lines above are the base config's, each grid point runs its own scene
            click.echo("  the scene above is the base config's; the ensemble's grid points run their own:")
            for line in point_lines(ens):
                click.echo(f"    {line}")
    from .config.checks import contraction_line, laid_depth_line, resolution_line, stream_line

    for line in _records_lines(cfg, scene):
        click.echo(f"  {line}")
    for line in (stream_line(cfg), contraction_line(cfg), resolution_line(cfg), laid_depth_line(cfg)):
        if line:
            click.echo(f"  {line}")
    if m.sound_speed > 0:
        depth = water_depth(scene.info)
        strain = cfg.physics.g * depth / m.sound_speed ** 2  # at the bottom, against the surface
        if m.p_ref > 0:  # the lattice density at rho g H / 2: compressed below mid-depth, expanded above
            where = (f"compressed by {50 * strain:.2g} % at its bottom and expanded by as much at its surface "
                     f"(compression_reference = 'mean': the surface keeps its height)")
        else:
            where = (f"compressed by {100 * strain:.2g} % at its bottom (its surface {25 * strain:.2g} % of the "
                     f"depth lower)")
        click.echo(f"  weakly compressible PPE: c = {m.sound_speed:.4g} m/s; still water of depth {depth:g} m is "
                   + where)


@main.command()
@click.argument("path", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--outdir", type=click.Path(file_okay=False), default="plots", help="output folder")
@click.option("--times", default=None, help="comma-separated times (s) of the snapshots")
@click.option("--window", default=None, help="x0,x1 of the snapshots' window (m; the depth profiles keep the "
              "whole channel)")
def plot(path, outdir, times, window):
    """Plot snapshots, depth profiles and timber tracks from a run's NetCDF file; for an ensemble.nc, the
    fragility curve and the peak distributions."""
    try:
        from .plotting import plot_all
    except ImportError as e:  # pragma: no cover
        _fail(f"plotting needs matplotlib ({e}); pip install matplotlib")
    tl = _floats(times, "--times") if times else None
    win = tuple(_floats(window, "--window")) if window else None
    if win is not None and (len(win) != 2 or win[0] >= win[1]):
        _fail(f"--window {window}: allowed is x0,x1 with x0 < x1 (m)")
    from .ensemble.report import is_ensemble_file, plot_ensemble

    if is_ensemble_file(path):
        for f in plot_ensemble(path, outdir):
            click.echo(f)
        return
    from .output.reader import RunFileError

    run = _open_run(path)  # not an mpsflood run, or an empty one: exit 2 with one line
    try:
        if tl:
            run.select(tl, option="--times")  # each time within the run, as export and animate ask
    except RunFileError as e:
        _fail(str(e))
    finally:
        run.close()
    try:
        files = plot_all(path, outdir, tl, win)
    except ValueError as e:
        _fail(str(e))
    for f in files:
        click.echo(f)


@main.command()
@click.argument("path", metavar="RUN.nc", type=click.Path(exists=True, dir_okay=False))
@click.option("-o", "--outdir", type=click.Path(file_okay=False), default="report", show_default=True,
              help="output folder: index.html and its figures")
def report(path, outdir):
    """One HTML page to send (DIR/index.html, its figures beside it; opens in a browser from the folder): the
    outcomes, the backwater and each solid's force against time, the fates, side and plan views, the figures of
    `mpsflood plot`, the run's summary and its config. An ensemble's summary (ensemble.nc): its members,
    probabilities and figures."""
    _need("matplotlib", "report", "matplotlib")
    from .ensemble.report import is_ensemble_file
    from .plotting.report import ensemble_report, run_report

    if is_ensemble_file(path):
        page = ensemble_report(path, outdir)
    else:
        _open_run(path).close()  # not an mpsflood run, or an empty one: exit 2 with one line
        try:
            page = run_report(path, outdir)
        except ValueError as e:
            _fail(str(e))
    click.echo(f"{page} (open it in a browser; the figures are beside it)")


def _need(module, what, package):
    """Exit 2 with the install line when an optional package is missing."""
    import importlib.util

    if importlib.util.find_spec(module) is None:
        _fail(f"{what} needs the package {package}: pip install {package} (or pip install 'mpsflood[viz]')")


def _open_run(path):
    from .output.reader import Run, RunFileError

    try:
        return Run(path)
    except RunFileError as e:
        _fail(str(e))


def _floats(text, option):
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        _fail(f"{option} {text!r}: allowed is comma-separated numbers, e.g. 1.7,2.2")


def _progress_bar(n, label, enabled):
    import contextlib

    if not enabled:
        return contextlib.nullcontext(None)
    return click.progressbar(length=n, label=label, file=sys.stderr, show_pos=True)


@main.command()
@click.argument("path", metavar="RUN.nc", type=click.Path(dir_okay=False))
@click.option("-o", "--outdir", type=click.Path(file_okay=False), required=True, help="output folder")
@click.option("--format", "fmt", type=click.Choice(["vtk", "csv"]), default="vtk", show_default=True,
              help="vtk: one .vtp per record and a .pvd time series for ParaView; csv: one .csv per record")
@click.option("--times", default=None, help="comma-separated times (s): the records nearest to them")
@click.option("--every", default=1, show_default=True, type=int, help="every N-th record (without --times)")
@click.option("--progress/--no-progress", default=None, help="progress bar (default: on a terminal)")
def export(path, outdir, fmt, times, every, progress):
    """Export a run's particle records for ParaView (VTK PolyData + .pvd) or spreadsheets (CSV)."""
    if fmt == "vtk":
        _need("vtkmodules", "export --format vtk", "vtk")
    from .output.reader import RunFileError
    from .output.vtk import export as do_export

    with _open_run(path) as run:
        try:
            ks = run.select(_floats(times, "--times") if times else None, every)
            run.require_particles("export")
        except RunFileError as e:
            _fail(str(e))
        if progress is None:
            progress = sys.stderr.isatty()
        with _progress_bar(len(ks), f"export {len(ks)} records", progress) as bar:
            files = do_export(run, outdir, ks, fmt, progress=bar.update if bar is not None else None)
    main_file = files[-1] if fmt == "vtk" else Path(outdir)
    click.echo(f"{len(ks)} records -> {main_file}" + (" (open it in ParaView)" if fmt == "vtk" else ""))


@main.command()
@click.argument("path", metavar="RUN.nc", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(dir_okay=False), required=True, help="FILE.gif or FILE.mp4")
@click.option("--color", "colour", default="kind", show_default=True, help="kind, pressure or speed")
@click.option("--window", default=None, help="x0,x1 of the view (m; default: around the bridge, or the scene)")
@click.option("--fps", default=10.0, show_default=True, type=float, help="frames per second")
@click.option("--span", default=None, help="t0,t1: only the records in this span (s)")
@click.option("--every", default=1, show_default=True, type=int, help="every N-th record")
@click.option("--size", default=None, help="WIDTHxHEIGHT in pixels (default 960 wide, height from the view)")
@click.option("--view", default="side", show_default=True,
              help="side (x-y) or, for a 3-D run, plan (x-z, from above)")
@click.option("--progress/--no-progress", default=None, help="progress bar (default: on a terminal)")
def animate(path, output, colour, window, fps, span, every, size, view, progress):
    """Animate a run's particles into a GIF or an MP4 (timbers outlined, the deck drawn, time stamp, colour bar);
    a 3-D run from the side or from above (--view plan)."""
    _need("matplotlib", "animate", "matplotlib")
    if output.lower().endswith(".mp4"):
        _need("imageio_ffmpeg", "animate to .mp4", "imageio-ffmpeg")
    from .output.reader import RunFileError
    from .plotting.animation import animate as do_animate
    from .plotting.animation import parse_size

    with _open_run(path) as run:
        try:
            win = _floats(window, "--window") if window else None
            if win is not None and (len(win) != 2 or win[0] >= win[1]):
                raise RunFileError(f"--window {window}: allowed is x0,x1 with x0 < x1 (m)")
            ks = run.select(None, every)
            if span:
                t01 = _floats(span, "--span")
                if len(t01) != 2 or t01[0] > t01[1]:
                    raise RunFileError(f"--span {span}: allowed is t0,t1 with t0 <= t1 (s)")
                near = run.select(t01, option="--span")
                first, last = near[0], near[-1]
                ks = [k for k in ks if first <= k <= last]
            wh = parse_size(size) if size else None
            if progress is None:
                progress = sys.stderr.isatty()
            with _progress_bar(len(ks), f"animate {len(ks)} frames", progress) as bar:
                res = do_animate(run, output, colour, win, fps, ks, wh,
                                 progress=bar.update if bar is not None else None, view=view)
        except RunFileError as e:
            _fail(str(e))
    size_mb = Path(res["path"]).stat().st_size / 1e6
    click.echo(f"{res['frames']} frames, {res['size'][0]}x{res['size'][1]} px, {size_mb:.2f} MB -> {res['path']}")


@main.command()
@click.argument("path", metavar="RUN.nc", type=click.Path(dir_okay=False))
@click.option("--config", "show_config", is_flag=True,
              help="print the run's config (its --set overrides applied) as TOML that `mpsflood run` accepts")
def info(path, show_config):
    """What a run holds at a glance: title, status, times, particles by kind, events, size, software."""
    from .ensemble.report import ensemble_info, is_ensemble_file
    from .output.info import summary

    if show_config:
        from .config import ConfigError, resolved_toml

        text = _embedded_ensemble_config(path) if is_ensemble_file(path) else _embedded_config(path)
        try:
            click.echo(resolved_toml(text, source=str(path)), nl=False)
        except ConfigError as e:
            _fail(str(e))
        return
    if is_ensemble_file(path):
        click.echo(ensemble_info(path))
        return
    with _open_run(path) as run:
        click.echo(summary(run))


def _embedded_ensemble_config(path) -> str:
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        return str(getattr(ds, "config_toml", ""))


@main.command()
@click.argument("name", required=False)
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="write the config to this file (default: print it)")
@click.option("--overwrite", is_flag=True, help="replace an existing file")
def example(name, output, overwrite):
    """The shipped configs: without NAME, list them with their titles; with NAME, print it or write it to a file
    (-o) to edit and run."""
    from . import resources

    names = resources.config_names()
    if name is None:
        if output:
            _fail("-o needs a NAME: mpsflood example NAME -o FILE")
        width = max(len(n) for n in names)
        for n in names:
            click.echo(f"{n:{width}s}  {resources.config_title(resources.config_text(n))}")
        click.echo(f"\n{len(names)} shipped configs: mpsflood run NAME runs one, mpsflood example NAME -o FILE "
                   "writes one out to edit", err=True)
        return
    if resources.config(name) is None:
        _fail(f"no shipped config {name!r}; allowed: {', '.join(names)}")
    text = resources.config_text(name)
    if output is None:
        click.echo(text, nl=False)
        return
    out = Path(output)
    if out.exists() and not overwrite:
        _fail(f"{out} exists; pass --overwrite to replace it")
    if out.parent != Path("") and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    click.echo(f"{name} -> {out} (mpsflood run {out})", err=True)


@main.command()
@click.argument("config_path", metavar="CONFIG", type=click.Path(dir_okay=False))
@click.option("-o", "--outdir", type=click.Path(file_okay=False), required=True,
              help="folder of the member files and ensemble.nc (on a cluster: a path every worker can write)")
@click.option("--members", type=int, default=None, help="members per grid point (default: ensemble.members)")
@click.option("--workers", type=int, default=None,
              help="worker processes of the local cluster (default: cores / threads)")
@click.option("--threads", type=int, default=1, show_default=True, help="numba threads per member")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a local cluster on 127.0.0.1)")
@click.option("--dashboard", is_flag=True, help="serve the local cluster's Dask dashboard on 127.0.0.1:8787")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help="override a config value (every member)")
@click.option("--progress/--no-progress", default=None, help="progress bar (default: on a terminal)")
@click.option("--drop-checkpoints", is_flag=True,
              help="rewrite each completed member's file without its checkpoint, as it completes and those an "
                   "earlier call completed (a 3-D member's checkpoint is most of its file: 14-27 MB at l0 = 0.1 m "
                   "against some 250 kB of series and outcomes); a failed or interrupted member keeps its own, to "
                   "resume from")
def ensemble(config_path, outdir, members, workers, threads, scheduler, dashboard, overrides, progress,
             drop_checkpoints):
    """Run the [ensemble] of CONFIG on Dask; write DIR/member_NNNN.nc and DIR/ensemble.nc (probabilities)."""
    from .config import ConfigError
    from .ensemble.spec import plan

    path = Path(config_path)
    if not path.is_file():
        from . import resources

        path = resources.config(str(config_path)) if not path.exists() else None  # a shipped config by name
        if path is None:
            _fail(f"config file not found: {config_path}")
    try:
        pl = plan(path.read_text(encoding="utf-8"), list(overrides), str(config_path), members)
    except ConfigError as e:
        _fail(str(e))
    except UnicodeDecodeError as e:
        _fail(f"{config_path}: not UTF-8 text: {e}")
    if threads < 1:
        _fail(f"--threads {threads}: allowed is an integer >= 1")
    if workers is not None and workers < 1:
        _fail(f"--workers {workers}: allowed is an integer >= 1")
    cores = os.cpu_count() or 1
    from .ensemble.run import default_workers

    k = workers or default_workers(threads)
    if not scheduler and k * threads > cores:
        _fail(f"--workers {k} x --threads {threads} = {k * threads} exceeds this machine's {cores} cores; "
              "allowed: workers x threads <= cores")
    if progress is None:
        progress = sys.stderr.isatty()
    from .ensemble.report import summary_table
    from .ensemble.run import FINAL, EnsembleError, check_folder, run_ensemble

    try:
        rows = check_folder(pl, outdir)  # before anything is announced or run
    except EnsembleError as e:
        _fail(str(e))

    n = len(pl.members)
    if not any(v.values is None for v in pl.varies) and pl.base.ensemble.members > 1:
        click.echo("nothing is drawn (no perturb entry): one member per grid point", err=True)
    where = scheduler or f"a local cluster of {k} worker processes"
    click.echo(f"{n} members ({len(pl.points)} grid points x {pl.members_per_point}) on {where}, "
               f"{threads} thread(s) each -> {outdir}", err=True)
    todo = [m for m, r in zip(pl.members, rows, strict=True) if r["status"] not in FINAL]
    if todo and not scheduler:  # what is left to run, on this machine
        from dataclasses import replace

        from .cost import ensemble_line, ensemble_predict

        click.echo(ensemble_line(ensemble_predict(replace(pl, members=todo), k, threads)), err=True)
    done = {"n": 0}

    def report(i, row):
        done["n"] += 1
        why = f": {row.get('failure', '')}" if row["status"] == "failed" else ""
        if bar is not None:
            if why:
                click.echo(f"\n{pl.members[i].name} failed{why}", err=True)
            bar.update(1)
        else:
            click.echo(f"{pl.members[i].name} {row['status']}{why} ({done['n']} of the {len(todo)} to run)", err=True)

    bar = None
    code = 0
    import signal

    caught = {"sig": signal.SIGINT}

    def stop(signum, frame):  # SIGINT and SIGTERM stop the ensemble cleanly, as they stop `mpsflood run`, even
        caught["sig"] = signum  # where the shell started us with SIGINT ignored (a background job)
        raise KeyboardInterrupt

    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with _progress_bar(len(todo), "members", progress) as bar:  # the members this call runs
            res = run_ensemble(pl, outdir, workers, threads, scheduler, dashboard, on_done=report,
                               log=lambda line: click.echo(line, err=True), rows=rows,
                               drop_checkpoints=drop_checkpoints)
    except KeyboardInterrupt as e:
        res = e.args[0] if e.args and isinstance(e.args[0], dict) else None
        click.echo("\ninterrupted: finished members kept; run the same command again to resume", err=True)
        code = 130 if caught["sig"] == signal.SIGINT else 143
        if res is None:
            sys.exit(code)
    except EnsembleError as e:
        _fail(str(e))
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    click.echo(summary_table(pl, res["stats"]))
    left = f" ({res['ran'] - res['finished']} not finished: run the same command again)" if res["interrupted"] else ""
    click.echo(f"{res['finished']} members run{left}, {res['skipped']} skipped, wall {res['wall_s']:.1f} s -> "
               f"{Path(outdir) / 'ensemble.nc'}", err=True)
    full = sum(r.get("failure_check") == "output" for r in res["rows"])
    if full:  # exit 4, as `mpsflood run` does
        click.echo(f"mpsflood: error: {full} members could not write their files (a full disk or a file-size "
                   "limit); free some room and run the same command again to finish them", err=True)
        code = code or 4
    sys.exit(code)


@main.command()
@click.option("--full", is_flag=True, help="the long suite (larger sizes, more points)")
@click.option("--smoke", is_flag=True, help="a two-minute slice (used in CI)")
@click.option("-o", "--outdir", type=click.Path(file_okay=False), default="benchmarks/results",
              help="results folder")
@click.option("--threads", default=None, help="comma-separated thread counts (default 1,2)")
@click.option("--only", default=None,
              help="comma-separated sections to run (throughput, work_precision, variants, scene_costs, stability, "
                   "output, timestep, sound_speed, paper_cases, throughput3d, work_precision3d); their results are "
                   "merged into the folder's "
                   "results.json. timestep (the Courant number against the dam-break fronts, as ensembles, "
                   "minutes) and sound_speed (the weakly compressible PPE against the dam-break impact and fronts, "
                   "ensembles, minutes) run only when named, or with --full or --smoke; paper_cases (the paper's "
                   "three cases as placement ensembles per pressure setting, about 31 minutes) only when named; "
                   "throughput3d (SPHERIC test 2 by spacing) and work_precision3d (the 3-D time step and radii "
                   "against SPHERIC, the still tank and the approach flow, about 40 minutes; a one-minute slice "
                   "with --smoke) with --full or when named")
def bench(full, smoke, outdir, threads, only):
    """Benchmarks: throughput by phase, work-precision, pressure-scheme variants, scene costs, stability map, output
    costs, and (on request) the time step's cost in accuracy and the weakly compressible PPE's ensembles."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from .bench import check_sections, run_bench

    try:
        tl = [int(t) for t in threads.split(",")] if threads else None
    except ValueError:
        raise click.BadParameter(f"{threads!r}: expected comma-separated integers such as 1,2",
                                 param_hint="--threads") from None
    sel = [s.strip() for s in only.split(",") if s.strip()] if only else None
    if sel:
        try:
            check_sections(sel)
        except ValueError as e:
            raise click.BadParameter(str(e), param_hint="--only") from None
    run_bench(outdir, full=full, smoke=smoke, threads=tl, only=sel)


@main.command()
@click.argument("prefix", required=False, default="")
@click.option("--markdown", is_flag=True, help="the whole reference as the docs page (docs/reference/config.md)")
def keys(prefix, markdown):
    """Config keys with their default, unit, allowed values and meaning; PREFIX selects a table or a key
    (e.g. pressure, scene.timbers, time.cfl)."""
    from . import keys as ref

    if markdown:
        if prefix:
            _fail("--markdown writes every key; give no PREFIX with it")
        click.echo(ref.markdown(), nl=False)
        return
    try:
        click.echo(ref.text(ref.select(prefix)))
    except ValueError as e:
        _fail(str(e))


if __name__ == "__main__":  # pragma: no cover
    main()
