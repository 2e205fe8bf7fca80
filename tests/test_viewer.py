"""The rerun viewer opens a small recording with its blueprint and screenshots it (under Xvfb with
Vulkan on lavapipe where there is no display); the pyvista browser's strain slider; bad input."""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
from PIL import Image
from record_synthetic import SyntheticRun

from aerowarp.cli import main
from aerowarp.record.rerun_recorder import RerunRecorder
from aerowarp.record.vtk_export import VTKRecorder
from viewer.__main__ import main as viewer_main

HAS_SCREEN = bool(os.environ.get("DISPLAY")) or shutil.which("xvfb-run") is not None
NO_SCREEN = ("no display and no xvfb-run: the viewer screenshot needs the Debian packages xvfb, xauth and "
             "mesa-vulkan-drivers, which .ci/run installs; they could not be installed here")


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    folder = tmp_path_factory.mktemp("viewer")
    SyntheticRun(steps=60, shape=(4, 4, 6)).drive([RerunRecorder(folder / "small.rrd", every_steps=10),
                                                   VTKRecorder(folder / "frames", every_steps=20)])
    return folder


@pytest.mark.skipif(not HAS_SCREEN, reason=NO_SCREEN)
def test_viewer_screenshot_shows_the_blueprint(recording, tmp_path):
    png = tmp_path / "shot.png"
    assert viewer_main([str(recording / "small.rrd"), "--screenshot", str(png), "--window-size", "800x500"]) == 0
    image = np.asarray(Image.open(png).convert("RGB"), dtype=np.int16)
    height, width, _ = image.shape
    assert width >= 800 and height >= 500
    assert image.std() > 20
    # the blueprint's layout: the 3D view (white background) on the left half, the dark plots on the right
    left, right = image[height // 4: 3 * height // 4, : width // 2], image[height // 4: 3 * height // 4, width // 2:]
    assert left.mean() > 150 > right.mean()
    # the plots' lines: the stress curve is drawn in its amber colour on the right
    amber = np.all(np.abs(right - np.array((255, 190, 60))) < 50, axis=-1)
    assert amber.sum() > 50


def test_bad_viewer_input_is_refused(recording, tmp_path, capsys):
    assert main(["view", str(tmp_path / "missing.rrd")]) == 2
    assert "recording not found" in capsys.readouterr().err
    assert main(["view", str(recording / "small.rrd"), "--screenshot", str(tmp_path / "no" / "x.png")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["view", str(recording / "small.rrd"), "--screenshot", str(tmp_path / "x.jpg")]) == 2
    assert main(["view", str(recording / "small.rrd"), "--window-size", "big"]) == 2
    (tmp_path / "taken.png").write_bytes(b"")
    assert main(["view", str(recording / "small.rrd"), "--screenshot", str(tmp_path / "taken.png")]) == 2
    assert "already exists" in capsys.readouterr().err


def test_viewer_without_display_says_so(recording, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert viewer_main([str(recording / "small.rrd")]) == 3
    assert "no display" in capsys.readouterr().err


def test_browser_slider_moves_through_frames(recording):
    from viewer.browser import build_browser, vtk_frames

    frames = vtk_frames(recording)
    assert [round(s, 6) for s, _ in frames] == [round(0.8 * k / 60, 6) for k in (0, 20, 40, 60)]
    plotter, show_strain = build_browser(recording, off_screen=True)
    try:
        first = plotter.screenshot(return_img=True).astype(np.int16)
        assert show_strain(frames[-1][0]) == len(frames) - 1
        last = plotter.screenshot(return_img=True).astype(np.int16)
        assert show_strain(0.5 * (frames[1][0] + frames[2][0])) == 1
        assert np.abs(first - last).mean() > 1.0
    finally:
        plotter.close()
