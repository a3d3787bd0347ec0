"""``mocapdmp fetch-cmu``: real data for users, from the CMU Graphics Lab Motion Capture Database.

Files live at ``BASE/subjects/<subject>/<subject>.asf`` and
``BASE/subjects/<subject>/<subject>_<trial>.amc`` (two-digit numbers). Each
is downloaded with retries and backoff, checked against its announced
length, written atomically, and recorded in ``manifest.json`` with its
size and SHA-256, so a second run skips what is already complete.
"""

from __future__ import annotations

import hashlib
import http.client
import json
import time
import urllib.error
import urllib.request
from collections.abc import Callable
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

from .. import __version__
from ..core.errors import DownloadError
from ..io.atomic import atomic_write_bytes, atomic_write_text
from .cmu import parse_ranges

TERMS = (
    "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu): free for research use and may be "
    "included in products, but the data itself may not be resold."
)
ACKNOWLEDGEMENT = (
    "Publications should acknowledge: \"The data used in this project was obtained from mocap.cs.cmu.edu. "
    "The database was created with funding from NSF EIA-0196217.\""
)
PROBE_MISSES = 3
"""With no --trials, trials are tried from 1 until this many in a row are not found."""


class NotFound(Exception):
    """The server answered 404."""


@dataclass
class FetchResult:
    folder: Path
    manifest: Path
    downloaded: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _get(url: str, timeout: float) -> bytes:
    request = urllib.request.Request(url, headers={"User-Agent": f"mocapdmp/{__version__}"})
    try:
        with urllib.request.urlopen(request, timeout=timeout) as response:
            data = response.read()
            expected = response.headers.get("Content-Length")
    except urllib.error.HTTPError as exc:
        if exc.code == 404:
            raise NotFound(url) from None
        raise
    if expected is not None and int(expected) != len(data):
        raise http.client.IncompleteRead(data, int(expected) - len(data))
    return data


def download(
    url: str, *, retries: int = 4, timeout: float = 30.0, backoff: float = 0.5, sleep: Callable[[float], None] = time.sleep
) -> bytes:
    """The bytes at ``url``: retried with exponential backoff on errors and cut connections; 404 is final."""
    last: Exception | None = None
    for attempt in range(retries + 1):
        try:
            return _get(url, timeout)
        except NotFound:
            raise
        except (OSError, http.client.HTTPException) as exc:  # URLError, timeouts, resets, IncompleteRead
            last = exc
            if attempt < retries:
                sleep(backoff * 2**attempt)
    raise DownloadError(f"{url}: failed after {retries + 1} tries ({type(last).__name__}: {last})")


def fetch_cmu(
    subject: int,
    *,
    trials: str | None = None,
    out: str | PathLike[str] = "cmu",
    base_url: str = "http://mocap.cs.cmu.edu",
    retries: int = 4,
    timeout: float = 30.0,
    backoff: float = 0.5,
    progress: Callable[[str], None] | None = None,
    sleep: Callable[[float], None] = time.sleep,
) -> FetchResult:
    """Download a subject's skeleton and trials into ``out/<subject>/`` (see the module docstring).

    Raises
    ------
    DownloadError
        A file failed after its retries, or requested trials do not exist.
    """
    say = progress or (lambda _m: None)
    folder = Path(out) / f"{subject:02d}"
    folder.mkdir(parents=True, exist_ok=True)
    manifest_path = folder / "manifest.json"
    manifest: dict[str, dict[str, object]] = {}
    if manifest_path.exists():
        try:
            manifest = json.loads(manifest_path.read_text())["files"]
        except (ValueError, KeyError):
            manifest = {}
    result = FetchResult(folder=folder, manifest=manifest_path)
    base = base_url.rstrip("/")

    def complete(name: str) -> bool:
        entry = manifest.get(name)
        path = folder / name
        if not entry or not path.exists():
            return False
        data = path.read_bytes()
        return len(data) == entry.get("size") and _sha256(data) == entry.get("sha256")

    def get(name: str) -> bool:
        if complete(name):
            result.skipped.append(name)
            return True
        url = f"{base}/subjects/{subject:02d}/{name}"
        try:
            data = download(url, retries=retries, timeout=timeout, backoff=backoff, sleep=sleep)
        except NotFound:
            return False
        atomic_write_bytes(folder / name, data, force=True)
        manifest[name] = {"size": len(data), "sha256": _sha256(data), "url": url}
        atomic_write_text(manifest_path, json.dumps({"subject": subject, "files": manifest}, indent=2), force=True)
        result.downloaded.append(name)
        say(f"downloaded {name} ({len(data):,} bytes)")
        return True

    if not get(f"{subject:02d}.asf"):
        raise DownloadError(f"{base}/subjects/{subject:02d}/{subject:02d}.asf: not found (is {subject} a CMU subject?)")
    if trials:
        for trial in parse_ranges(trials):
            name = f"{subject:02d}_{trial:02d}.amc"
            if not get(name):
                result.missing.append(name)
        if result.missing:
            raise DownloadError(f"not on the server: {', '.join(result.missing)} (the others were downloaded)")
    else:
        trial, misses = 1, 0
        while misses < PROBE_MISSES:
            if get(f"{subject:02d}_{trial:02d}.amc"):
                misses = 0
            else:
                misses += 1
            trial += 1
    return result
