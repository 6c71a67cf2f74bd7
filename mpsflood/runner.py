"""One run from a loaded config to a NetCDF file: what ``mpsflood run`` does, and what each ensemble member does.

:func:`run_to_file` builds the scene, writes every record, resumes from a file's last checkpoint when asked,
and on the way out sets ``status`` (completed / interrupted / failed, with the diagnosis) and the run's outcomes
(:mod:`mpsflood.events`). Problems with the request itself (a resume without a checkpoint) raise
:class:`RunRequestError`; a run that blows up is not an exception here but a result with ``status = "failed"``.
"""

from __future__ import annotations

import signal
from dataclasses import dataclass, field
from pathlib import Path

EXIT_BLOWUP = 3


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


def run_to_file(cfg, out, resume: bool = False, progress: bool = False, config_label: str = "the config",
                log=None) -> RunResult:
    """Run ``cfg`` into ``out`` (a new file, or with ``resume`` the same file from its last checkpoint).

    ``log`` (a function of one line) gets the resume notice and the simulation's progress lines; the lines of the
    final report come back in ``RunResult.messages``."""
    from .output.netcdf import Writer, read_checkpoint
    from .simulation import Simulation, SimulationError

    if cfg.scene.dimension == 3:  # the 3-D file: z, w and the probe series (output.netcdf3d)
        from .output.netcdf3d import Writer3D as Writer
    out = Path(out)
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
        writer.set_attrs(status="running", resumed_from=m.t)
        if log is not None:
            log(f"resuming {out} at t = {m.t:.6g} s (record {writer.n - 1})")
    else:
        out.parent.mkdir(parents=True, exist_ok=True)
        writer = Writer(out, cfg, sim.scene, len(sim.scene.bodies), cfg.output.particles)
    try:
        summ = sim.run(writer)
    except SimulationError as e:
        writer.set_attrs(status="failed", failure_check=e.check, failure=str(e))
        outcomes = writer.write_events(cfg)  # outcomes from the records kept (mpsflood.events)
        writer.close()
        messages += [f"mpsflood: run failed ({e.check}): {e}",
                     f"mpsflood: {writer.n} records up to the last good one kept in {out}"]
        return RunResult(str(out), "failed", EXIT_BLOWUP, m.t, writer.n, None, outcomes, e.check, str(e), messages)
    except BaseException:  # anything else (a bug, a worker being stopped): the file closed, readable, resumable
        writer.close()
        raise
    code = 0
    if summ.status == "interrupted":
        writer.set_attrs(status="interrupted", interrupted_at=m.t)
        code = 130 if sim._stop_signal == signal.SIGINT else 143
    else:
        writer.set_attrs(status="completed")
    outcomes = writer.write_events(cfg)  # from every record in the file, a resumed run's earlier ones included
    writer.close()
    messages.append(
        f"{summ.status}: t = {m.t:.4g} s, {summ.steps} steps, {summ.records} records, wall {summ.wall:.1f} s "
        f"(first step incl. compile {summ.compile_wall:.1f} s), {summ.rate / 1e6:.3f} M particle-steps/s -> {out}")
    if outcomes is not None:
        messages.append(f"outcomes: {outcomes.summary()}")
    return RunResult(str(out), summ.status, code, m.t, writer.n, summ, outcomes, messages=messages)
