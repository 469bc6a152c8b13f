"""A run folder that only ever appears complete.

Everything is written into a hidden sibling `.NAME.XXXX.partial`; `finish` writes summary.json last and renames
the folder into place in one step. A run that raises is renamed into place too, with a FAILED file that says why
and no summary.json; a bad input found before anything was written (UserError) leaves nothing; a process killed
mid-run leaves only the hidden partial folder. So: summary.json present = finished, FAILED present = failed, nothing at the path = never finished.
Scratch files (`scratch_path`: what a run spools while it goes) live in the partial folder too; finishing or
failing the folder removes them, so a folder in place holds results only.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from pathlib import Path
from types import TracebackType
from typing import Any, Iterable

from cosim.errors import UserError

SUMMARY = "summary.json"
FAILED = "FAILED"
SCRATCH_SUFFIX = ".spool"


def default_path(label: str, root: Path = Path("runs")) -> Path:
    """runs/<UTC timestamp>-<label>, with a counter when two runs start in the same second."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    path = root / f"{stamp}-{label}"
    counter = 1
    while path.exists():
        counter += 1
        path = root / f"{stamp}-{label}-{counter}"
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def scratch_path(folder: Path, name: str) -> Path:
    """A working file of a run in its (partial) folder, removed when the folder is finished or failed."""
    return Path(folder) / f".{name}{SCRATCH_SUFFIX}"


def write_atomic(path: Path, data: bytes | str | Iterable[str]) -> None:
    """Write a file through a temporary file in the same folder and os.replace; `data` may be the text in
    pieces (an iterable of str, written as they come)."""
    if isinstance(data, (bytes, str)):
        data = [data]
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as out:
            for piece in data:
                out.write(piece.encode() if isinstance(piece, str) else piece)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; results are ordinary files
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def check_path(path: Path, option: str = "--out") -> None:
    """A path the user named that the OS and LCM can take: UTF-8 (LCM's log writer needs it), not too long."""
    try:
        str(path).encode()
    except UnicodeEncodeError:
        raise UserError(f"{option} must be a UTF-8 path (got {str(path)!r})") from None
    try:
        Path(path).exists()  # raises for what the OS refuses to look up (a name over 255 bytes)
    except OSError as err:
        raise UserError(f"{option} {str(path)!r} cannot be used ({err.strerror})") from None


def check_output(path: Path, option: str = "--out") -> None:
    """A file the user named can be written: not a folder or a device (the rename would replace it), in a folder
    that exists; a UserError naming `option` and the path otherwise."""
    path = Path(path)
    check_path(path, option)
    if path.exists() and not path.is_file():
        raise UserError(f"{option} must be a regular file to write (got {str(path)!r}, which exists and is not one)")
    if not path.parent.is_dir():
        raise UserError(f"{option} folder {path.parent} does not exist (got {str(path)!r})")


def write_output(path: Path, data: bytes | str | Iterable[str], option: str = "--out") -> None:
    """write_atomic onto a file the user named (check_output); a place that cannot be written is a UserError."""
    path = Path(path)
    check_output(path, option)
    try:
        write_atomic(path, data)
    except OSError as err:
        raise UserError(f"{option} {str(path)!r} cannot be written ({err.strerror})") from None


def to_json(obj: Any) -> str:
    return json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n"


class RunFolder:
    """Build a run folder at `final`; use as a context manager so a failure marks it failed."""

    def __init__(self, final: Path) -> None:
        final = Path(final)
        check_path(final)
        if final.exists():
            raise UserError(f"--out {final} already exists; choose a new folder")
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            self.path = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".partial", dir=final.parent))
            os.chmod(self.path, 0o777 & ~_umask())
        except OSError as err:
            raise UserError(f"--out {final}: cannot create the run folder ({err.strerror})") from None
        self.final = final
        self.done = False

    def file(self, name: str) -> Path:
        return self.path / name

    def write_text(self, name: str, text: str | Iterable[str]) -> Path:
        """Write a file atomically; `text` may come in pieces (an iterable of str)."""
        write_atomic(self.file(name), text)
        return self.file(name)

    def write_json(self, name: str, obj: Any) -> Path:
        return self.write_text(name, to_json(obj))

    def _move_into_place(self) -> Path:
        for scratch in self.path.glob(f".*{SCRATCH_SUFFIX}"):
            scratch.unlink()
        if self.final.exists():
            raise UserError(f"--out {self.final} appeared while the run was going; the run stays in {self.path}")
        os.rename(self.path, self.final)
        self.done = True
        return self.final

    def finish(self, summary: dict[str, Any]) -> Path:
        """Write summary.json (the 'finished' mark) and move the folder into place."""
        self.write_json(SUMMARY, summary)
        return self._move_into_place()

    def fail(self, reason: str) -> Path:
        """Mark the run failed (FAILED holds the reason) and move the folder into place."""
        self.write_text(FAILED, reason.rstrip("\n") + "\n")
        return self._move_into_place()

    def __enter__(self) -> "RunFolder":
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None,
                 _tb: TracebackType | None) -> None:
        if err is None or self.done:
            return
        if isinstance(err, UserError) and not any(self.path.iterdir()):  # bad input before anything ran
            shutil.rmtree(self.path, ignore_errors=True)
        else:
            self.fail("interrupted" if isinstance(err, KeyboardInterrupt) else f"{kind.__name__}: {err}")


def status(path: Path) -> str:
    """'finished', 'failed' or 'incomplete' for a run folder."""
    path = Path(path)
    if (path / SUMMARY).exists():
        return "finished"
    if (path / FAILED).exists():
        return "failed"
    return "incomplete"
