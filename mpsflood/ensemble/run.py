"""Running the members on dask.distributed: a LocalCluster of worker processes, or an existing scheduler.

Each member is one task, :func:`run_member`, executed in a worker process: it loads the member's config (the
file's text with the command line's and the member's ``--set`` overrides) and runs it with
:func:`mpsflood.runner.run_to_file` into ``DIR/member_NNNN.nc``, exactly as ``mpsflood run`` would. A member
whose file says ``completed`` or ``failed`` is not run again; one that was interrupted (``interrupted``, or
``running`` after a kill) resumes from its last checkpoint. On a cluster of machines, ``DIR`` must be a path
every worker can write (a shared file system).
"""

from __future__ import annotations

import asyncio
import os
import time
import uuid
import warnings
from collections.abc import Callable
from pathlib import Path

from .spec import Plan
from .stats import read_member, write_summary

FINAL = ("completed", "failed")


class EnsembleError(RuntimeError):
    """The ensemble cannot run as asked (one line, for exit code 2): the scheduler cannot be reached, or the
    folder holds members of a different ensemble."""


def same_member(recorded: str, text: str) -> bool:
    """A member file's recorded config text runs the same member as ``text``: the same text, or the same values
    once each text's recorded overrides are applied, the title aside (an edit of the config's comments, layout
    or title changes nothing that runs)."""
    if recorded == text:
        return True
    from ..config import ConfigError, from_embedded

    def values(t):
        d = from_embedded(t).root.to_dict()
        d.pop("title", None)
        return d

    try:
        return values(recorded) == values(text)
    except ConfigError:
        return False


def check_folder(pl: Plan, out, rows: list[dict] | None = None) -> list[dict]:
    """Every existing member file must have been made from this member's config (same values: file, overrides,
    draws; its comments may differ, :func:`same_member`). Returns the members' rows (:func:`read_member`), read
    here unless given."""
    out = Path(out)
    if rows is None:
        rows = [read_member(out / f"{m.name}.nc") for m in pl.members]
    for m, r in zip(pl.members, rows, strict=True):
        if r["status"] == "not_run" or "config_toml" not in r:
            continue
        if not same_member(r["config_toml"], m.text):
            raise EnsembleError(f"{out / (m.name + '.nc')} was made by a different ensemble (another config, --set, "
                                "seed or number of grid points); use another -o folder or remove its member files")
    return rows


def run_member(text: str, overrides: list[str], source: str, path: str, threads: int,
               drop_checkpoint: bool = False) -> dict:
    """One member in a worker process; returns the row of :func:`mpsflood.ensemble.stats.read_member`. With
    ``drop_checkpoint`` a completed member's file is rewritten without its checkpoint
    (:func:`mpsflood.output.netcdf.drop_checkpoint`)."""
    os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
    import numba

    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    from ..config import loads
    from ..runner import RunRequestError, run_to_file

    p = Path(path)
    row = read_member(p)
    if row["status"] in FINAL:
        return row
    cfg = loads(text, overrides, source=source)
    t0 = time.perf_counter()
    try:
        res = run_to_file(cfg, p, resume=row["status"] == "interrupted", log=lambda line: None)
    except RunRequestError:  # an interrupted file without a checkpoint: start it again
        p.unlink(missing_ok=True)
        res = run_to_file(cfg, p, resume=False, log=lambda line: None)
    if res.failure_check == "output":  # a full disk: failed in this summary; the file (status 'running', or none)
        row = {"status": "failed", "failure_check": "output", "failure": res.failure, "t": res.t}  # is resumed
    else:  # by the next run of the same command
        row = read_member(p)
        if drop_checkpoint and row["status"] == "completed":
            from ..output.netcdf import drop_checkpoint as drop

            drop(p)
            row = read_member(p)
    row["wall_s"] = time.perf_counter() - t0
    return row


def drop_finished_checkpoints(out: Path, pl: Plan, rows: list[dict]) -> int:
    """Rewrite the completed members' files of ``out`` that still hold a checkpoint without it
    (:func:`mpsflood.output.netcdf.drop_checkpoint`); returns how many."""
    import netCDF4

    from ..output.netcdf import drop_checkpoint

    n = 0
    for m, r in zip(pl.members, rows, strict=True):
        path = out / f"{m.name}.nc"
        if r["status"] != "completed":
            continue
        with netCDF4.Dataset(path) as ds:
            has = "ckpt_time" in ds.variables
        if has:
            drop_checkpoint(path)
            n += 1
    return n


def default_workers(threads: int) -> int:
    return max(1, (os.cpu_count() or 1) // max(1, threads))


def run_ensemble(pl: Plan, outdir, workers: int | None = None, threads: int = 1, scheduler: str | None = None,
                 dashboard: bool = False, on_done: Callable[[int, dict], None] | None = None,
                 log: Callable[[str], None] = print, rows: list[dict] | None = None,
                 drop_checkpoints: bool = False) -> dict:
    """Run every unfinished member of ``pl`` into ``outdir`` and write ``outdir/ensemble.nc`` (``rows``: the
    members' rows from :func:`check_folder`, if the caller has read them already).

    Returns ``{"rows", "stats", "ran", "finished", "skipped", "wall_s", "interrupted"}`` (``ran``: the members
    this call started; ``finished``: those of them that ended, completed or failed, before it returned).
    ``on_done(index, row)`` is called as each member finishes (a progress bar). KeyboardInterrupt cancels the
    members still running (their files keep their checkpoints), writes the summary of what finished, and is
    re-raised."""
    from dask.distributed import Client, LocalCluster, as_completed

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    rows = check_folder(pl, out, rows)
    if drop_checkpoints:  # the members an earlier call completed, too
        drop_finished_checkpoints(out, pl, rows)
    todo = [i for i, r in enumerate(rows) if r["status"] not in FINAL]
    skipped = len(rows) - len(todo)
    if skipped:
        log(f"{skipped} of {len(rows)} members already finished in {out}: skipped")
    t0 = time.perf_counter()
    cluster = None
    interrupted = False
    if todo:
        client = None
        try:
            try:
                if scheduler:
                    client = Client(scheduler, timeout="10s")
                else:
                    k = workers or default_workers(threads)
                    with warnings.catch_warnings():  # a second ensemble on the machine: its scheduler's HTTP
                        # endpoint takes another port than 8787 (no dashboard unless asked), which Dask warns of
                        if not dashboard:
                            warnings.filterwarnings("ignore", message="Port 8787 is already in use")
                        cluster = LocalCluster(n_workers=k, threads_per_worker=1, processes=True, host="127.0.0.1",
                                               dashboard_address="127.0.0.1:8787" if dashboard else None,
                                               silence_logs=40)
                    client = Client(cluster)
            except (OSError, ValueError, TimeoutError) as e:
                raise EnsembleError(f"--scheduler {scheduler}: cannot reach it ({e})" if scheduler else
                                    f"cannot start a local Dask cluster ({e})") from None
            futures = {}
            tag = uuid.uuid4().hex[:12]  # task keys unique on a shared scheduler
            for i in todo:
                m = pl.members[i]
                fut = client.submit(run_member, pl.text, pl.overrides + m.overrides, pl.base.source,
                                    str((out / f"{m.name}.nc").resolve()), threads, drop_checkpoints,
                                    key=f"mpsflood-{m.name}-{tag}", pure=False, retries=0)
                futures[fut] = i
            try:
                for fut in as_completed(futures):
                    i = futures[fut]
                    try:
                        rows[i] = fut.result()
                    except (Exception, asyncio.CancelledError) as e:  # a worker died, the task raised or was
                        rows[i] = read_member(out / f"{pl.members[i].name}.nc")  # cancelled: the others go on
                        if rows[i]["status"] not in FINAL:
                            rows[i] = {"status": "failed", "failure": f"{type(e).__name__}: {e}"}
                    if on_done is not None:
                        on_done(i, rows[i])
            except KeyboardInterrupt:
                interrupted = True
                client.cancel(list(futures))
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
    if interrupted:
        rows = [read_member(out / f"{m.name}.nc") for m in pl.members]
    try:
        stats = write_summary(out / "ensemble.nc", pl, rows)
    except (OSError, RuntimeError) as e:  # a full disk: the summary of the last run that could write it is kept
        Path(str(out / "ensemble.nc") + ".tmp").unlink(missing_ok=True)
        raise EnsembleError(f"cannot write {out / 'ensemble.nc'}: {e}; the member files are kept: free some room "
                            "and run the same command again") from None
    res = {"rows": rows, "stats": stats["points"], "ran": len(todo), "skipped": skipped,
           "finished": sum(rows[i]["status"] in FINAL for i in todo),
           "wall_s": time.perf_counter() - t0, "interrupted": interrupted}
    if interrupted:
        raise KeyboardInterrupt(res)
    return res
