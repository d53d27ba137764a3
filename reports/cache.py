"""Content-addressed cache of study results (``<build folder>/cache/<key>.json``).

The key of a study is the sha256 of its key (``ch3/examples``), the canonical JSON of its
settings, the source text of every ``.py`` file under ``derive/``, ``numeric/``,
``reports/studies/`` (and ``reports/study.py``, whose :func:`~reports.study.jsonable` shapes the
results, and ``reports/content.py``, which shapes their sections), the tuning-rule data
``numeric/rules/*.toml``, the versions of python, numpy, scipy, sympy, control and matplotlib,
and the entry format (:data:`FORMAT`).  Any change to any of them recomputes the study.

An entry is ``{"key": <its key>, "payload": ..., "sha256": <sha256 of key, NUL, canonical
payload>}``: it is bound to its key, so another key's well-formed entry copied over it is a
mismatch.  :meth:`Cache.load` returns a payload only when every check passes; otherwise the entry
is treated as absent (the caller recomputes and :meth:`Cache.store` overwrites it) and one
warning line says why:

- the path is not a regular file (a folder, FIFO, socket, device or symlink: never opened, never
  followed, see :func:`derive.codegen.read_regular_file`), larger than :data:`MAX_ENTRY_BYTES`
  (256 MiB; the largest study entry is ~3 MB), or cannot be read;
- the text is not JSON, or not an object with exactly ``key``/``payload``/``sha256``;
- the stored key or the hash does not match;
- the caller's ``check(payload)`` (the payload's shape: :func:`reports.pipeline.payload_problem`
  for studies) rejects it.

Reading an entry does not re-encode it: an entry with exactly the layout :meth:`Cache.store`
writes has its hash checked on the payload's bytes as stored (the canonical text the hash was
computed on) and is decoded once; anything else (hand-edited, another layout) goes through the
full check above, which re-encodes the decoded payload canonically and says what is wrong.
:meth:`Cache.probe` checks an entry that way without decoding it (the warm build's "is it still
the entry the report was built from?").

A missing entry is a silent miss.  A cache that cannot be written (read-only, full, a file in
the way) costs one warning and the caching: the build still succeeds.  Writes are atomic (a
temporary file in the same folder, then :func:`os.replace`), so a crash never leaves half an
entry.  Per build at most one warning per entry path, one per kind of read error (an unreadable
folder fails every entry alike) and one for all write failures.

We hash and store ourselves (no joblib/diskcache): the key must cover source text and library
versions explicitly, and the entry must be plain JSON that the report can diff and inspect.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import platform
import re
import sys
import tempfile
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

from derive.codegen import SpecialFileError, read_regular_file

ROOT = Path(__file__).resolve().parent.parent

#: Folders whose ``.py`` files enter every study's key, the ``reports`` modules the studies
#: import (``tests/test_cache_robust.py`` checks the list is complete), and the data files.
SOURCE_DIRS = ("derive", "numeric", "reports/studies")
SOURCE_FILES = ("reports/study.py", "reports/content.py", "reports/kit.py",
                "reports/cips_loops.py", "reports/claims.py")
SOURCE_GLOBS = ("numeric/rules/*.toml", "derive/data/*.toml")

LIBRARIES = ("numpy", "scipy", "sympy", "control", "matplotlib")

#: Entry format, part of every key (entries of an older format are never looked at).
FORMAT = 2
#: Entries larger than this are not read (the largest study result is ~3 MB).
MAX_ENTRY_BYTES = 256 << 20


def canonical_json(obj: Any) -> str:
    """Sorted keys, no whitespace, no NaN/inf (they must have been made JSON values first)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                      allow_nan=False)


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def library_versions() -> dict[str, str]:
    """Versions of python and of the numerical libraries (from the installed metadata)."""
    out = {"python": platform.python_version()}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def source_files(root: str | Path = ROOT) -> list[Path]:
    """The files whose text enters every study key, sorted by their path relative to ``root``."""
    root = Path(root)
    found: set[Path] = set()
    for d in SOURCE_DIRS:
        found.update(p for p in (root / d).rglob("*.py") if "__pycache__" not in p.parts)
    for f in SOURCE_FILES:
        if (root / f).is_file():
            found.add(root / f)
    for g in SOURCE_GLOBS:
        found.update(root.glob(g))
    return sorted(found, key=lambda p: p.relative_to(root).as_posix())


def source_digest(root: str | Path = ROOT) -> str:
    """sha256 over (relative path, sha256 of content) of :func:`source_files`."""
    root = Path(root)
    h = hashlib.sha256()
    for p in source_files(root):
        h.update(p.relative_to(root).as_posix().encode("utf-8") + b"\0")
        h.update(hashlib.sha256(p.read_bytes()).hexdigest().encode("ascii") + b"\n")
    return h.hexdigest()


def study_key(name: str, settings: dict, sources: str, versions: dict[str, str]) -> str:
    """The cache key of one study: ``name`` (``ch3/examples``), its settings, the source digest
    (:func:`source_digest`) and the library versions (:func:`library_versions`)."""
    from reports.study import jsonable  # numpy: not needed when the settings are JSON already

    return study_key_json(name, jsonable(settings), sources, versions)


def study_key_json(name: str, settings: dict, sources: str, versions: dict[str, str]) -> str:
    """:func:`study_key` of settings that are JSON values already (``jsonable(settings)``)."""
    return sha256_text(canonical_json({
        "format": FORMAT,
        "study": name,
        "settings": settings,
        "sources": sources,
        "versions": versions,
    }))


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and :func:`os.replace`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def entry_hash(key: str, payload_text: str) -> str:
    """The ``sha256`` field of an entry: binds the canonical payload text to its key."""
    return sha256_text(key + "\0" + payload_text)


#: The end of an entry as :meth:`Cache.store` writes it: the hash field, ``}`` and a newline.
_ENTRY_TAIL = re.compile(rb',"sha256":"([0-9a-f]{64})"\}\n\Z')
_TAIL_BYTES = 78


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON value")  # NaN/Infinity: canonical_json refuses them


def _stored_payload(key: str, data: bytes) -> tuple[bytes, str] | None:
    """``(payload bytes, entry hash)`` when ``data`` has exactly the layout :meth:`Cache.store`
    writes for ``key`` and the hash matches the payload bytes as stored; else ``None`` (the
    full check then decides, and says why)."""
    prefix = ('{"key":' + json.dumps(key) + ',"payload":').encode("utf-8")
    if len(data) <= len(prefix) + _TAIL_BYTES or not data.startswith(prefix):
        return None
    m = _ENTRY_TAIL.match(data, len(data) - _TAIL_BYTES)
    if m is None:
        return None
    text = data[len(prefix):len(data) - _TAIL_BYTES]
    digest = hashlib.sha256(key.encode("utf-8") + b"\0" + text).hexdigest()
    return (text, digest) if digest == m.group(1).decode("ascii") else None


def _reason(exc: OSError) -> str:
    text = exc.strerror or str(exc) or type(exc).__name__
    return text[:1].lower() + text[1:]


class Warnings:
    """One line per distinct problem (``tag``), to ``emit`` (default: stderr).  Shared by the
    caches of one build so that one problem gives one line."""

    def __init__(self, emit: Callable[[str], None] | None = None):
        self.emit = emit or (lambda line: sys.stderr.write(line + "\n"))
        self.tags: set[str] = set()
        self.messages: list[str] = []

    def __call__(self, tag: str, message: str) -> None:
        if tag in self.tags:
            return
        self.tags.add(tag)
        self.messages.append(message)
        self.emit(f"pidkit: warning: {message}")


class Cache:
    """Verified JSON entries under ``directory``; ``read=False`` ignores existing entries
    (``pidkit build --no-cache``) but still writes fresh ones.  ``warn``: a :class:`Warnings`
    (shared between caches of one build)."""

    def __init__(self, directory: str | Path, read: bool = True, warn: Warnings | None = None):
        self.directory = Path(directory)
        self.read = read
        self.warn = warn if warn is not None else Warnings()
        self.hits = 0
        self.misses = 0
        self.rejected = 0
        #: key -> entry hash of every entry loaded or stored by this cache (the warm build's
        #: record of which results a report was made from).
        self.hashes: dict[str, str] = {}

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.json"

    def _reject(self, path: Path, why: str) -> None:
        self.rejected += 1
        self.warn(str(path), f"cache entry {path} {why}: ignored, recomputed")

    def load(self, key: str, check: Callable[[Any], str | None] | None = None) -> Any | None:
        """The verified payload for ``key``, or ``None`` (absent, corrupt or mismatching).

        ``check(payload)`` returns ``None`` for an acceptable payload, else why not.
        """
        if not self.read:
            self.misses += 1
            return None
        payload, why = self._verified(key, check)
        if why is not None:
            self.misses += 1
            if why:
                self._reject(self.path(key), why)
            return None
        self.hits += 1
        return payload

    def probe(self, key: str) -> str | None:
        """The entry hash of ``key``'s entry if it is there with the layout :meth:`store`
        writes and a matching hash, else ``None``; nothing decoded, counted or warned (what
        :meth:`load` would do with the entry is left to it)."""
        if not self.read:
            return None
        try:
            data = read_regular_file(self.path(key), MAX_ENTRY_BYTES)
        except OSError:
            return None
        found = _stored_payload(key, data)
        return None if found is None else found[1]

    def _verified(self, key: str, check) -> tuple[Any, str | None]:
        """``(payload, None)``, or ``(None, reason)`` (``""``: simply absent)."""
        path = self.path(key)
        try:
            data = read_regular_file(path, MAX_ENTRY_BYTES)
        except FileNotFoundError:
            return None, ""
        except SpecialFileError as exc:
            return None, f"is {exc.strerror}"
        except OSError as exc:
            if exc.errno == errno.ENOTDIR:
                self._not_a_folder()
                return None, ""
            # one line per kind of failure: an unreadable folder fails every entry alike
            self.rejected += 1
            self.warn(f"read:{exc.errno}", f"cache entry {path} cannot be read "
                      f"({_reason(exc)}): ignored, recomputed")
            return None, ""
        stored = _stored_payload(key, data)
        if stored is not None:
            try:
                payload = json.loads(stored[0], parse_constant=_no_constant)
            except ValueError:
                pass  # the full check says why
            else:
                problem = check(payload) if check is not None else None
                if problem is not None:
                    return None, f"has an invalid payload ({problem})"
                self.hashes[key] = stored[1]
                return payload, None
        try:
            entry = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            return None, "is not valid JSON"
        if not isinstance(entry, dict) or set(entry) != {"key", "payload", "sha256"}:
            return None, "is not a cache entry"
        if entry["key"] != key:
            return None, "belongs to another key"
        try:
            text = canonical_json(entry["payload"])
        except ValueError:
            return None, "is not a cache entry"
        if entry["sha256"] != entry_hash(key, text):
            return None, "does not match its hash"
        problem = check(entry["payload"]) if check is not None else None
        if problem is not None:
            return None, f"has an invalid payload ({problem})"
        self.hashes[key] = entry["sha256"]
        return entry["payload"], None

    def store(self, key: str, payload: Any) -> bool:
        """Write the entry for ``key``; on failure one warning and ``False`` (nothing raised)."""
        text = canonical_json(payload)
        digest = entry_hash(key, text)
        entry = ('{"key":' + json.dumps(key) + ',"payload":' + text + ',"sha256":"' + digest
                 + '"}\n')
        path = self.path(key)
        if len(entry.encode("utf-8")) > MAX_ENTRY_BYTES:
            self.warn(str(path), f"cache entry {path} would exceed {MAX_ENTRY_BYTES} "
                      "bytes: not cached")
            return False
        try:
            atomic_write_text(path, entry)
            self.hashes[key] = digest
            return True
        except OSError as exc:
            if {str(path), "folder"} & self.warn.tags:  # already said why
                pass
            elif self.directory.exists() and not self.directory.is_dir():
                self._not_a_folder()
            else:
                self.warn("store", f"cannot write the cache {self.directory}: {_reason(exc)} "
                          "(fresh results are not cached)")
            return False

    def _not_a_folder(self) -> None:
        self.warn("folder", f"cache folder {self.directory} is not a folder: nothing is cached")
