"""Writes that survive an interruption (semtwin.safe_writes): real processes killed, signalled and
held to a file-size limit (the kernel's RLIMIT_FSIZE: the write fails as on a full disk)."""
import csv
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from conftest import ROOT

from semtwin import safe_writes

ADDON = os.path.join(ROOT, "blender_addon")
OLD_TRACK = "frame,status\r\n0,tracked\r\n"


def start_writer(path, body, limit=None):
    """A /usr/bin/python3 child that writes rows to `path` with `body` (Python, `rows` being the
    CsvRows); limit: its file-size limit in bytes."""
    script = textwrap.dedent(f"""
        import resource, signal, sys, time
        sys.path.insert(0, {ADDON!r})
        from semtwin import safe_writes
        if {limit!r} is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a failed write, not a killed process
            resource.setrlimit(resource.RLIMIT_FSIZE, ({limit!r}, {limit!r}))
        safe_writes.raise_on_termination()
        try:
            with safe_writes.CsvRows({path!r}, ["frame", "status", "note"]) as rows:
    """) + textwrap.indent(textwrap.dedent(body), " " * 8) + textwrap.dedent("""
        except ValueError as error:
            print("ERROR", error, flush=True)
            sys.exit(2)
        except KeyboardInterrupt as interrupt:
            sys.exit(safe_writes.exit_status(interrupt))
    """)
    return subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


FULL_DISK_THEN_MORE = """
try:
    for i in range(100_000):
        rows.writerow([i, "tracked", "a note, with a comma"])
except ValueError as first:
    try:
        rows.writerow([0, "tracked", "after the failure"])
    except ValueError as again:
        print("AGAIN", again == first or str(again) == str(first), flush=True)
    raise
"""

ENDLESS_ROWS = """
i = 0
while True:
    rows.writerow([i, "tracked", "a note, with a comma"])
    i += 1
    time.sleep(0.002)
"""


def wait_for_rows(path, count, timeout=20):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if os.path.exists(path) and open(path, "rb").read().count(b"\n") > count:
            return
        time.sleep(0.01)
    raise AssertionError(f"{path}: fewer than {count} rows after {timeout} s")


def whole_rows(path):
    blob = open(path, "rb").read()
    assert blob.endswith(b"\r\n"), "the file ends inside a row"
    rows = list(csv.reader(blob.decode("utf-8").splitlines()))
    assert rows[0] == ["frame", "status", "note"]
    for i, row in enumerate(rows[1:]):
        assert row == [str(i), "tracked", "a note, with a comma"], (i, row)
    return len(rows) - 1


def test_rows_are_published_over_the_old_file_only_when_the_run_ends(tmp_path):
    path = tmp_path / "track.csv"
    path.write_text(OLD_TRACK, newline="")
    with safe_writes.CsvRows(str(path), ["frame", "status", "note"]) as rows:
        rows.writerow([0, "tracked", "a note, with a comma"])
        assert path.read_bytes().decode() == OLD_TRACK  # readers see the last good file meanwhile
        assert whole_rows(str(path) + ".partial") == 1
    assert whole_rows(str(path)) == 1 and rows.lines == 1
    assert not os.path.exists(str(path) + ".partial")


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_a_signalled_run_publishes_every_row_it_wrote(tmp_path, how):
    path = str(tmp_path / "track.csv")
    child = start_writer(path, ENDLESS_ROWS)
    wait_for_rows(path + ".partial", 20)
    child.send_signal(how)
    assert child.wait(timeout=20) == 128 + how
    assert whole_rows(path) >= 20
    assert not os.path.exists(path + ".partial")


def test_a_killed_run_leaves_the_old_file_and_its_whole_rows_beside_it(tmp_path):
    path = tmp_path / "track.csv"
    path.write_text(OLD_TRACK, newline="")
    child = start_writer(str(path), ENDLESS_ROWS)
    wait_for_rows(str(path) + ".partial", 20)
    child.kill()
    child.wait(timeout=20)
    assert path.read_bytes().decode() == OLD_TRACK
    assert whole_rows(str(path) + ".partial") >= 20


def test_a_full_disk_keeps_the_whole_rows_and_says_how_many(tmp_path):
    path = str(tmp_path / "track.csv")
    # 10 000 bytes: the limit falls inside a row.
    child = start_writer(path, ENDLESS_ROWS.replace("time.sleep(0.002)", "pass"), limit=10_000)
    out, _ = child.communicate(timeout=30)
    assert child.returncode == 2, out
    kept = whole_rows(path)
    size, fitting = len("frame,status,note\r\n"), 0
    while size + len(f'{fitting},tracked,"a note, with a comma"\r\n') <= 10_000:
        size += len(f'{fitting},tracked,"a note, with a comma"\r\n')
        fitting += 1
    assert kept == fitting  # every row that fitted, none cut
    assert f"{path}: writing stopped after {kept} rows" in out and "those rows are kept" in out
    assert not os.path.exists(path + ".partial")


def test_a_write_after_the_disk_filled_says_the_same_again(tmp_path):
    path = str(tmp_path / "track.csv")
    child = start_writer(path, FULL_DISK_THEN_MORE, limit=5_000)
    out, _ = child.communicate(timeout=30)
    assert child.returncode == 2 and "AGAIN True" in out, out
    assert "those rows are kept" in out and whole_rows(path) > 100


def test_a_disk_too_full_for_the_header_leaves_the_last_good_file(tmp_path):
    path = tmp_path / "track.csv"
    path.write_bytes(OLD_TRACK.encode())
    child = start_writer(str(path), ENDLESS_ROWS, limit=10)  # the header is 19 bytes
    out, _ = child.communicate(timeout=30)
    assert child.returncode == 2 and "cannot write there" in out and "left as it was" in out, out
    assert path.read_bytes().decode() == OLD_TRACK
    assert sorted(os.listdir(tmp_path)) == ["track.csv"]


def test_a_row_cut_by_an_interrupt_is_taken_back_and_the_next_goes_in_its_place(tmp_path, monkeypatch):
    rows = safe_writes.CsvRows(str(tmp_path / "track.csv"), ["frame", "status", "note"])
    rows.writerow([0, "tracked", "a note, with a comma"])
    real_write = os.write

    def write_half_then_interrupt(fd, data):
        real_write(fd, bytes(data[:5]))
        raise KeyboardInterrupt("SIGINT")

    monkeypatch.setattr(safe_writes.os, "write", write_half_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        rows.writerow([1, "tracked", "a note, with a comma"])
    monkeypatch.setattr(safe_writes.os, "write", real_write)
    rows.writerow([1, "tracked", "a note, with a comma"])  # the run's cleanup goes on writing
    rows.close()
    assert whole_rows(str(tmp_path / "track.csv")) == 2  # no half row, no hole


def test_a_signal_inside_a_whole_block_is_raised_when_it_ends(tmp_path):
    handlers = {n: signal.getsignal(n) for n in safe_writes.TERMINATION_SIGNALS}
    done = []
    try:
        safe_writes.raise_on_termination()
        with pytest.raises(KeyboardInterrupt, match="SIGTERM"):
            with safe_writes.whole():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.05)  # the handler has run by now: it must not have raised here
                done.append("the row")
                done.append("its keyframes")
        assert done == ["the row", "its keyframes"]
        os.kill(os.getpid(), signal.SIGTERM)  # a second signal while the first is handled: ignored
        time.sleep(0.05)
    finally:
        for n, h in handlers.items():
            signal.signal(n, h)


def test_a_whole_file_is_replaced_or_left_as_it_was(tmp_path):
    path = tmp_path / "setup.json"
    path.write_text('{"old": true}\n')
    safe_writes.replace_atomically(str(path), '{"new": true}\n')
    assert path.read_text() == '{"new": true}\n'
    script = textwrap.dedent(f"""
        import resource, signal, sys
        sys.path.insert(0, {ADDON!r})
        from semtwin import safe_writes
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
        try:
            safe_writes.replace_atomically({str(path)!r}, "x" * 100_000)
        except ValueError as error:
            print(error)
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=30)
    assert "not written, the file there is left as it was" in run.stdout and str(path) in run.stdout
    assert path.read_text() == '{"new": true}\n'
    assert os.listdir(tmp_path) == ["setup.json"]  # no temporary file left behind


def test_an_unwritable_place_is_refused_with_its_path(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(ValueError, match="a_file/track.csv: cannot write there"):
        safe_writes.CsvRows(str(blocker / "track.csv"), ["frame"])
    with pytest.raises(ValueError, match="a_file/setup.json: cannot write there"):
        safe_writes.replace_atomically(str(blocker / "setup.json"), "{}")
