"""Reading a user's input file (TOML or CSV) safely: one function for every reader.

``read_text`` checks and reads; ``read_toml`` adds the nesting check and parses.  The CSV
readers (profiles, spectra, measurements) parse the checked text themselves, each with its
own header rules.

A file that a user names is data and may come from anywhere, so before it is parsed:

- it must be a regular file (not a folder, a device such as ``/dev/zero``, a FIFO or a
  socket; a symbolic link counts as what it points to);
- it must not exceed a size (``MAX_TOML_BYTES`` = 1 MiB for TOML, ``MAX_CSV_BYTES`` = 64 MiB for
  CSV tables; at most that many bytes are ever read, also from a file that grows);
- it must be UTF-8 text;
- a TOML file must not nest arrays and inline tables deeper than ``MAX_DEPTH`` = 32 (Python's
  TOML parser recurses on them and would fail with a ``RecursionError``).

Every refusal is an :class:`InputFileError` whose message names the file, what was found and
what is allowed; nothing is parsed (or executed: TOML and CSV are data) before the checks.
"""

from __future__ import annotations

import os
import stat
import tomllib
from pathlib import Path

MAX_TOML_BYTES = 1 << 20
MAX_CSV_BYTES = 64 << 20
MAX_DEPTH = 32


class InputFileError(ValueError):
    """An input file that cannot be read as what it should be; the message names it."""


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def read_text(path: str | Path, what: str, max_bytes: int) -> str:
    """The text of ``path`` (UTF-8) after the checks of the module docstring; ``what``
    names the kind of file in messages ("scenario", "parameter file", ...)."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputFileError(f"{path}: cannot read the {what}: no such file") from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read the {what}: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputFileError(f"{path}: {_kind(st.st_mode)}, not a regular file; a {what} is "
                             "a text file")
    if st.st_size > max_bytes:
        raise InputFileError(f"{path}: {st.st_size} bytes; a {what} is at most {max_bytes} "
                             "bytes")
    try:
        with open(path, "rb") as f:
            raw = f.read(max_bytes + 1)
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read the {what}: {exc.strerror}") from None
    if len(raw) > max_bytes:
        raise InputFileError(f"{path}: more than {max_bytes} bytes; a {what} is at most "
                             f"{max_bytes} bytes")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"{path}: not a UTF-8 text file (byte {exc.start}); a {what} is "
                             "text") from None


def nesting_depth(text: str) -> int:
    """The deepest nesting of ``[``/``{`` outside strings and comments in TOML text (an
    upper bound: table headers ``[a]`` and ``[[a]]`` count as one or two levels)."""
    depth = deepest = 0
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif c in "\"'":
            quote = c * 3 if text.startswith(c * 3, i) else c
            j = i + len(quote)
            while True:
                k = text.find(quote, j)
                if k < 0:
                    return deepest            # unterminated: the parser will say so
                if c == '"' and _escaped(text, k):
                    j = k + 1
                    continue
                i = k + len(quote)
                break
            continue
        elif c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth = max(0, depth - 1)
        i += 1
    return deepest


def _escaped(text: str, k: int) -> bool:
    slashes = 0
    while k - 1 - slashes >= 0 and text[k - 1 - slashes] == "\\":
        slashes += 1
    return slashes % 2 == 1


def read_toml(path: str | Path, what: str, max_bytes: int = MAX_TOML_BYTES,
              max_depth: int = MAX_DEPTH) -> tuple[dict, str]:
    """``(data, text)`` of a TOML input file, after the checks of the module docstring."""
    text = read_text(path, what, max_bytes)
    depth = nesting_depth(text)
    if depth > max_depth:
        raise InputFileError(f"{path}: arrays or tables nested {depth} deep; a {what} nests "
                             f"at most {max_depth} deep")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise InputFileError(f"{path}: nested too deeply for the TOML parser; a {what} nests "
                             f"at most {max_depth} deep") from None
    big = _integer_beyond_64_bits(data)
    if big is not None:
        digits = str(big[0]) if len(str(big[0])) <= 24 else f"{str(big[0])[:20]}..."
        raise InputFileError(f"{path}: not valid TOML: the integer {digits} at {big[1]} is "
                             "beyond 64 bits (TOML's integers are 64-bit; write a float, "
                             "e.g. 1e30)")
    return data, text


def _integer_beyond_64_bits(value, where: str = "") -> tuple[int, str] | None:
    """The first integer (and its key path) that TOML's 64-bit integers cannot hold, which
    Python's reader accepts (and ``float()`` of which overflows beyond 1e308)."""
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, list):
        items = ((f"[{i}]", v) for i, v in enumerate(value))
    else:
        ok = isinstance(value, bool) or not isinstance(value, int) or -2**63 <= value < 2**63
        return None if ok else (value, where or "the top")
    for key, v in items:
        found = _integer_beyond_64_bits(v, f"{where}.{key}" if where and not str(key)
                                        .startswith("[") else f"{where}{key}")
        if found:
            return found
    return None

