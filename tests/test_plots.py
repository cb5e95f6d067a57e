"""`physswarm plot` and `physswarm panel`: valid PNGs of the requested size, with the runs in them."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from physswarm.cli import main as cli
from physswarm.media.panel import PanelError, compose, resolve_images
from physswarm.media.plots import plot_runs, run_labels
from physswarm.media.recording import snapshot_path

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TAB_BLUE, TAB_ORANGE = (31, 119, 180), (255, 127, 14)  # matplotlib's C0 and C1


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> list[Path]:
    """Two short aggregation runs, p = 0 and p = 8, with a 200x160 snapshot at step 20."""
    root = tmp_path_factory.mktemp("runs")
    dirs = []
    for p in (0, 8):
        out = root / f"p{p}"
        assert cli.main(["run", "aggregate", "--substrate", "lattice", "--steps", "20",
                         "--set", f"p={p}", "--out", str(out),
                         "--snapshots", "20", "--size", "200x160", "--quiet"]) == 0
        dirs.append(out)
    return dirs


def read_png(path: Path) -> np.ndarray:
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    image = cv2.imread(str(path))
    assert image is not None
    return image[..., ::-1]


def has_colour(image: np.ndarray, colour, tol=12) -> bool:
    return bool((np.abs(image.astype(int) - colour).max(axis=2) <= tol).any())


def test_labels_name_the_keys_that_differ(runs):
    assert run_labels(runs) == ["p = 0", "p = 8"]
    assert run_labels(runs[:1]) == ["aggregate (lattice, seed 0)"]


def test_plot_is_a_png_of_the_requested_size_with_both_runs(runs, tmp_path):
    out = plot_runs(runs, tmp_path / "m.png", size=(640, 480))
    image = read_png(out)
    assert image.shape == (480, 640, 3)
    assert has_colour(image, TAB_BLUE) and has_colour(image, TAB_ORANGE)
    single = read_png(plot_runs(runs[:1], tmp_path / "one.png", size=(500, 700)))
    assert single.shape == (700, 500, 3)
    assert has_colour(single, TAB_BLUE) and not has_colour(single, TAB_ORANGE)


def test_plot_command(runs, tmp_path, capsys):
    out = tmp_path / "cmp.png"
    assert cli.main(["plot", *map(str, runs), "--out", str(out), "--size", "600x500"]) == 0
    assert read_png(out).shape == (500, 600, 3)
    assert cli.main(["plot", str(runs[0])]) == 0
    assert (runs[0] / "metrics.png").is_file()


@pytest.mark.parametrize("argv, bad", [
    (["plot", "nowhere"], "nowhere"),
    (["plot", "{run}", "--size", "10x10"], "10x10"),
    (["plot", "{run}", "--out", "x.jpg"], "x.jpg"),
    (["plot", "{run}", "--label", "a", "--label", "b"], "2 --label"),
    (["panel", "{run}"], "--step"),
    (["panel", "{run}", "--step", "7"], "snapshot-000007.png"),
    (["panel", "{run}", "--step", "20", "--cols", "0"], "'0'"),
])
def test_bad_plot_and_panel_input_is_one_line(runs, tmp_path, monkeypatch, capsys, argv, bad):
    monkeypatch.chdir(tmp_path)
    assert cli.main([a.format(run=runs[0]) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and bad in err
    assert list(tmp_path.iterdir()) == []


def test_panel_holds_every_snapshot_under_its_label(runs, tmp_path):
    images = resolve_images(runs, 20)
    assert images == [snapshot_path(r, 20) for r in runs]
    out = compose(images, tmp_path / "panel.png", cols=2, title="Fig. 6 at step 20")
    panel = read_png(out)
    tiles = [read_png(p) for p in images]
    assert panel.shape[1] > 2 * 200 and panel.shape[0] > 160
    for tile in tiles:  # each snapshot appears, pixel for pixel, somewhere in the panel
        score = cv2.matchTemplate(panel[..., ::-1].copy(), tile[..., ::-1].copy(), cv2.TM_SQDIFF)
        assert score.min() < 1.0  # float rounding only: any differing pixel adds >= 1
    labelled = read_png(compose(images, tmp_path / "l.png", labels=["A", "B"], cols=1))
    assert labelled.shape[0] > 2 * 160 and labelled.shape[1] < 2 * 200  # one column


def test_panel_command_and_its_errors(runs, tmp_path, capsys):
    out = tmp_path / "fig6.png"
    assert cli.main(["panel", *map(str, runs), "--step", "20", "--out", str(out)]) == 0
    assert read_png(out).shape[1] > 2 * 200
    with pytest.raises(PanelError, match="label"):
        compose(resolve_images(runs, 20), tmp_path / "x.png", labels=["only one"])
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((10, 10, 3), np.uint8))
    with pytest.raises(PanelError, match="of one size"):
        compose([snapshot_path(runs[0], 20), small], tmp_path / "y.png")
