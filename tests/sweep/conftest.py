"""Makes ``sweep_toyjobs`` importable as a top-level module, by name, in every process.

Backends pickle job functions by reference, so the workers must import the helper module
themselves: spawned process-pool workers start with the driver's ``sys.path`` (which gets
this folder here, whatever pytest's import mode), and ray workers get ``PYTHONPATH`` from
the environment the ray test starts its runtime in (see ``test_sweep_ray.py``).
"""

import sys
from pathlib import Path

import pytest

HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import sweep_toyjobs  # noqa: E402


@pytest.fixture
def make_spec():
    return sweep_toyjobs.make_spec
