"""Data safety from Python (docs/errors.md, "Data safety"): Dataset.write, PlantModel.save,
pamctl.write_output and the pure-Python writers (figures, report, converted models) follow the
same rules as the tool, with and without the compiled core."""
import os
import socket
import stat
import threading

import numpy as np
import pytest

import pamctl
from pamctl import output


def small_dataset():
    t = np.arange(20) * 0.1
    return pamctl.Dataset({"time_s": t, "pressure_kpa": 10.0 * t, "fiber": 1.0 - 0.01 * t,
                           "length_mm": 100.0 - t})


# Both implementations of the rules: the core's (what Python calls by default) and the
# pure-Python one used where the compiled core is not built.
WRITERS = {"core": output.write_output, "python": output._write_output_py}
ERRORS = (OSError, pamctl.Error)


@pytest.fixture(params=sorted(WRITERS))
def write(request):
    return WRITERS[request.param]


def test_a_symlink_is_followed_and_kept(tmp_path, write):
    (tmp_path / "store").mkdir()
    (tmp_path / "store" / "target.txt").write_text("old\n")
    os.symlink("store/target.txt", tmp_path / "link.txt")
    write(str(tmp_path / "link.txt"), "new\n")
    assert os.path.islink(tmp_path / "link.txt")
    assert (tmp_path / "store" / "target.txt").read_text() == "new\n"
    assert sorted(os.listdir(tmp_path / "store")) == ["target.txt"]


def test_a_regular_file_is_replaced_keeping_its_mode(tmp_path, write):
    f = tmp_path / "a.txt"
    f.write_text("old\n")
    os.chmod(f, 0o640)
    write(str(f), b"new\n")
    assert f.read_text() == "new\n"
    assert stat.S_IMODE(os.stat(f).st_mode) == 0o640


def test_a_fifo_is_written_in_place(tmp_path, write):
    fifo = str(tmp_path / "pipe")
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))
    reader.start()
    write(fifo, "rows\n")
    reader.join(10)
    assert got == [b"rows\n"]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_socket_is_written_in_place(tmp_path, write):
    path = str(tmp_path / "sock")
    srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    srv.bind(path)
    srv.listen(1)
    got = []

    def serve():
        c, _ = srv.accept()
        data = b""
        while True:
            chunk = c.recv(4096)
            if not chunk:
                break
            data += chunk
        got.append(data)
        c.close()

    t = threading.Thread(target=serve)
    t.start()
    write(path, "hello\n")
    t.join(10)
    srv.close()
    assert got == [b"hello\n"]
    assert stat.S_ISSOCK(os.lstat(path).st_mode)


def test_a_character_device_is_written_in_place(tmp_path, write):
    dev = str(tmp_path / "null")
    try:
        os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except PermissionError:
        pytest.skip("mknod needs CAP_MKNOD")
    write(dev, "discarded\n")
    assert stat.S_ISCHR(os.lstat(dev).st_mode)


def test_dash_is_standard_output(tmp_path, capfd, write, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write("-", "to stdout\n")
    assert capfd.readouterr().out == "to stdout\n"
    assert not os.path.exists(tmp_path / "-")


@pytest.mark.parametrize("case", ["folder", "dangling", "loop", "hardlink", "missing_folder"])
def test_what_cannot_be_written_safely_is_refused(tmp_path, write, case):
    if case == "folder":
        target = tmp_path / "dir"
        target.mkdir()
        words = "folder"
    elif case == "dangling":
        target = tmp_path / "dangling"
        os.symlink("nowhere/x", target)
        words = "does not exist"
    elif case == "loop":
        os.symlink("b", tmp_path / "a")
        os.symlink("a", tmp_path / "b")
        target = tmp_path / "a"
        words = "loop"
    elif case == "hardlink":
        target = tmp_path / "shared.txt"
        target.write_text("mine\n")
        os.link(target, tmp_path / "other.txt")
        words = "hard links"
    else:
        target = tmp_path / "no" / "x.txt"
        words = "does not exist"
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(ERRORS, match=words):
        write(str(target), "x\n")
    assert sorted(os.listdir(tmp_path)) == before
    if case == "hardlink":
        assert (tmp_path / "other.txt").read_text() == "mine\n"


def test_dataset_write_and_plant_save_follow_the_rules(tmp_path):
    d = small_dataset()
    (tmp_path / "real.csv").write_text("old\n")
    os.symlink("real.csv", tmp_path / "log.csv")
    d.write(str(tmp_path / "log.csv"))
    assert os.path.islink(tmp_path / "log.csv")
    assert pamctl.read_rig_log(str(tmp_path / "real.csv")).rows == 20
    os.mkfifo(tmp_path / "plant.fifo")
    got = []
    reader = threading.Thread(target=lambda: got.append(open(tmp_path / "plant.fifo").read()))
    reader.start()
    pamctl.PlantModel.simulated_rig().save(str(tmp_path / "plant.fifo"))
    reader.join(10)
    assert '"pamctl-plant"' in got[0]
    assert stat.S_ISFIFO(os.lstat(tmp_path / "plant.fifo").st_mode)


def test_figures_go_through_the_same_rules(tmp_path):
    from matplotlib.figure import Figure
    from pamctl import plot

    fig = Figure()
    fig.add_subplot().plot([0, 1], [1, 0])
    (tmp_path / "real.png").write_bytes(b"old")
    os.symlink("real.png", tmp_path / "fig.png")
    plot.save(fig, str(tmp_path / "fig.png"))
    assert os.path.islink(tmp_path / "fig.png")
    assert (tmp_path / "real.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    os.mkdir(tmp_path / "afolder")
    with pytest.raises(ERRORS, match="folder"):
        plot.save(fig, str(tmp_path / "afolder"))
