"""Run straight from a checkout too (`python3 -m pytest tests/python`): the module, the binary
and the scenes of the release build beside it, where ctest's environment does not name them."""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
os.environ.setdefault("CASCADE_BINARY", str(ROOT / "build" / "release" / "cascade"))
os.environ.setdefault("CASCADE_SCENES", str(ROOT / "scenes"))
if "PYTHONPATH" not in os.environ and (ROOT / "build" / "release" / "python" / "cascade").is_dir():
    sys.path.insert(0, str(ROOT / "build" / "release" / "python"))
