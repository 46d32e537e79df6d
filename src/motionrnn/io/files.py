"""File helpers shared by the readers and writers."""

from __future__ import annotations

import gzip
import os
import tempfile
import zlib
from contextlib import contextmanager
from pathlib import Path

from motionrnn.errors import DataFormatError, UserError


def read_text(path: str | Path) -> str:
    """The text of a file, transparently gunzipped when its name ends in .gz, without a UTF-8
    byte-order mark (Windows tools write one); a missing, unreadable or blank file is a
    DataFormatError."""
    path = Path(path)
    if not path.is_file():
        raise DataFormatError(path, "no such file")
    try:
        if path.suffix == ".gz":
            with gzip.open(path, "rt", encoding="utf-8-sig") as f:
                text = f.read()
        else:
            text = path.read_text(encoding="utf-8-sig")
    except (OSError, EOFError, zlib.error, UnicodeDecodeError) as exc:  # zlib: a corrupt deflate stream
        raise DataFormatError(path, f"cannot be read ({exc})") from exc
    if not text.strip():
        raise DataFormatError(path, "empty file")
    return text


def check_output(path: str | Path, suffixes: tuple[str, ...], inputs: tuple[str | Path, ...] = ()) -> Path:
    """The output path of a command, checked before any work is done: its suffix; that it is
    neither a folder nor one of ``inputs`` (also through another path or a link); and that its
    nearest existing folder is a folder we may write in (atomic_output creates the rest)."""
    out = Path(path)
    if out.suffix.lower() not in suffixes:
        raise UserError(f"{out}: the output must end in {' or '.join(suffixes)}")
    if out.is_dir():
        raise UserError(f"{out}: is a folder; give the name of the file to write")
    for source in inputs:
        if out.exists() and Path(source).exists() and os.path.samefile(out, source):
            raise UserError(f"{out}: is the input {source}; writing it would replace the input")
    folder = out.parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise UserError(f"{out}: {folder} is a file, not a folder")
    try:
        # Permission bits do not tell (root, read-only mounts): try to create a file there.
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise UserError(f"{out}: cannot write in folder {folder} ({exc.strerror})") from None
    return out


@contextmanager
def atomic_output(path: str | Path):
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on error it is
    removed, so that readers never see a half-written file."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=path.parent)
    except OSError as exc:
        raise UserError(f"{path}: cannot be written ({exc.strerror})") from None
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file the usual permissions
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> None:
    """Write a text file atomically (see atomic_output)."""
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
