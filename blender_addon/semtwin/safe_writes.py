"""Files written so that an interrupted run never leaves a half-written one (docs/reliability.md,
"Writes that survive an interruption").

- replace_atomically(path, data): a file written whole (a set-up, a JSON summary, a truth table):
  written beside it under a temporary name, flushed to the disk, then renamed over it. A reader,
  or a run killed half-way, sees the old file or the new one.
- RowFile(path, header): a file that grows by lines while a run goes on (track.csv, control.csv).
  The lines go to <path>.partial, each in whole writes as soon as it is made; close() renames that
  over <path>. A run that ends in any way Python sees (its end, an error, Ctrl-C, SIGTERM: see
  raise_on_termination) publishes every line so far; a run killed outright (SIGKILL, a crash)
  leaves <path> as it was and every whole line so far in <path>.partial. A write that fails (a
  full disk) is cut back to the last whole line, the lines so far are published, and the failure
  is raised as ValueError naming the file.
Every failure to write is a ValueError naming the path and why (the CLI's "bad input" errors)."""

import csv
import io
import os
import signal
import tempfile

PARTIAL_SUFFIX = ".partial"


def replace_atomically(path, data):
    """Writes data (str as UTF-8, or bytes) to path whole or not at all. Returns the absolute path."""
    path = os.path.abspath(path)
    blob = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    folder = os.path.dirname(path)
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder)
    except OSError as error:
        raise ValueError(f"{path}: cannot write there ({error.strerror})") from None
    try:
        try:
            _write_all(fd, blob)
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException as error:
        _remove_quietly(tmp)
        if isinstance(error, OSError):
            raise ValueError(f"{path}: not written, the file there is left as it was ({error.strerror})") from None
        raise
    _sync_folder(folder)
    return path


class RowFile:
    """Lines appended to <path>.partial and published over <path> by close() (module docstring).
    A context manager: leaving the block publishes, whatever ends it."""

    def __init__(self, path, header=None):
        self.path = os.path.abspath(path)
        self.partial = self.path + PARTIAL_SUFFIX
        self.lines = 0  # lines after the header
        self._size = 0  # bytes of whole lines written
        self._fd = None
        self._failure = None  # why writing stopped, said again to every later write
        try:
            os.makedirs(os.path.dirname(self.path), exist_ok=True)
            self._fd = os.open(self.partial, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC, 0o644)
        except OSError as error:
            raise ValueError(f"{self.path}: cannot write there ({error.strerror})") from None
        if header is not None:
            self._append(header, count=False)

    def write_line(self, line):
        """Appends one line (a newline is added if missing)."""
        self._append(line, count=True)

    def _append(self, line, count):
        if self._fd is None:
            raise ValueError(self._failure or f"{self.path}: already closed")
        blob = (line if line.endswith("\n") else line + "\n").encode("utf-8")
        try:
            _write_all(self._fd, blob)
        except BaseException as error:
            # A full disk, or a signal (KeyboardInterrupt) between two parts of the line: a line on
            # the disk whole counts, a part of one is cut off.
            if self._written_size() == self._size + len(blob):
                self._counted(blob, count)
            else:
                try:
                    os.ftruncate(self._fd, self._size)
                    os.lseek(self._fd, self._size, os.SEEK_SET)  # the next line goes where this one began
                except OSError:
                    pass
            if not isinstance(error, OSError):
                raise
            if not count:  # not even the header: nothing worth publishing over the last good file
                os.close(self._fd)
                self._fd = None
                _remove_quietly(self.partial)
                raise ValueError(f"{self.path}: cannot write there ({error.strerror}); the file there is left "
                                 f"as it was") from None
            self._failure = (f"{self.path}: writing stopped after {self.lines} rows ({error.strerror}); "
                             f"those rows are kept")
            self.close()
            raise ValueError(self._failure) from None
        self._counted(blob, count)

    def _counted(self, blob, count):
        self._size += len(blob)
        if count:
            self.lines += 1

    def _written_size(self):
        try:
            return os.fstat(self._fd).st_size
        except OSError:
            return -1

    def close(self):
        """Publishes the lines so far over <path>. Idempotent."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            os.fsync(fd)
        except OSError:
            pass
        os.close(fd)
        try:
            os.replace(self.partial, self.path)
        except OSError as error:
            raise ValueError(f"{self.path}: the rows are in {self.partial}, which could not be renamed "
                             f"({error.strerror})") from None
        _sync_folder(os.path.dirname(self.path))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class CsvRows(RowFile):
    """A RowFile of CSV rows: csv.writer's quoting and line ends, one row per write."""

    def __init__(self, path, header):
        super().__init__(path, _csv_line(header))

    def writerow(self, values):
        self.write_line(_csv_line(values))


TERMINATION_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


# raise_on_termination's state: whether its interrupt was raised, how deep in whole() blocks the
# main thread is, and a signal that came inside one.
_termination = {"raised": False, "depth": 0, "pending": None}


def raise_on_termination():
    """The first SIGINT, SIGTERM or SIGHUP raises KeyboardInterrupt (its argument the signal's
    name) in the main thread, so that a run's `finally` blocks publish what it has written; later
    ones are ignored while that is done (SIGKILL still ends the process). Inside a whole() block
    it is raised when the block ends. Blender in the background installs no handler of Python's,
    and SIGTERM's default ends the process at once."""
    _termination.update(raised=False, depth=0, pending=None)

    def interrupt(number, _frame):
        if _termination["raised"] or _termination["pending"]:
            return
        if _termination["depth"]:
            _termination["pending"] = signal.Signals(number).name
            return
        _termination["raised"] = True
        raise KeyboardInterrupt(signal.Signals(number).name)

    for number in TERMINATION_SIGNALS:
        signal.signal(number, interrupt)


class whole:
    """A block that raise_on_termination's interrupt does not cut in two (a frame's row and its
    keyframes, say): a signal that comes inside it is raised as the block ends."""

    def __enter__(self):
        _termination["depth"] += 1
        return self

    def __exit__(self, *exc):
        _termination["depth"] -= 1
        if _termination["depth"] == 0 and _termination["pending"] and not _termination["raised"]:
            name, _termination["pending"] = _termination["pending"], None
            _termination["raised"] = True
            raise KeyboardInterrupt(name)
        return False


def exit_status(interrupt):
    """The shell's status for a run ended by raise_on_termination's KeyboardInterrupt: 128 + the
    signal's number (130 for Ctrl-C)."""
    name = interrupt.args[0] if interrupt.args else "SIGINT"
    return 128 + int(getattr(signal, name, signal.SIGINT))


def csv_text(rows):
    """Rows as CSV text (csv.writer's quoting and \r\n line ends), for replace_atomically."""
    buffer = io.StringIO()
    csv.writer(buffer).writerows(rows)
    return buffer.getvalue()


def _csv_line(values):
    return csv_text([values])


def _write_all(fd, blob):
    view = memoryview(blob)
    while view:
        view = view[os.write(fd, view):]


def _sync_folder(folder):
    # The rename itself on the disk (a power cut after it keeps the new name).
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _remove_quietly(path):
    try:
        os.remove(path)
    except OSError:
        pass
