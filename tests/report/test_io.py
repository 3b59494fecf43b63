"""Outputs never destroy data (docs/reliability.md): the writer of wing_env.report.io."""

import json
import os
import stat

import pytest

from wing_env.cli import main
from wing_env.report.document import Document, write_report_folder
from wing_env.report.io import (
    MARKER,
    OutputError,
    atomic_write_bytes,
    check_name,
    check_output_file,
    prepare_output_folder,
    write_output_folder,
)


def _files(names):
    def build(tmp):
        for n in names:
            (tmp / n).write_text(f"new {n}")

    return build


def _report(tmp):
    (tmp / "fig.png").write_bytes(b"\x89PNG")
    doc = Document("t")
    doc.paragraph("hello")
    return doc


def _mode(p):
    return stat.S_IMODE(os.stat(p).st_mode)


# --------------------------------------------------------------------------- folders


def test_new_folder_gets_manifest_and_umask_modes(tmp_path):
    old = os.umask(0o027)
    try:
        out = write_report_folder(tmp_path / "a" / "rep", _report).parent
    finally:
        os.umask(old)
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "fig.png", "report.html", "report.md"]
    assert json.loads((out / MARKER).read_text())["files"] == [
        "fig.png",
        "report.html",
        "report.md",
    ]
    assert _mode(out) == 0o750 and _mode(out / "report.md") == 0o640
    assert _mode(out / "fig.png") == 0o640 and _mode(tmp_path / "a") == 0o750
    assert [p.name for p in tmp_path.iterdir()] == ["a"]  # no temporary leftovers
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["rep"]


def test_rewrite_replaces_only_own_files_and_keeps_the_users(tmp_path):
    out = tmp_path / "rep"
    write_output_folder(prepare_output_folder(out), _files(["a.txt", "b.txt"]))
    (out / "notes.txt").write_text("mine")
    write_output_folder(prepare_output_folder(out), _files(["b.txt", "c.txt"]))
    assert (out / "notes.txt").read_text() == "mine"
    assert not (out / "a.txt").exists()  # the project's own, no longer produced
    assert (out / "b.txt").read_text() == "new b.txt"
    assert json.loads((out / MARKER).read_text())["files"] == ["b.txt", "c.txt"]
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "b.txt", "c.txt", "notes.txt"]


def test_users_folder_is_refused_without_overwrite_and_kept_with_it(tmp_path):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="not written by wing-env"):
        prepare_output_folder(out)
    write_output_folder(prepare_output_folder(out, overwrite=True), _files(["a.txt"]))
    assert (out / "notes.txt").read_text() == "mine" and (out / "a.txt").exists()
    # a user's file with one of our names is never replaced, even with overwrite
    (out / "b.txt").write_text("also mine")
    target = prepare_output_folder(out, overwrite=True)
    with pytest.raises(OutputError, match=r"b\.txt \(not written by wing-env\).*nothing changed"):
        write_output_folder(target, _files(["a.txt", "b.txt"]))
    assert (out / "b.txt").read_text() == "also mine"
    assert (out / "a.txt").read_text() == "new a.txt"


def test_empty_folder_is_adopted(tmp_path):
    write_output_folder(prepare_output_folder(tmp_path), _files(["a.txt"]))
    assert json.loads((tmp_path / MARKER).read_text())["files"] == ["a.txt"]


@pytest.mark.parametrize("kind", ["file", "symlink_dir", "symlink_file", "fifo", "device"])
def test_non_folder_targets_are_refused_even_with_overwrite(tmp_path, kind):
    target = tmp_path / "rep"
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "f").write_text("x")
    if kind == "file":
        target.write_text("notes")
    elif kind == "symlink_dir":
        target.symlink_to(outside)
    elif kind == "symlink_file":
        target.symlink_to(outside / "f")
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target = "/dev/null"
    for overwrite in (False, True):
        with pytest.raises(OutputError, match="not a folder"):
            prepare_output_folder(target, overwrite=overwrite)
    assert (outside / "f").read_text() == "x" and sorted(os.listdir(outside)) == ["f"]


def test_unwritable_outputs_are_detected_before_computing(tmp_path):
    blocker = tmp_path / "plain.txt"
    blocker.write_text("x")
    with pytest.raises(OutputError, match="not a folder"):
        prepare_output_folder(blocker / "rep")  # a file in the way (fails for root too)
    with pytest.raises(OutputError, match="not a folder"):
        check_output_file(blocker / "r.csv")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.geteuid() != 0:  # root writes anywhere: the blocker case above covers it
            with pytest.raises(OutputError, match="cannot write"):
                prepare_output_folder(ro / "rep")
            with pytest.raises(OutputError, match="cannot write"):
                check_output_file(ro / "r.csv")
    finally:
        ro.chmod(0o755)


def test_manifest_listing_a_symlink_is_never_followed(tmp_path):
    out = tmp_path / "rep"
    write_output_folder(prepare_output_folder(out), _files(["a.txt"]))
    secret = tmp_path / "secret"
    secret.write_text("keep")
    (out / "a.txt").unlink()
    (out / "a.txt").symlink_to(secret)  # someone swapped our file for a symlink
    with pytest.raises(OutputError, match="a symlink"):
        write_output_folder(prepare_output_folder(out), _files(["a.txt"]))
    assert secret.read_text() == "keep" and (out / "a.txt").is_symlink()


def test_a_corrupt_or_symlinked_manifest_makes_the_folder_a_users(tmp_path):
    out = tmp_path / "rep"
    write_output_folder(prepare_output_folder(out), _files(["a.txt"]))
    (out / MARKER).write_text('{"wing_env_output": 1, "files": ["../../etc/passwd"]}')
    with pytest.raises(OutputError, match="not written by wing-env"):
        prepare_output_folder(out)
    (out / MARKER).unlink()
    (out / MARKER).symlink_to(tmp_path / "elsewhere.json")
    with pytest.raises(OutputError, match="symlink"):
        prepare_output_folder(out, overwrite=True)


def test_failed_build_leaves_nothing(tmp_path):
    def build(tmp):
        (tmp / "a.txt").write_text("half")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        write_output_folder(prepare_output_folder(tmp_path / "rep"), build)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- names and files


@pytest.mark.parametrize(
    "name", [".", "..", "", "a/b", "../x", "/abs", "a\\b", ".hidden", "-x", "a b", "x\n", "é" * 3]
)
def test_bad_names_are_refused(name):
    with pytest.raises(OutputError, match="--name"):
        check_name(name)


def test_name_length_is_bounded():
    assert check_name("a" * 64) == "a" * 64
    with pytest.raises(OutputError, match="at most 64"):
        check_name("a" * 65)


def test_atomic_write_refuses_special_files_and_symlinks(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    link = tmp_path / "link.txt"
    link.symlink_to(outside)
    for p, kind in ((fifo, "FIFO"), (link, "symlink"), (tmp_path, "directory")):
        with pytest.raises(OutputError, match=kind):
            atomic_write_bytes(p, b"x")
        with pytest.raises(OutputError, match=kind):
            check_output_file(p, overwrite=True)
    with pytest.raises(OutputError, match="device file"):
        atomic_write_bytes("/dev/null", b"x")
    assert stat.S_ISCHR(os.lstat("/dev/null").st_mode)
    assert outside.read_text() == "keep" and link.is_symlink()
    assert stat.S_ISFIFO(fifo.stat().st_mode)


def test_existing_file_needs_overwrite(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("mine")
    with pytest.raises(OutputError, match="--overwrite"):
        check_output_file(p)
    assert check_output_file(p, overwrite=True) == p
    old = os.umask(0o077)
    try:
        atomic_write_bytes(tmp_path / "n.bin", b"x")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "n.bin") == 0o600
    atomic_write_bytes(tmp_path / "m.bin", b"x")
    assert _mode(tmp_path / "m.bin") == 0o666 & ~old


# --------------------------------------------------------------------------- CLI


def test_cli_file_outputs_are_checked_before_computing(tmp_path, monkeypatch, one_line):
    import wing_env.pipeline

    def never(*a, **k):
        raise AssertionError("computed before checking the outputs")

    monkeypatch.setattr(wing_env.pipeline, "event_response", never)
    monkeypatch.setattr(wing_env.pipeline, "flutter", never)
    mine = tmp_path / "mine.csv"
    mine.write_text("mine")
    blocker = tmp_path / "f"
    blocker.write_text("x")
    base = ["response", "--event", "gust", "--duration-tau", "5"]
    assert main([*base, "--csv", str(mine)]) == 2
    one_line("--csv", "--overwrite")
    assert main([*base, "--plot", str(tmp_path)]) == 2
    one_line("--plot", "directory")
    assert main([*base, "--csv", str(blocker / "x.csv")]) == 2
    one_line("--csv", "not a folder")
    assert main([*base, "--csv", str(tmp_path / "a"), "--plot", str(tmp_path / "a")]) == 2
    one_line("--plot", "same file")
    assert main(["flutter", "--plot", "/dev/null"]) == 2
    one_line("--plot", "device file")
    assert mine.read_text() == "mine"


def test_cli_overwrite_replaces_a_named_file(tmp_path, capsys):
    mine = tmp_path / "r.csv"
    mine.write_text("old")
    argv = ["response", "--event", "gust", "--duration-tau", "2", "--csv", str(mine)]
    assert main([*argv, "--overwrite"]) == 0
    assert mine.read_text().startswith("tau,")


def test_cli_reproduce_and_benchmark_refuse_before_computing(tmp_path, monkeypatch, one_line):
    import agents.benchmark.run
    import wing_env.report.reproduce as rep

    def never(*a, **k):
        raise AssertionError("computed before checking the outputs")

    monkeypatch.setattr(rep, "_table4", never)
    monkeypatch.setattr(agents.benchmark.run, "make_executor", never)
    monkeypatch.setattr(agents.benchmark.run, "LocalExecutor", never)
    user = tmp_path / "user"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    assert main(["reproduce", "--quick", "--out", str(user)]) == 2
    one_line("--out", "not written by wing-env")
    assert main(["reproduce", "--quick", "--out", str(user / "notes.txt")]) == 2
    one_line("--out", "not a folder")
    bench = ["benchmark", "--quick", "--out", str(tmp_path)]
    for name in (".", "..", "notes.txt/..", "../x", "a" * 65):
        assert main([*bench, "--name", name]) == 2
        one_line("--name")
    assert main([*bench, "--name", "user"]) == 2
    one_line("--name", "not written by wing-env")
    assert main(["benchmark", "--quick", "--out", str(user), "--name", "notes.txt"]) == 2
    one_line("--name", "not a folder")
    assert (user / "notes.txt").read_text() == "mine"
    assert sorted(os.listdir(tmp_path)) == ["user"]


def test_a_cache_of_a_residual_controller_is_its_writers_after_a_kill(tmp_path):
    """Names with '+' (``ppo+lqg``) round-trip through the manifest: a killed benchmark's
    episode cache is still wing-env's when it starts again (it was a user's folder before)."""
    from wing_env.report.io import own_files, prepare_owned_folder, write_marker

    names = ["servo-ppo+lqg-seed0.json", "servo-lqg-model-based.json"]
    first = prepare_owned_folder(tmp_path / "c", names, "episode-cache", "episode cache")
    own_files(first, names)  # the manifest lists them; then the writer is killed
    again = prepare_owned_folder(tmp_path / "c", names, "episode-cache", "episode cache")
    assert again.state == "ours" and set(again.owned) == set(names)
    with pytest.raises(RuntimeError, match="not plain entry names"):
        write_marker(tmp_path / "c", ["../escape"], "episode-cache")
