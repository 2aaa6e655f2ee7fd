"""One BLAS thread (olga.blas): set by ``import olga``, whichever is imported first, unless the
user asked for more."""

import json
import os
import subprocess
import sys

import pytest

PROBE = "from olga import blas; import json; print(json.dumps(blas.threads()))"


def _threads(code: str, **env) -> dict:
    environ = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    environ.update(env)
    run = subprocess.run([sys.executable, "-c", f"{code}; {PROBE}"], capture_output=True,
                         text=True, env=environ, timeout=60)
    assert run.returncode == 0, run.stderr
    found = json.loads(run.stdout.strip().splitlines()[-1])
    if not found:
        pytest.skip("numpy here is not linked with OpenBLAS")
    return found


def test_numpy_imported_after_olga_starts_with_one_thread():
    assert set(_threads("import olga, numpy").values()) == {1}


def test_numpy_imported_before_olga_is_told_to_use_one():
    import olga.blas

    # olga/blas.py run on its own, without ``import olga``: numpy's own default
    alone = ("import importlib.util, json, numpy; "
             f"spec = importlib.util.spec_from_file_location('b', {olga.blas.__file__!r}); "
             "b = importlib.util.module_from_spec(spec); spec.loader.exec_module(b); "
             "print(json.dumps(b.threads()))")
    environ = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    run = subprocess.run([sys.executable, "-c", alone], capture_output=True, text=True,
                         env=environ, timeout=60)
    assert run.returncode == 0, run.stderr
    default = json.loads(run.stdout)
    if default and (os.cpu_count() or 1) > 1:
        assert max(default.values()) > 1  # what Olga changes
    assert set(_threads("import numpy; import olga").values()) == {1}


def test_the_users_choice_is_kept():
    assert set(_threads("import numpy, olga", OPENBLAS_NUM_THREADS="2").values()) == {2}
