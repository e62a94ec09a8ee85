"""``report.html`` in a real browser: headless Chromium (Debian packages ``chromium`` and
``chromium-driver``) driven by selenium.

The report is copied alone into an empty folder (so a link to a file next to it would
break), opened from ``file://``, and checked: every ``<img>`` loaded (``complete`` and
``naturalWidth > 0``), the console shows no error, the page requested nothing but itself and data URIs, and
every in-page link has its target.  Screenshots (the top of the page, and the whole page
at quarter scale) are written next to the copy; ``SYMSUSP_SCREENSHOTS=DIR`` copies them to
DIR.  Without Chromium the tests skip, saying why; ``.ci/run`` installs it and sets
``SYMSUSP_REQUIRE_BROWSER=1``, which turns a missing browser into a failure.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
from pathlib import Path

import pytest

CHROMIUM = ("chromium", "chromium-browser")
WIDTH = 1280
#: What the page reports about itself, evaluated in the browser after the load event.
PAGE_CHECKS = """
const images = Array.from(document.images);
return {
  images: images.map(i => ({alt: i.alt, complete: i.complete, width: i.naturalWidth})),
  broken: images.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt || i.src),
  dangling: Array.from(document.querySelectorAll('a[href^="#"]'))
    .map(a => a.getAttribute('href').slice(1))
    .filter(id => !document.getElementById(decodeURIComponent(id))),
  height: document.documentElement.scrollHeight,
};
"""


def _missing() -> str | None:
    """Why the browser test cannot run here (None if it can)."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "the selenium package is not installed (pip install -e '.[test]')"
    if not any(shutil.which(name) for name in CHROMIUM):
        return "chromium is not installed (apt-get install chromium chromium-driver)"
    if not shutil.which("chromedriver"):
        return "chromedriver is not installed (apt-get install chromium-driver)"
    return None


@pytest.fixture(scope="module")
def browser():
    why = _missing()
    if why:
        if os.environ.get("SYMSUSP_REQUIRE_BROWSER") == "1":
            pytest.fail(f"SYMSUSP_REQUIRE_BROWSER=1 but {why}")
        pytest.skip(f"no headless browser: {why}")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = next(shutil.which(n) for n in CHROMIUM if shutil.which(n))
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--hide-scrollbars", f"--window-size={WIDTH},1600"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    yield driver
    driver.quit()


def open_page(driver, html: Path) -> dict:
    """Load ``html``: the page's own report (:data:`PAGE_CHECKS`), the console messages and
    every request but the page itself and data URIs (from the DevTools network log)."""
    for log in ("browser", "performance"):
        driver.get_log(log)  # drop what an earlier page logged
    url = html.resolve().as_uri()
    driver.get(url)  # returns after the load event
    page = driver.execute_script(PAGE_CHECKS)
    page["console"] = driver.get_log("browser")
    page["errors"] = [m["message"] for m in page["console"] if m["level"] == "SEVERE"]
    events = [json.loads(e["message"])["message"] for e in driver.get_log("performance")]
    page["requests"] = [e["params"]["request"]["url"] for e in events
                        if e["method"] == "Network.requestWillBeSent"
                        and e["params"]["request"]["url"] not in (url,)
                        and not e["params"]["request"]["url"].startswith("data:")]
    return page


def screenshot(driver, path: Path, height: float, scale: float = 1.0) -> Path:
    """PNG of the page from the top, ``height`` CSS pixels tall, at ``scale``."""
    shot = driver.execute_cdp_cmd("Page.captureScreenshot", {
        "format": "png", "captureBeyondViewport": True,
        "clip": {"x": 0, "y": 0, "width": WIDTH, "height": height, "scale": scale}})
    path.write_bytes(base64.b64decode(shot["data"]))
    target = os.environ.get("SYMSUSP_SCREENSHOTS")
    if target:
        Path(target).mkdir(parents=True, exist_ok=True)
        shutil.copy(path, Path(target) / path.name)
    return path


def test_the_checks_catch_a_broken_page(browser, tmp_path):
    """The checks can fail: a missing image, a console error, a dangling link and a file
    loaded from next to the page are all seen."""
    page = tmp_path / "broken.html"
    (tmp_path / "style.css").write_text("body { color: black }")
    page.write_text("<!doctype html><html><head><meta charset='utf-8'><title>t</title>"
                    "<link rel='stylesheet' href='style.css'></head>"
                    "<body><a href='#nowhere'>x</a><img alt='missing' src='missing.png'>"
                    "<script>console.error('deliberate error')</script></body></html>")
    seen = open_page(browser, page)
    assert seen["broken"] == ["missing"]
    assert any("deliberate error" in m for m in seen["errors"])
    assert any("missing.png" in m for m in seen["errors"])
    assert seen["dangling"] == ["nowhere"]
    assert sorted(Path(r).name for r in seen["requests"]) == ["missing.png", "style.css"]


@pytest.mark.slow
def test_the_report_renders_in_chromium(browser, quick_run, tmp_path):
    moved = tmp_path / "moved" / "report.html"
    moved.parent.mkdir()
    shutil.copy(quick_run / "report.html", moved)  # alone: no figures/ next to it
    page = open_page(browser, moved)
    figures = json.loads((quick_run / "results.json").read_text())["figures"]
    assert len(page["images"]) == len(figures) >= 15
    assert page["broken"] == []
    assert all(i["complete"] and i["width"] > 0 for i in page["images"])
    assert page["errors"] == [], page["console"]
    assert page["requests"] == []  # nothing fetched: every image is a data URI
    assert page["dangling"] == []
    assert {i["alt"] for i in page["images"]} == {f["caption"] for f in figures.values()}
    top = screenshot(browser, tmp_path / "report-top.png", 2400)
    whole = screenshot(browser, tmp_path / "report-whole.png", page["height"], scale=0.25)
    from matplotlib.image import imread

    pixels = imread(top)
    assert pixels.shape[:2] == (2400, WIDTH)
    assert pixels[..., :3].std() > 0.05  # not a blank page
    assert imread(whole).shape[0] == pytest.approx(page["height"] / 4, abs=2)
