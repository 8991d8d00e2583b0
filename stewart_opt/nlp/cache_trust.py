"""Whether a compiled library in the cache may be loaded into this process.

Loading a shared library runs its code, so a library is loaded only when its folder, the file
and its manifest (`<library>.sha256`, written when it was built) belong to this user and are not
writable by group or others, and the file's SHA-256 equals the one in the manifest: a folder
shared between users, a file someone else put there, a truncated or changed file is refused,
as ssh refuses keys with loose permissions. Each check returns None or the one-line reason.
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
from pathlib import Path

#: Suffix of a library's manifest: its SHA-256 in hex, one line.
MANIFEST_SUFFIX = ".sha256"
#: Mode of a cache folder this toolbox creates (only its owner may enter, list or write it).
FOLDER_MODE = 0o700
#: Permission bits that let someone other than the owner replace a file or a folder's entries.
_LOOSE = stat.S_IWGRP | stat.S_IWOTH


def manifest_of(library: Path) -> Path:
    return library.with_name(library.name + MANIFEST_SUFFIX)


def _uid() -> int | None:
    return os.geteuid() if hasattr(os, "geteuid") else None  # no uids on Windows


def _ownership(path: Path, status: os.stat_result) -> str | None:
    uid = _uid()
    if uid is not None and status.st_uid != uid:
        return f"{path} is owned by uid {status.st_uid}, not by this user (uid {uid})"
    if status.st_mode & _LOOSE:
        return f"{path} is writable by group or others (mode {stat.S_IMODE(status.st_mode):#o})"
    return None


def folder_problem(folder: Path) -> str | None:
    """Why libraries in `folder` may not be loaded (None: it is private, or does not exist yet)."""
    if not folder.exists():
        return None
    return _problem(folder, folder.stat, stat.S_ISDIR, "folder")


def _file_problem(path: Path) -> str | None:
    """None for a regular file (not a link) of this user's that only it may write; else why not."""
    return _problem(path, path.lstat, stat.S_ISREG, "regular file")


def _problem(path: Path, status_of, is_kind, kind: str) -> str | None:
    try:
        status = status_of()
    except OSError as error:
        return f"{path}: {error.strerror or type(error).__name__}"
    if not is_kind(status.st_mode):
        return f"{path} is not a {kind}"
    return _ownership(path, status)


def make_private_folder(folder: Path) -> None:
    """Create `folder` (and its parents) if missing, the folder itself with mode 0o700. OSError."""
    if not folder.is_dir():
        folder.mkdir(mode=FOLDER_MODE, parents=True, exist_ok=True)
        os.chmod(folder, FOLDER_MODE)  # mkdir's mode is masked by the umask


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_manifest(library: Path, digest: str) -> None:
    """Record `digest` as `library`'s hash: written under a temporary name beside it (mode 0o600),
    then renamed, so a reader sees the old manifest or the new one, never a part. OSError."""
    manifest = manifest_of(library)
    handle, partial = tempfile.mkstemp(dir=manifest.parent, prefix=".manifest_")
    try:
        with os.fdopen(handle, "w") as file:
            file.write(digest + "\n")
        os.replace(partial, manifest)
    except BaseException:
        Path(partial).unlink(missing_ok=True)
        raise


def _recorded_digest(manifest: Path) -> str | None:
    try:
        with open(manifest, "rb") as file:
            text = file.read(200).decode("ascii", errors="replace").strip()
    except OSError:
        return None
    return text if len(text) == 64 and all(c in "0123456789abcdef" for c in text) else None


def library_problem(library: Path) -> str | None:
    """Why `library` may not be loaded (it exists; its folder was checked), or None when it may:
    the file and its manifest are this user's and private, and its hash is the recorded one."""
    manifest = manifest_of(library)
    if not manifest.exists():
        return f"{library} has no manifest ({manifest.name}) recording its hash at its build"
    problem = _file_problem(library) or _file_problem(manifest)
    if problem:
        return problem
    recorded = _recorded_digest(manifest)
    if recorded is None:
        return f"{manifest} does not hold a SHA-256"
    if sha256_of(library) != recorded:
        return f"{library} changed since its build (its SHA-256 is not the one in {manifest.name})"
    return None
