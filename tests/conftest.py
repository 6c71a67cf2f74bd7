import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if os.environ.get("PYTEST_XDIST_WORKER"):
    # `make test` runs the tests in one worker process per core (pytest-xdist): one numba thread each, so that the
    # workers do not oversubscribe the cores (a test that compares thread counts sets them in its subprocesses)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
