"""Paths for the fastbsdf tests: FASTBSDF_BIN (the build's tools), the test data
and, when present, ../shared/data. The package itself comes from PYTHONPATH
(ctest sets it to the build's python folder)."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("FASTBSDF_BIN", ROOT / "build" / "bin"))
DATA = ROOT / "tests" / "data"
SHARED = ROOT.parent / "shared" / "data"
MODELS = ROOT / "models"


@pytest.fixture
def tool():
    def path(name):
        p = BIN / name
        if not p.exists():
            pytest.skip(f"{p} not built")
        return str(p)

    return path
