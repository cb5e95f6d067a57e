"""The documentation site builds with `mkdocs build --strict` (no broken link, no page left out
of the navigation), and every page of it opens in headless Chromium: it renders with its
theme, every image loads and every video plays (the gallery's clips, made into the built site
by `physswarm docs gallery`, at a few steps each). The README stays a front door: short, its two
commands first, its links and its animated picture there; `physswarm docs picture` writes one."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import browser
from physswarm.cli.main import main
from physswarm.core.bundled import bundled

ROOT = Path(__file__).parent.parent


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    try:
        import material  # noqa: F401  the theme
        import mkdocs  # noqa: F401
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("MkDocs is not installed: .ci/run must install physswarm's docs extra")
        pytest.skip('MkDocs is not installed (pip install ".[docs]")')
    out = tmp_path_factory.mktemp("site") / "site"
    built = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                            str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert built.returncode == 0, built.stderr[-3000:]
    assert main(["docs", "gallery", "--site", str(out), "--steps", "2"]) == 0
    return out


def _pages(site: Path) -> list[str]:
    return sorted(p.relative_to(site).as_posix() for p in site.rglob("index.html")
                  if p.parent.name != "search")


def test_every_page_renders_with_every_image_loaded_and_every_video_playing(site, tmp_path):
    pages = _pages(site)
    assert len(pages) >= 25 and "gallery/index.html" in pages
    found = browser.probe_all(tmp_path, site, pages)
    assert sorted(found) == pages
    for page, shown in found.items():
        assert shown["text"] > 300, (page, "hardly any text")
        assert "error" not in shown, (page, shown)
        assert "apple-system" in shown["font"], (page, "the theme's styles did not apply")
        assert all(i["ok"] for i in shown["images"]), (page, shown["images"])
        assert all(v["readyState"] >= 2 for v in shown["videos"]), (page, shown["videos"])
    assert any(i["src"].endswith("light.webp") for i in found["index.html"]["images"])
    assert len(found["gallery/index.html"]["videos"]) == len(bundled("worlds"))  # every one
    assert sum(len(s["images"]) for s in found.values()) >= 12  # robustness curves, frames


def test_the_home_page_is_drawn(site, tmp_path):
    pixels = browser.screenshot(tmp_path, site / "index.html", size="1200,1600")
    assert pixels.std() > 0.05  # not a blank page
    assert (pixels.mean(axis=2) < 0.5).mean() > 0.005  # text and the picture drawn on it


def test_a_gallery_asked_of_a_site_not_built_is_one_line_and_writes_nothing(tmp_path, capsys):
    assert main(["docs", "gallery", "--site", str(tmp_path)]) == 2
    assert "has no gallery page" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_the_readme_is_a_front_door_whose_links_and_picture_are_there():
    readme = (ROOT / "README.md").read_text()
    lines = readme.splitlines()
    assert len(lines) <= 250
    opening = "\n".join(lines[:15])
    assert 'pip install ".[video]" && physswarm run light --video' in opening
    assert 'pip install ".[test]" && pytest' in opening
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", readme)
    assert links and all((ROOT / link).exists() for link in links), links
    picture = ROOT / "docs" / "light.webp"
    assert "docs/light.webp" in links and picture.stat().st_size < 2_000_000


def test_the_picture_command_writes_a_looping_animation_of_every_kth_step(tmp_path, capsys):
    from PIL import Image

    out = tmp_path / "light.webp"
    assert main(["docs", "picture", "--steps", "3", "--every", "2", "--size", "96x72",
                 "--out", str(out)]) == 0
    with Image.open(out) as image:
        assert image.n_frames == 3 and image.size == (96, 72)  # steps 0, 2 and the last, 3
        assert image.info.get("loop") == 0
    assert main(["docs", "picture", "--out", str(tmp_path / "light.png")]) == 2
    assert "must end in .webp or .gif" in capsys.readouterr().err
