"""The safe readers of wing_env.report.io: one bounded read, archives checked from declared sizes.

The hostile archives are built by the ``hostile`` fixture (tests/conftest.py); the memory tests
run in a subprocess capped (``RLIMIT_AS``) at its size after the imports plus 600 MiB, and each
shows the hazard too: the plain library call on the same bytes crashes under that cap.
"""

import os
import signal
import subprocess
import sys
import zlib
from pathlib import Path

import pytest

from wing_env.report.io import (
    ArtefactError,
    NpzArchive,
    open_zip,
    read_input_bytes,
    read_npz,
    read_zip_members,
    size_text,
    stored_zip,
)


@pytest.fixture
def alarm():
    """Fail instead of hanging (a FIFO whose open or read blocks)."""

    def timeout(*_):
        raise AssertionError("blocked: the reader waited on the input")

    old = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(10)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _one_line(exc_info, *words):
    msg = str(exc_info.value)
    assert "\n" not in msg and len(msg) < 300, msg
    for w in words:
        assert w in msg, msg
    return msg


# --------------------------------------------------------------------------- one bounded read


def test_read_input_bytes_reads_a_regular_file_once(tmp_path):
    f = tmp_path / "a.bin"
    f.write_bytes(b"abc" * 100)
    assert read_input_bytes(f, "thing", 300) == b"abc" * 100
    with pytest.raises(ArtefactError) as e:
        read_input_bytes(f, "thing", 299)
    _one_line(e, "thing", "300 bytes, more than 299 bytes")
    with pytest.raises(ArtefactError) as e:
        read_input_bytes(tmp_path / "missing", "thing", 10, hint=" (make one)")
    _one_line(e, "not found (make one)")


def test_devices_fifos_folders_and_symlinks_are_refused_before_reading(tmp_path, alarm):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    link = tmp_path / "link"
    link.symlink_to("/dev/zero")
    for path, kind in (
        ("/dev/zero", "a device file"),
        (fifo, "a FIFO"),  # opened without blocking: no writer needed
        (tmp_path, "a directory"),
        (link, "a device file"),  # followed
    ):
        with pytest.raises(ArtefactError) as e:
            read_input_bytes(path, "model file", 1 << 30)
        _one_line(e, "model file", f"not a regular file ({kind})")
    with pytest.raises(ArtefactError) as e:
        read_input_bytes(link, "run settings", 1 << 30, follow=False)
    _one_line(e, "not a regular file (a symlink)")


def test_size_text_is_short_for_any_size():
    assert size_text(10) == "10 bytes"
    assert size_text(1536) == "1.5 KiB (1536 bytes)"
    assert len(size_text(10**300)) < 40 and len(size_text(2**70)) < 40


# --------------------------------------------------------------------------- zip archives

_SETUP = """
import io, zipfile
import numpy as np
from wing_env.report.io import NpzArchive, open_zip, read_npz, read_zip_members
raw = open({path!r}, "rb").read()
"""


def test_declared_sizes_are_checked_before_decompressing(tmp_path, hostile):
    payload, crc = hostile.deflate(b"", 2 << 30)  # 2 GiB of zeros in about 2 MB
    raw = hostile.zip_archive([("data", payload, 8, crc, 2 << 30)])
    assert len(raw) < 3 << 20
    path = tmp_path / "bomb.zip"
    path.write_bytes(raw)
    setup = _SETUP.format(path=str(path))
    out, seconds, msg = hostile.run_capped(
        setup, "read_zip_members(raw, 'model file x', limit=64 << 20)"
    )
    assert out == "REFUSED" and seconds < 1, (out, msg)
    assert "members declare 2 GiB (2147483648 bytes) uncompressed, more than 64 MiB" in msg
    # the hazard: zipfile reads the member (2 GiB) and fails under the cap
    out, _, msg = hostile.run_capped(setup, "zipfile.ZipFile(io.BytesIO(raw)).read('data')")
    assert out == "CRASHED" and "MemoryError" in msg, (out, msg)


def test_a_member_inflating_beyond_its_declared_size_stays_within_it(tmp_path, hostile):
    """A member that declares 32 bytes (CRC of those 32) but inflates to 1 GiB: read in bounded
    chunks, the checked 32 bytes are what is returned (and what a re-packed archive holds)."""
    head = b'{"ok": "the declared content 1"}'
    assert len(head) == 32
    payload, _ = hostile.deflate(head, 1 << 30)
    raw = hostile.zip_archive([("data", payload, 8, zlib.crc32(head), len(head))])
    path = tmp_path / "liar.zip"
    path.write_bytes(raw)
    setup = _SETUP.format(path=str(path))
    body = "m = read_zip_members(raw, 'model file x', limit=1 << 20)\n"
    body += f"assert m == {{'data': {head!r}}}, m"
    out, _, msg = hostile.run_capped(setup, body)
    assert out == "DONE", (out, msg)
    # zipfile's read() inflates the whole stream before cutting it to the declared size
    out, _, msg = hostile.run_capped(setup, "zipfile.ZipFile(io.BytesIO(raw)).read('data')")
    assert out == "CRASHED" and "MemoryError" in msg, (out, msg)
    assert read_zip_members(stored_zip({"data": head}), "x", limit=64) == {"data": head}


def test_member_count_compression_and_corruption_are_one_line_errors(hostile):
    import struct

    # an end record declaring ten million members: refused before zipfile builds one per member
    eocd = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, 0xFFFF, 0xFFFF, 10**9, 0, 0)
    with pytest.raises(ArtefactError) as e:
        open_zip(eocd, "model file x", limit=1 << 20)
    _one_line(e, "declares 65535 members", "at most 64 allowed")
    bz = hostile.zip_archive([("data", b"BZh9", 12, 0, 10)])  # bzip2: unbounded per read
    with pytest.raises(ArtefactError) as e:
        open_zip(bz, "model file x", limit=1 << 20)
    _one_line(e, "member 'data'", "method 12", "allowed: stored, deflate")
    for raw in (b"", b"not a zip at all", stored_zip({"a": b"1"})[:-5]):
        with pytest.raises(ArtefactError) as e:
            read_zip_members(raw, "model file x", limit=1 << 20)
        _one_line(e, "corrupt or truncated")
    wrong_crc = hostile.zip_archive([("data", b"abc", 0, 1234, 3)])
    with pytest.raises(ArtefactError) as e:
        read_zip_members(wrong_crc, "model file x", limit=1 << 20)
    _one_line(e, "member 'data' corrupt or truncated", "CRC")


# --------------------------------------------------------------------------- npz archives


def test_npy_headers_are_checked_before_any_array_is_allocated(tmp_path, hostile):
    honest = hostile.npy_bomb((600 << 20,), crc=False)  # 2.3 GiB declared, about 2 MB
    liar = hostile.npy_bomb((1 << 40,), honest=False)  # 4 TiB declared, only the header
    tiny = hostile.npy_bomb((3,))
    cases = {
        "honest": (honest, "members declare 2.34 GiB", {}),
        "liar": (
            liar,
            "declares float32[1099511627776], 4 TiB (4398046511104 bytes); the member holds 0",
            {},
        ),
    }
    for name, (member, words, _) in cases.items():
        raw = hostile.zip_archive([("w0.npy", *member), ("b0.npy", *tiny)])
        path = tmp_path / f"{name}.npz"
        path.write_bytes(raw)
        setup = _SETUP.format(path=str(path))
        limit = (8 << 30) if name == "liar" else (64 << 20)
        out, seconds, msg = hostile.run_capped(setup, f"NpzArchive(raw, 'policy x', limit={limit})")
        assert out == "REFUSED" and seconds < 1 and words in msg, (name, out, msg)
        # the hazard: np.load allocates the declared array first
        out, _, msg = hostile.run_capped(setup, "np.load(io.BytesIO(raw))['w0']")
        assert out == "CRASHED" and "MemoryError" in msg, (name, out, msg)


def test_npz_content_checks(hostile):
    import io

    import numpy as np

    buf = io.BytesIO()
    np.savez(buf, a=np.arange(3.0), b=np.array(True))
    arrays = read_npz(buf.getvalue(), "x", names=["a", "b"])
    np.testing.assert_array_equal(arrays["a"], np.arange(3.0))
    with NpzArchive(buf.getvalue(), "x", limit=1 << 20) as z:
        assert z.headers["a"].shape == (3,) and z.headers["a"].nbytes == 24
    with pytest.raises(ArtefactError) as e:
        read_npz(buf.getvalue(), "log x", names=["a", "c"])
    _one_line(e, "missing ['c']", "unexpected ['b']")
    buf = io.BytesIO()
    np.savez(buf, o=np.array([{"x": 1}], dtype=object))
    with pytest.raises(ArtefactError) as e:
        read_npz(buf.getvalue(), "policy x")
    _one_line(e, "array 'o'", "pickled objects")
    buf = io.BytesIO()
    np.savez(buf, s=np.array(["text"]))
    with pytest.raises(ArtefactError) as e:
        read_npz(buf.getvalue(), "policy x")
    _one_line(e, "dtype <U4", "only numbers")
    not_npy = hostile.zip_archive([("a.txt", b"x", 0, zlib.crc32(b"x"), 1)])
    with pytest.raises(ArtefactError) as e:
        read_npz(not_npy, "policy x")
    _one_line(e, "'a.txt' is not one .npy array")


# --------------------------------------------------------------------------- call sites


def _cli(*args, timeout=120):
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, "-m", "wing_env.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def test_a_results_file_that_is_a_device_or_fifo_is_one_line(tmp_path):
    fifo = tmp_path / "results.json"
    os.mkfifo(fifo)
    ok = tmp_path / "ok.json"  # the results file is read (and its shape checked) first
    ok.write_bytes((Path(__file__).parents[2] / "results/standard-v1/results.json").read_bytes())
    for src in ("/dev/zero", str(fifo)):  # before: MemoryError, and a FIFO waited forever
        for args in ([src], [str(ok), "--ablations", src]):
            p = _cli("report-docs", *args, "--doc", str(tmp_path / "d.md"), timeout=60)
            assert p.returncode == 2, p.stderr
            line = p.stderr.strip()
            assert "\n" not in line and "not a regular file" in line and src in line, line
    assert not (tmp_path / "d.md").exists()


def test_config_inputs_that_are_devices_or_fifos_are_one_line(tmp_path, alarm, capsys):
    """--agent-config, --config and a scenario .yaml that are a device or a FIFO (directly or by
    a symlink) are refused unread: one line, exit 2, nothing written (no traceback, no wait)."""
    from wing_env.cli import main

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out = tmp_path / "out"
    for src in ("/dev/zero", fifo):
        link = tmp_path / "linked.yaml"
        link.unlink(missing_ok=True)
        link.symlink_to(src)
        train = ["train", "--algo", "ppo", "--timesteps", "64", "--out", str(out)]
        for cmd, what in (
            ([*train, "--agent-config", str(src)], "agent config error"),
            ([*train, "--scenario", str(link)], "scenario error"),
            (["evaluate", "--controller", "lqr", "--scenario", str(link)], "scenario error"),
            (["divergence", "--config", str(src)], "config error"),
            (["response", "--config", str(link), "--event", "gust"], "config error"),
        ):
            assert main(cmd) == 2, cmd
            err = capsys.readouterr().err.strip()
            assert "\n" not in err and what in err and "not a regular file" in err, (cmd, err)
    assert not out.exists()
