"""Where the repository, its build tree and the tools of the Python environment are."""

from __future__ import annotations

import os
from pathlib import Path

import lcm

REPO = Path(__file__).resolve().parent.parent
BUILD = Path(os.environ.get("GAPFINDER_BUILD", REPO / "build"))
# The PyPI lcm wheel puts bin/, lib/, include/ and share/java/ next to the lcm package.
LCM_PREFIX = Path(lcm.__file__).resolve().parent.parent
LCM_BIN = LCM_PREFIX / "bin"
TYPES_JAR = BUILD / "lcm" / "gapfinder_types.jar"


def lcm_tool(name: str) -> Path:
    """The real lcm-* binary (the venv's console-script wrappers do not pass signals on)."""
    return LCM_BIN / name


def built(relative: str) -> Path:
    """A file of the CMake build tree; a clear message when the build has not made it."""
    from cosim.errors import UserError

    path = BUILD / relative
    if not path.exists():
        raise UserError(f"{path} does not exist: run ./setup.sh to build it")
    return path
