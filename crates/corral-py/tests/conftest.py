import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def corral_bin():
    """The `corral` CLI built from this checkout (CORRAL_BIN, else target/{release,debug}/corral), or skip."""
    cand = [os.environ.get("CORRAL_BIN"), REPO / "target/release/corral", REPO / "target/debug/corral"]
    for c in cand:
        if c and pathlib.Path(c).is_file() and os.access(c, os.X_OK):
            return str(c)
    found = shutil.which("corral")
    if found:
        return found
    pytest.skip("no corral CLI binary to compare with (set CORRAL_BIN)")
