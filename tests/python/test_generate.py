"""fastbsdf.generate: the genbsdf tool's bytes for the same options, errors as
Python exceptions with genbsdf's messages, Ctrl-C, progress, and reduce()."""
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import fastbsdf
from conftest import DATA, MODELS

BLIND = str(MODELS / "venetian_blind.mgf")


def genbsdf(tool, command, out):
    """The genbsdf tool on a Document's command (the same words)."""
    args = [tool("genbsdf"), "-n", "2", "-o", str(out)] + split(command)
    subprocess.run(args, check=True, capture_output=True)
    return out.read_bytes()


def split(command):
    import shlex

    return shlex.split(command)


@pytest.mark.parametrize(
    "options",
    [
        dict(samples=200),
        dict(tensortree=4, resolution=5, samples=100, forward=True),
        dict(samples=100, target_error=8.0),
    ],
    ids=["klems", "t4-5", "klems-target"],
)
def test_generate_writes_genbsdfs_bytes(options, tool, tmp_path):
    doc = fastbsdf.generate(BLIND, threads=2, **options)
    doc.write(tmp_path / "py.xml")
    assert (tmp_path / "py.xml").read_bytes() == genbsdf(tool, doc.command, tmp_path / "cli.xml")
    assert doc.errors["blocks"][0]["name"] == "Transmission Back"
    assert doc.errors["photons"] > 0
    b = fastbsdf.load(doc)
    assert 0.2 < b.dh([[0, 0]], part="T")[0] < 0.9


def test_generate_band_run(tool, tmp_path):
    # Radiance files: each band file defines the material, the common input the
    # plate that uses it (a modifier carries over to the next file).
    solar, visible, plate = tmp_path / "solar.rad", tmp_path / "visible.rad", tmp_path / "plate.rad"
    solar.write_text("void plastic white 0 0 5 .5 .5 .5 0 0\n")
    visible.write_text("void plastic white 0 0 5 .7 .7 .7 0 0\n")
    plate.write_text("white polygon p 0 0 12 -0.5 -0.5 -0.001 0.5 -0.5 -0.001 0.5 0.5 -0.001 -0.5 0.5 -0.001\n")
    doc = fastbsdf.generate(str(plate), samples=100, threads=2, bands={"Solar": str(solar), "Visible": str(visible)})
    doc.write(tmp_path / "py.xml")
    assert (tmp_path / "py.xml").read_bytes() == genbsdf(tool, doc.command, tmp_path / "cli.xml")
    b = fastbsdf.load(doc)
    assert set(b.bands) == {"Solar", "Visible"}
    # A Lambertian plate: R is its rd, exactly in expectation.
    assert b.hh("Reflection Back", band="Solar") == pytest.approx(0.5, abs=0.01)
    assert b.hh("Reflection Back", band="Visible") == pytest.approx(0.7, abs=0.01)


def test_bad_options_and_files_raise_with_genbsdfs_message(tmp_path):
    with pytest.raises(ValueError, match="bad sample count '-3'"):
        fastbsdf.generate(BLIND, samples=-3)
    with pytest.raises(ValueError, match="unknown option sampels"):
        fastbsdf.generate(BLIND, sampels=3)
    with pytest.raises(ValueError, match="tensortree is 3 or 4"):
        fastbsdf.generate(BLIND, tensortree=5)
    with pytest.raises(ValueError, match="-dim: the box is reversed in x"):
        fastbsdf.generate(BLIND, dim=(1, -1, -1, 1, -1, 0))
    with pytest.raises(FileNotFoundError):
        fastbsdf.generate(tmp_path / "none.mgf", samples=10)
    bad = tmp_path / "bad.mgf"
    bad.write_text("f v1 v2 v3\n")
    with pytest.raises(ValueError, match="bad.mgf:1"):
        fastbsdf.generate(str(bad), samples=10)
    assert list(tmp_path.iterdir()) == [bad]  # nothing written


def test_ctrl_c_stops_cleanly(tmp_path):
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.time()
    with pytest.raises(KeyboardInterrupt):
        fastbsdf.generate(BLIND, tensortree=4, resolution=6, samples=20000, threads=2)
    assert time.time() - t0 < 30
    timer.cancel()


def test_progress_and_the_gil():
    seen = []
    ticks = [0]
    stop = threading.Event()

    def count():  # runs only while generate has released the GIL
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    fastbsdf.generate(BLIND, tensortree=4, resolution=4, samples=3000, threads=2, progress=lambda d, n: seen.append((d, n)))
    stop.set()
    t.join()
    assert seen and seen[-1][0] == seen[-1][1] > 0
    assert all(a[0] <= b[0] for a, b in zip(seen, seen[1:]))
    assert ticks[0] > 10


def test_reduce_is_rttree_reduce(tool, tmp_path):
    rng = np.random.default_rng(3)
    grid = (rng.random((16, 16, 16, 16)) ** 4).astype(np.float32)
    text = fastbsdf.reduce(grid, percentile=90, reciprocity=False)
    ascii_grid = "\n".join(f"{v:.9g}" for v in grid.ravel()) + "\n"
    r = subprocess.run([tool("rttree_reduce"), "-h", "-r", "4", "-g", "4", "-t", "90"], input=ascii_grid,
                       capture_output=True, text=True, check=True)
    assert text == r.stdout
    with pytest.raises(ValueError, match="power of 2"):
        fastbsdf.reduce(np.zeros((3, 3, 3, 3)))
