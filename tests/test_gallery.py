"""The README's gallery: each picture made again from the shipped examples opens, at the size shown there."""

import os
import shutil
import sys
from pathlib import Path

import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import gallery  # noqa: E402

README = (ROOT / "README.md").read_text()


@pytest.mark.parametrize("picture", gallery.GALLERY, ids=lambda p: p.name)
def test_each_picture_is_made_again_opens_and_has_the_size_of_the_one_in_the_readme(picture, tmp_path, capsys):
    out = tmp_path / picture.name
    assert gallery.make(picture, out, tmp_path) == 0
    capsys.readouterr()
    with Image.open(out) as made:
        made.verify()
    with Image.open(out) as made, Image.open(ROOT / "docs" / "gallery" / picture.name) as shown:
        assert made.size == shown.size
        assert 300 <= max(made.size) <= 2100
    assert f"docs/gallery/{picture.name}" in README and picture.caption in README


def test_the_page_is_made_again_and_photographed_at_the_size_in_the_readme(tmp_path, capsys):
    page = tmp_path / "page.html"
    assert gallery.make(gallery.PAGE, page, tmp_path) == 0
    capsys.readouterr()
    assert "EU at the root: " in page.read_text()
    assert f"docs/gallery/{gallery.PAGE.name}" in README
    if not (shutil.which("chromium") and shutil.which("chromedriver")):
        if os.environ.get("SENSORPLAN_BROWSER_TESTS") == "required":
            pytest.fail("the system's Chromium and ChromeDriver are not installed (.ci/run installs them)")
        pytest.skip("the system's Chromium and ChromeDriver are not installed (.ci/run installs them)")
    out = tmp_path / gallery.PAGE.name
    gallery.photograph(page, out)
    with Image.open(out) as made, Image.open(ROOT / "docs" / "gallery" / gallery.PAGE.name) as shown:
        assert made.size == shown.size and made.size[0] == 1200
