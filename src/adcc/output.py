"""The one writer of output folders (``adcc run``, ``compare``, ``sweep``, ``study residual``).

:func:`replace_folder` puts a new set of files in the place of the old one so that the folder
holds the complete old set or the complete new set, never a mix, even when the writing process
is killed (``kill -9``) at any moment:

1. The new set is written into a new folder beside the target, ``.<name>.adcc-new-<tag>``
   (``<tag>``: a hash of the host name, the process id, a random part).
2. Every file written and every folder of the new set is fsync'd.
3. The entries of the old folder that are not part of the set being replaced (the user's own
   files; a sweep's journal and series) are hard-linked into the new folder (a folder is
   mirrored, its files linked, and fsync'd); where a link cannot be made, the entry is moved
   over just before the swap (and moved back if the swap fails).
4. The swap: on Linux one ``renameat2(RENAME_EXCHANGE)`` exchanges the two folders in one
   atomic step (ext4, xfs, btrfs, tmpfs); the target's parent is then fsync'd. Where the
   system or file system has no exchange, two renames: the old folder to
   ``.<name>.adcc-old-<tag>`` (onto an empty folder made for it), then the new one into place.
5. The old set (now at the sibling name) is removed.

What a reader sees: with the exchange, the target path names a complete folder at every
instant, the old one until the exchange and the new one after it. A reader that opens the
folder once (a folder descriptor, ``os.scandir``, ``chdir``) and reads relative to it sees one
set throughout, even while a swap happens (the old files stay readable until it closes them);
a reader that resolves ``<out>/<file>`` anew for each file can straddle a swap and read one
file of the old set and the next of the new (metrics.json's ``files`` list and the swapped
folder's inode tell). Without the exchange, between the two renames (microseconds) the target
path does not exist: a reader gets ``FileNotFoundError``, never a mix.

Leftovers: a write killed before step 4 leaves its new folder beside the target (the target
untouched); killed between the two renames of the fallback, it leaves the target missing and
the complete old set at its ``-old-`` name; killed in step 5, a partly removed old set at the
``-new-`` name. The next write into the same folder (:func:`recover`, its first step) removes
the sibling folders whose process is gone (the same host; another host's are left alone),
after putting a waiting old set back in place if the target is missing and moving back into
the target the entries that were moved over (step 3) and not swapped in. Only the target's
own ``.<name>.adcc-`` siblings are touched.

After a power loss the same holds on file systems that order a rename after the data fsync'd
before it (ext4 and xfs by default): every file of a set is fsync'd before the swap.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

from adcc.exceptions import ConfigError

#: ``ours(folder)``: the names of the entries of ``folder`` that belong to the set being
#: replaced (they go with the old set), or None if ``folder`` holds no set of this writer
#: (then every entry is carried over, and a leftover folder gives nothing back).
Ours = Callable[[Path], "set[str] | None"]


def replace_folder(
    out: str | Path,
    fill: Callable[[Path], Iterable[str]],
    ours: Ours,
    option: str = "--out",
) -> list[str]:
    """Replace the set of files in ``out`` by the one ``fill`` writes, as a whole (module doc).

    Args:
        out: The output folder (created with its parents if missing; a link to a folder: the
            folder it names).
        fill: Called with a new empty folder; writes the new set there and returns the names of
            the entries it wrote.
        ours: The names of a folder's entries that belong to the set being replaced
            (:data:`Ours`); the others are carried over into the new folder.
        option: The option that named ``out`` (for the error messages).

    Returns:
        The names ``fill`` returned.

    Raises:
        ConfigError: ``out`` cannot hold a set (:func:`check_out_dir`), or holds an entry of
            its own (not ``ours``) under a name the new set has (nothing is changed).
        BaseException: whatever ``fill`` raised; the old folder is untouched, and neither the
            new folder nor the parents this call made are left behind.
    """
    given = Path(out)
    out = Path(os.path.realpath(given))
    check_out_dir(out, option)
    created = _make_parents(out.parent)
    recover(out, ours)
    tmp = _new_sibling(out, "new")
    try:
        _phase("begin", tmp)
        names = list(fill(tmp))
        _phase("written", tmp)
        _sync_tree(tmp)
        keep = _carried(out, ours)
        clash = sorted(set(keep) & set(names))
        if clash:
            raise ConfigError(option, str(given), "a folder whose files named like adcc's "
                              "results are adcc's", hint=f"{clash[0]} is not from adcc: "
                              f"move it away or choose another {option}")  # fmt: skip
        _swap_in(tmp, out, keep)
        return names
    except BaseException:
        _rmtree_quietly(tmp)
        for folder in reversed(created):  # the parents this call made, if still empty
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    finally:
        _rmtree_quietly(tmp)  # after the swap: the old set
        _ACTIVE.discard(tmp.name)
        _phase("cleaned", tmp)


def check_out_dir(out: str | Path, option: str = "--out") -> None:
    """Refuse an output folder that cannot take a set as a whole, before any time is spent.

    The folder is replaced by renames in its parent folder, so that parent (or, if it does
    not exist yet, the nearest existing ancestor) must be a folder where a folder can be
    created, and the output folder cannot be a mount point or hold the current folder.

    Raises:
        ConfigError: ``option`` with what is wrong.
    """
    given = str(out)
    real = Path(os.path.realpath(out))
    if real.exists() and not real.is_dir():
        raise ConfigError(option, given, "a folder (an existing file is in the way)")
    if real.is_dir():
        if os.path.ismount(real):
            raise ConfigError(option, given, "a folder that is not a mount point",
                              hint="the result replaces the folder by a rename; name a folder "
                              "inside it")  # fmt: skip
        cwd = Path(os.path.realpath(os.getcwd()))
        if cwd == real or real in cwd.parents:
            raise ConfigError(option, given, "a folder that does not hold the current folder",
                              hint="the result replaces the folder as a whole")  # fmt: skip
    parent = real.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(option, given, "a folder that can be created and written",
                          hint=f"{parent} is a file")  # fmt: skip
    try:  # the only sure test: make a folder where the new result would be written
        os.rmdir(tempfile.mkdtemp(prefix=".adcc-probe-", dir=parent))
    except OSError as err:
        raise ConfigError(option, given, "a folder that can be created and written",
                          hint=f"{parent}: {err.strerror or err}") from None  # fmt: skip


def static_names(names: Iterable[str], prefixes: Iterable[str] = ()) -> Ours:
    """:data:`Ours` of a writer whose set has fixed names (and names starting with
    ``prefixes``): every folder may hold one."""
    fixed, starts = frozenset(names), tuple(prefixes)

    def ours(folder: Path) -> set[str]:
        if not folder.is_dir():
            return set()
        return {e.name for e in os.scandir(folder) if e.name in fixed or
                (starts and e.name.startswith(starts))}  # fmt: skip

    return ours


def fsync_path(path: str | Path) -> None:
    """fsync a file or a folder (its entries: the names made, renamed or removed in it)."""
    flags = os.O_RDONLY
    if os.path.isdir(path):
        flags |= getattr(os, "O_DIRECTORY", 0)
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _phase(name: str, folder: Path) -> None:
    """Called at each step of :func:`replace_folder` (``begin``, ``written``, ``ready``: the
    new folder complete and fsync'd, ``swapped``, ``cleaned``); nothing here. The tests
    replace it to kill a writer at a chosen step."""


def _sync_tree(root: Path) -> None:
    """fsync every file and folder below ``root`` (links not followed), folders last.

    The files are fsync'd from a few threads at once: the file system commits them together
    (ten figures: about 8 ms instead of 20–40 ms one after the other on this project's ext4).
    """
    files, folders = [], []
    for folder, _dirs, names in os.walk(root, topdown=False):
        files += [p for p in (os.path.join(folder, n) for n in names) if not os.path.islink(p)]
        folders.append(folder)
    if len(files) > 2:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(min(8, len(files))) as pool:
            list(pool.map(fsync_path, files))
    else:
        for path in files:
            fsync_path(path)
    for folder in folders:  # the deepest first
        fsync_path(folder)


def _carried(out: Path, ours: Ours) -> list[str]:
    """The entries of ``out`` that are not part of its set (carried into the new one)."""
    if not out.is_dir():
        return []
    mine = ours(out) or set()
    return sorted(e.name for e in os.scandir(out) if e.name not in mine)


#: Sibling folders this process is writing (a folder of a dead process is stale).
_ACTIVE: set[str] = set()


def _host_tag() -> str:
    import hashlib
    import socket

    return hashlib.sha1(socket.gethostname().encode()).hexdigest()[:8]


def _sibling_pattern(out: Path):
    import re

    return re.compile(rf"^\.{re.escape(out.name)}\.adcc-(new|old)-([0-9a-f]{{8}})-(\d+)-\w+$")


def _new_sibling(out: Path, kind: str) -> Path:
    """A new empty folder beside ``out`` named for this process (mode as ``out``'s)."""
    import secrets
    import stat

    tag = f"{_host_tag()}-{os.getpid()}-{secrets.token_hex(4)}"
    path = out.parent / f".{out.name}.adcc-{kind}-{tag}"
    os.mkdir(path)  # the umask's mode, as a folder made by hand
    _ACTIVE.add(path.name)
    if out.is_dir():
        os.chmod(path, stat.S_IMODE(out.stat().st_mode))
    return path


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; returns those it created (outermost first)."""
    missing = []
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    for path in reversed(missing):
        os.mkdir(path)
    if missing:
        fsync_path(folder)  # the outermost one made is an entry of this existing folder
    return list(reversed(missing))


def _rmtree_quietly(path: Path) -> None:
    if path.exists():
        shutil.rmtree(path, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one atomic step (Linux renameat2 RENAME_EXCHANGE); False if the
    system or the file system cannot."""
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    if rc == 0:
        return True
    import errno

    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(b))


@contextlib.contextmanager
def _ctrl_c_deferred():
    """Hold Ctrl-C (SIGINT) until the block is done: the swap is never left half-way."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught and callable(previous):
            previous(signal.SIGINT, None)  # the default handler raises KeyboardInterrupt


def _swap_in(new: Path, out: Path, keep: list[str]) -> None:
    """Put the folder ``new`` in the place of ``out``, with the entries ``keep`` of the old
    folder in it too; on any failure everything stays or goes back as it was.

    The entries are hard-linked into ``new`` (folders mirrored, their files linked), so they
    never leave ``out`` until it is replaced; where a link cannot be made (another owner's
    file, a file system without links) the entry is moved over just before the swap, and moved
    back if the swap fails.
    """
    linked = [name for name in keep if _link_tree(out / name, new / name)]
    if linked:
        fsync_path(new)
    with _ctrl_c_deferred():
        moved = []
        try:
            for name in keep:
                if name not in linked:
                    os.rename(out / name, new / name)
                    moved.append(name)
            _phase("ready", new)
            if not out.exists():
                os.rename(new, out)
            elif not _exchange(new, out):
                _swap_by_renames(new, out)
            fsync_path(out.parent)
            _phase("swapped", new)
        except BaseException:
            for name in moved:
                with contextlib.suppress(OSError):
                    os.rename(new / name, out / name)
            raise


def _link_tree(src: Path, dst: Path) -> bool:
    """Hard-link ``src`` (a file, a link, or a folder: mirrored, and fsync'd) as ``dst``; False
    (and nothing left at ``dst``) where that cannot be done."""
    try:
        if src.is_dir() and not src.is_symlink():
            os.mkdir(dst)
            for entry in os.scandir(src):
                if not _link_tree(Path(entry.path), dst / entry.name):
                    raise OSError(f"cannot link {entry.path}")
            shutil.copystat(src, dst, follow_symlinks=False)
            fsync_path(dst)
        else:
            os.link(src, dst, follow_symlinks=False)
        return True
    except OSError:
        if dst.is_dir() and not dst.is_symlink():
            shutil.rmtree(dst, ignore_errors=True)
        elif dst.exists() or dst.is_symlink():
            with contextlib.suppress(OSError):
                dst.unlink()
        return False


def _swap_by_renames(new: Path, out: Path) -> None:
    """Where folders cannot be exchanged: the old set waits aside while the new one moves in
    (a kill in between leaves ``out`` missing; :func:`recover` puts the old set back)."""
    old = _new_sibling(out, "old")
    aside = False
    try:
        os.rename(out, old)  # onto the empty folder just made
        aside = True
        _phase("aside", old)
        try:
            os.rename(new, out)
        except BaseException:
            os.rename(old, out)
            aside = False
            raise
    finally:
        if aside or not any(old.iterdir()):  # the old set (now replaced), or still empty
            _rmtree_quietly(old)
        _ACTIVE.discard(old.name)


def recover(out: str | Path, ours: Ours) -> None:
    """Clean the folders beside ``out`` that a killed write left (its process is gone).

    An old set waiting aside (killed between the two renames) goes back in place if ``out``
    is missing; a new folder is removed after the entries it holds that are not ``ours`` (the
    carried ones, moved over just before the kill) are moved back into ``out``.
    """
    out = Path(os.path.realpath(out))
    if not out.parent.is_dir():
        return
    pattern = _sibling_pattern(out)
    stale = []
    for path in out.parent.iterdir():
        match = pattern.match(path.name)
        if match and path.is_dir() and not _alive(match, path.name):
            stale.append((match.group(1), path))
    for kind, path in sorted(stale, key=lambda item: item[0] != "old"):
        if kind == "old" and not out.exists():
            os.rename(path, out)
            continue
        mine = ours(path)
        if mine is not None and out.is_dir():
            for entry in path.iterdir():
                if entry.name not in mine and not (out / entry.name).exists():
                    os.rename(entry, out / entry.name)
        _rmtree_quietly(path)


def _alive(match, name: str) -> bool:
    """True if the process that made a sibling folder may still be writing it."""
    if match.group(2) != _host_tag():
        return True  # another machine's (a shared file system): not ours to judge
    pid = int(match.group(3))
    if pid == os.getpid():
        return name in _ACTIVE
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
