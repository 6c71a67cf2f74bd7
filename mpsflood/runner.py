"""One run from a loaded config to a NetCDF file: what ``mpsflood run`` does, and what each ensemble member does.

:func:`run_to_file` builds the scene, writes every record, resumes from a file's last checkpoint when asked,
and on the way out sets ``status`` (completed / interrupted / failed, with the diagnosis) and the run's outcomes
(:mod:`mpsflood.events`). Problems with the request itself (a resume without a checkpoint) raise
:class:`RunRequestError`; a run that blows up is not an exception here but a result with ``status = "failed"``.
"""

from __future__ import annotations

import shlex
import signal
from dataclasses import dataclass, field
from pathlib import Path

EXIT_BLOWUP = 3
EXIT_OUTPUT = 4  # the output file could not be written (a full disk, a file-size limit): resumable


class RunRequestError(ValueError):
    """The run cannot start as asked (one line, for exit code 2)."""


@dataclass
class RunResult:
    path: str
    status: str  # completed | interrupted | failed
    exit_code: int  # 0, 130 / 143 (SIGINT / SIGTERM), 3 (failed)
    t: float
    records: int
    summary: object = None  # simulation.Summary (None for a failed run)
    outcomes: object = None  # events.Outcomes (None without a bridge)
    failure_check: str = ""
    failure: str = ""
    messages: list[str] = field(default_factory=list)  # lines for the terminal


def _completed_to(path):
    """(the last record's time, the record count) of a completed run file, else None (not completed, no records,
    or not a file netCDF4 reads: the resume's own checks then say what is wrong)."""
    import netCDF4

    try:
        with netCDF4.Dataset(path) as ds:
            if str(getattr(ds, "status", "")) != "completed" or len(ds.dimensions.get("time", ())) == 0:
                return None
            return float(ds["time"][-1]), len(ds.dimensions["time"])
    except (OSError, KeyError, IndexError):
        return None


def run_to_file(cfg, out, resume: bool = False, progress: bool = False, config_label: str = "the config",
                log=None) -> RunResult:
    """Run ``cfg`` into ``out`` (a new file, or with ``resume`` the same file from its last checkpoint).

    ``log`` (a function of one line) gets the resume notice and the simulation's progress lines; the lines of the
    final report come back in ``RunResult.messages``."""
    from .output.netcdf import Writer, read_checkpoint
    from .output.space import OutputError
    from .simulation import Simulation, SimulationError

    out = Path(out)
    if resume:  # a completed run to this end: nothing to run, and nothing to build (a 3-D scene takes minutes)
        done = _completed_to(out)
        if done is not None and cfg.time.end <= done[0] + 1e-9 * max(1.0, cfg.time.end):
            return RunResult(str(out), "completed", 0, done[0], done[1], messages=[
                f"{out} is already completed to t = {done[0]:g} s (time.end = {cfg.time.end:g} s): nothing to "
                "run; its records and outcomes are unchanged (mpsflood info reads them)"])
        from .scene.common3d import file_mesh_changes

        changed = file_mesh_changes(out, cfg)  # unreadable: the resume's own checks below say what is wrong
        if changed:  # a resumed run on another drawing would mix two geometries in one file
            raise RunRequestError(f"--resume: {out} was run on other drawings than the config reads now: "
                                  + "; ".join(changed) + "; resume with the drawings the run read (its "
                                  "mesh_sources attribute), or start a new run")
    sim = Simulation(cfg, progress=progress, log=log)
    m = sim.model
    messages: list[str] = []
    if resume:
        try:
            writer = Writer(out, cfg, sim.scene, len(sim.scene.bodies), cfg.output.particles, mode="a")
        except (OSError, KeyError) as e:
            raise RunRequestError(f"--resume: {out} holds no checkpoint to resume from ({e})") from None
        ck = read_checkpoint(writer.ds)
        if ck is None:
            writer.close()
            raise RunRequestError(f"--resume: {out} holds no checkpoint to resume from")
        if len(ck["pos"]) != m.n:
            writer.close()
            raise RunRequestError(f"--resume: {out} has {len(ck['pos'])} particles but {config_label} builds {m.n}; "
                                  "use the config the run was started with")
        sim.restore(ck)
        writer.truncate_to(int(ck["state"][3]) + 1)
        try:
            writer.set_attrs(status="running", resumed_from=m.t)
        except OutputError as e:
            writer.abandon()
            return _output_failed(e, out, m, writer.n, writer.n - 1, config_label, messages)
        if log is not None:
            log(f"resuming {out} at t = {m.t:.6g} s (record {writer.n - 1})")
    else:
        out.parent.mkdir(parents=True, exist_ok=True)
        try:
            writer = Writer(out, cfg, sim.scene, len(sim.scene.bodies), cfg.output.particles)
        except OutputError as e:  # not even the header fits: no file is left
            out.unlink(missing_ok=True)
            messages.append(f"mpsflood: error: {e}; free some room (or raise the limit) and run it again")
            return RunResult(str(out), "failed", EXIT_OUTPUT, 0.0, 0, None, None, "output", str(e), messages)
    try:
        summ = sim.run(writer)
    except SimulationError as e:
        try:
            writer.set_attrs(status="failed", failure_check=e.check, failure=str(e))
            outcomes = writer.write_events(cfg)  # outcomes from the records kept (mpsflood.events)
            writer.close()
        except OutputError as oe:
            writer.abandon()
            messages.append(f"mpsflood: run failed ({e.check}): {e}")
            return _output_failed(oe, out, m, writer.n, writer.checkpoint_record, config_label, messages)
        messages += [f"mpsflood: run failed ({e.check}): {e}",
                     f"mpsflood: {writer.n} records up to the last good one kept in {out}"]
        return RunResult(str(out), "failed", EXIT_BLOWUP, m.t, writer.n, None, outcomes, e.check, str(e), messages)
    except OutputError as e:  # a full disk, a file-size limit: the records before it kept, resumable
        writer.abandon()
        return _output_failed(e, out, m, writer.n, writer.checkpoint_record, config_label, messages)
    except BaseException:  # anything else (a bug, a worker being stopped): the file closed, readable, resumable
        writer.close()
        raise
    code = 0
    try:
        wall = writer.wall_attrs(m)
        if summ.status == "interrupted":
            writer.set_attrs(status="interrupted", interrupted_at=m.t, **wall)
            code = 130 if sim.stop_signal == signal.SIGINT else 143
        else:
            writer.set_attrs(status="completed", **wall)
        outcomes = writer.write_events(cfg)  # from every record in the file, a resumed run's earlier ones included
        writer.close()
    except OutputError as e:
        writer.abandon()
        return _output_failed(e, out, m, writer.n, writer.checkpoint_record, config_label, messages)
    messages.append(
        f"{summ.status}: t = {m.t:.4g} s, {summ.steps} steps, {summ.records} records, wall {summ.wall:.1f} s "
        f"(first step incl. compile {summ.compile_wall:.1f} s), {summ.rate / 1e6:.3f} M particle-steps/s -> {out}")
    if m.n_escaped and cfg.scene.dimension == 3 and cfg.scene.type == "channel":
        messages.append(f"escapes: {m.n_escaped} fluid particles left over the side walls' top "
                        f"(scene.channel.wall_height) and were removed (n_escaped in {out})")
    elif m.n_escaped and cfg.scene.dimension == 3:
        messages.append(f"escapes: {m.n_escaped} fluid particles left over the top of the open tank and were "
                        f"removed (n_removed in {out})")
    elif m.n_escaped:
        messages.append(f"escapes: {m.n_escaped} fluid particles left the domain in a splash and were removed "
                        f"(n_escaped in {out}; escapes.action = 'fail' stops the run instead)")
    if outcomes is not None:
        messages.append(f"outcomes: {outcomes.summary()}")
    from .scene.report import lines as scene_lines  # built faces off the config's values, a run too short

    messages += scene_lines(cfg, sim.scene, with_timbers=False)
    return RunResult(str(out), summ.status, code, m.t, writer.n, summ, outcomes, messages=messages)


def _output_failed(e, out, m, n_records: int, ckpt_record, config_label: str, messages: list[str]) -> RunResult:
    """The result of a run whose output could not be written (exit 4): the message names the file, what is kept
    and how to go on. The file's status stays 'running', so an ensemble runs the member again (resumed)."""
    if n_records == 0:  # nothing but the header: the file goes, so that the same command runs it again
        Path(out).unlink(missing_ok=True)
        kept = "no record was written (the file is removed)"
        ckpt_record = None
    elif e.kept:
        kept = f"the {n_records} records before it are kept and readable"
    else:
        kept = f"the write failed part-way: the file may be damaged after its {n_records} records"
    from .config import OVERRIDES_MARK

    sets = "".join(f" --set {shlex.quote(line[2:])}" for line in m.cfg.text.partition(OVERRIDES_MARK)[2].splitlines()
                   if line.startswith("# "))
    again = (f"free some room (or raise the limit) and continue with `mpsflood run {shlex.quote(config_label)}{sets} "
             f"--resume {shlex.quote(str(out))}` (from its last checkpoint, record {ckpt_record})"
             if ckpt_record is not None else "free some room (or raise the limit) and run it again")
    text = f"{e}; {kept}; {again}"
    messages.append(f"mpsflood: error: {text}")
    return RunResult(str(out), "failed", EXIT_OUTPUT, m.t, n_records, None, None, "output", text, messages)
