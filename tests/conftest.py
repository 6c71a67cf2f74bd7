import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if os.environ.get("PYTEST_XDIST_WORKER"):
    # `make test` runs the tests in one worker process per core (pytest-xdist): one numba thread each, so that the
    # workers do not oversubscribe the cores (a test that compares thread counts sets them in its subprocesses)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")


# The slowest tests of each tier (their durations on the 2-core CI machine, `--durations` of `make test` and
# `make test-long`, December 2026), started first: with one worker per core the tier then ends on short tests
# instead of one worker finishing a two-minute test while the other idles.
SLOWEST = (
    "tests/test_3d.py::test_still_tank_3d_keeps_hydrostatic_pressure",
    "tests/test_channel.py::test_uniform_approach_flow_without_timbers",
    "tests/test_bench.py::test_bench_paper_cases_runs_only_when_named_and_counts_outcomes",
    "tests/test_channel3d.py::test_a_round_pier_takes_less_drag_than_a_square_one",
    "tests/test_bench.py::test_bench_smoke_writes_complete_finite_results",
    "tests/test_bench.py::test_bench_work_precision3d_smoke_holds_the_still_tank_and_the_uniform_flow",
    "tests/test_channel3d.py::test_a_log_released_across_a_sheared_stream_turns_towards_the_flow_direction",
    "tests/test_channel3d.py::test_a_3d_ensemble_draws_the_log_across_and_every_member_is_held",
    "tests/test_3d_timbers.py::test_round_log_released_on_the_floor_rises_and_floats",
    "tests/test_stabilizers_3d.py::test_still_tank_3d_stays_hydrostatic_with_each_stabilizer",
    "tests/test_channel3d.py::test_a_3d_channel_run_resumed_from_its_checkpoint_ends_bit_for_bit",
    "tests/test_probes_2d.py::test_2d_probes_read_the_still_tank_and_a_resumed_run_writes_the_same_series",
    "tests/test_ensemble.py::test_sigint_stops_the_ensemble_and_keeps_finished_members",
    "tests/test_reliability.py::test_a_file_size_limit_stops_the_run_cleanly_and_resume_finishes_it",
    "tests/test_channel3d.py::test_3d_approach_flow_holds_manning_uniform_flow",
    "tests/test_reliability.py::test_a_splash_over_a_wall_top_is_removed_and_counted_and_the_run_completes",
    "tests/test_events.py::test_run_writes_the_outcomes_and_a_resumed_run_recomputes_them",
    "tests/test_cli.py::test_resume_matches_an_uninterrupted_run_with_inflow_and_outflow",
    "tests/test_stabilizers.py::test_extrapolated_surface_pressure_removes_the_dirichlet_offset_in_the_still_tank",
    "tests/test_channel3d.py::test_side_walls_slow_the_water_beside_them_and_the_eddy_viscosity_spreads_it_across",
    "tests/test_solver.py::test_one_and_two_threads_give_the_same_run_bit_for_bit",
    "tests/test_sps.py::test_still_tank_3d_keeps_hydrostatic_pressure_with_sps",
    "tests/test_ensemble.py::test_an_external_scheduler_runs_the_same_command",
    "tests/test_supply.py::test_3d_supplied_log_is_released_afloat_with_its_drawn_heading_and_stays_afloat",
    "tests/test_3d_timbers.py::test_a_trap_rule_holds_a_3d_timber_from_its_time_and_it_falls_freely_before",
)


def pytest_collection_modifyitems(config, items):
    """Order only: the :data:`SLOWEST` first, in that order, then the rest as collected."""
    rank = {}
    for it in items:
        for k, prefix in enumerate(SLOWEST):
            if it.nodeid.startswith(prefix):
                rank[it.nodeid] = k
                break
    items.sort(key=lambda it: rank.get(it.nodeid, len(SLOWEST)))
