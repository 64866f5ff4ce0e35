"""The README's gallery: one picture of each kind, made from the shipped examples by the command line.

``python tools/gallery.py [FOLDER]`` writes them (default ``docs/gallery``);
``tests/test_gallery.py`` makes each again and checks that it opens at the size of
the one in the README.  The interactive page is photographed in the system's
headless Chromium when it is installed.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

LIBRARY = Path(__file__).resolve().parents[1] / "descriptions" / "library"
DOOR = ["--task", "door_traverser", "--state", "uncertainty=0.18", "--state", "heading_uncertainty=2",
        "--request", "pinger_sonars:sonars=1", "--request", "finder_sonars:vehicle=100+sonars=100",
        "--request", "beta_est_linestriper:vehicle=8+sonars=8+linestriper=8"]
LOTTERY = [str(p) for p in sorted((LIBRARY / "lottery").glob("*.desc"))]
FACTORY = [str(p) for p in sorted((LIBRARY / "factory").glob("*.desc"))]
CLINIC = [str(LIBRARY / "clinic" / "clinic.desc"), "--task", "clinic", "--request", "xray_film:xray_machine=1",
          "--request", "interview_nurse:nurse=5"]


@dataclass(frozen=True)
class Picture:
    """One picture of the gallery: its file name, what it shows, and the command that makes it (``{out}``
    stands for the file; ``{folder}`` for a scratch folder)."""

    name: str
    caption: str
    argv: tuple[str, ...]


GALLERY = (
    Picture("tree-fig-2-6.png", "a chapter 2 decision tree (fig. 2.6), chosen branches bold",
            ("examples", "--tree", "2.6", "--format", "png", "-o", "{out}")),
    Picture("tree-door-folded.png", "the door's myopic tree, folded to fit (italic leaves stand for subtrees)",
            ("tree", *DOOR, "--format", "png", "-o", "{out}")),
    Picture("plans-door.png", "lookahead: the optimal and the myopic plan side by side, the gap in the title",
            ("lookahead", *DOOR, "--format", "png", "-o", "{out}")),
    Picture("tornado-lottery.png", "the tornado of the lottery's EVSIs, ranked by their swing",
            ("sensitivity", *LOTTERY, "--task", "lottery", "--request", "perfect:phone=1", "--request",
             "loose:phone=1", "--plot", "{out}")),
    Picture("regions-lottery.png", "the best action now over two parameters, exact regions",
            ("sensitivity", *LOTTERY, "--task", "lottery", "--two-way", "P(mood_good)", "U(L2, mood_good)",
             "--plot", "{out}")),
    Picture("sweep-uncertainty.png", "each module's ratio against the positional uncertainty, with Delta",
            ("sweep", "--task", "door_traverser", "--var", "uncertainty", "--range", "0:0.8:0.01", "--plot",
             "{out}")),
    Picture("study-heatmap.png", "a Monte Carlo study's right-action rate per cell",
            ("study", "--world", "model", "--beta", "5,45,90", "--uncertainty", "small,large", "--runs", "4",
             "--seed", "1", "--workers", "1", "-o", "{folder}/study", "--plot", "{out}")),
    Picture("wear-factory.png", "a probe that wears out: the right-action rate of three planners over 1000 episodes",
            ("study", *FACTORY, "--task", "inspect_machine", "--runs", "1000", "--wear", "vibration:0.001",
             "--planners", "fixed,learning,oracle", "--forget", "0.98", "--last", "200", "-o", "{folder}/wear",
             "--plot", "{out}")),
    Picture("bag-first-modules.png", "a bag of tricks: the module the paper's three and the full bag grant first, "
            "per cell", ("study", "--world", "sim", "--beta", "5,30,45,60,90,135", "--uncertainty",
                         "0.05,0.1,0.18,0.3,0.4,0.6,0.8", "--runs", "1", "--seed", "0", "--planners", "paper,bag",
                         "--workers", "1", "-o", "{folder}/bag", "--plot", "{out}")),
    Picture("scene-door.png", "the pybullet scene from above, titled with what happened",
            ("door", "--world", "sim", "--beta", "30", "--uncertainty", "small", "--seed", "1", "--snapshot",
             "{out}")),
    Picture("camera-door.png", "the line striper's camera: the stripe, the leaf as read and beta as read",
            ("door", "--world", "sim", "--beta", "30", "--uncertainty", "small", "--seed", "1", "--camera",
             "{out}")),
)
#: The interactive page, photographed in a headless browser.
PAGE = Picture("page-clinic.png", "the interactive tree page (--format html) in Chromium",
               ("tree", *CLINIC, "--format", "html", "-o", "{out}"))


def make(picture: Picture, out: Path, folder: Path) -> int:
    """Run ``picture``'s command to write ``out``; its exit status."""
    from sensorplan.cli.main import main

    return main([a.replace("{out}", str(out)).replace("{folder}", str(folder)) for a in picture.argv])


#: Chromium's flags for a headless run on a closed network (its own background fetches would be refused).
CHROMIUM_FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--host-resolver-rules=MAP * ~NOTFOUND", "--hide-scrollbars")


def chromium(width: int = 1400, height: int = 1000):
    """The system's headless Chromium, driven by Selenium through the system's ChromeDriver."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or "chromium"
    for flag in (*CHROMIUM_FLAGS, f"--window-size={width},{height}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver") or "chromedriver"), options=options)
    driver.set_page_load_timeout(60)
    return driver


def photograph(page: Path, out: Path, width: int = 1200, height: int = 800) -> None:
    """A screenshot of ``page`` in the system's headless Chromium."""
    driver = chromium(width, height)
    try:
        driver.get(page.as_uri())
        driver.execute_script("return !!window.sensorplanTree")
        driver.save_screenshot(str(out))
    finally:
        driver.quit()


def main(folder: Path) -> int:
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as scratch:
        for picture in GALLERY:
            if make(picture, folder / picture.name, Path(scratch)) != 0:
                return 1
        page = Path(scratch) / "page.html"
        if make(PAGE, page, Path(scratch)) != 0:
            return 1
        if shutil.which("chromium") and shutil.which("chromedriver"):
            photograph(page, folder / PAGE.name)
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "docs" / "gallery"))
