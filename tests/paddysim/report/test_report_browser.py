"""report.html of a real run and a real suite, opened in headless Chromium (the system's
``chromium`` and ``chromium-driver``; ``make test`` installs them where apt can): its
tables are there, every image decodes, a screenshot comes out."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from paddysim.cli import main as paddysim_main

pytestmark = pytest.mark.slow

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")


@pytest.fixture(scope="module")
def browser():
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed "
                                    "(the dev extra: pip install -e '.[dev]')")
    if CHROMIUM is None or DRIVER is None:
        pytest.skip("no chromium / chromedriver on PATH: `make test` installs them with "
                    "apt-get (Debian packages chromium, chromium-driver) where it can")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--window-size=1280,2000"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)  # no driver download
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()


def _open(driver, path):
    driver.get(path.resolve().as_uri())
    return driver.execute_script(
        "return {tables: document.querySelectorAll('table').length,"
        " headers: [...document.querySelectorAll('th')].map(t => t.textContent),"
        " images: [...document.images].map(i => [i.complete, i.naturalWidth, i.alt]),"
        " remote: [...document.querySelectorAll('[src],[href]')].map("
        "   e => e.getAttribute('src') || e.getAttribute('href'))"
        "   .filter(u => /^[a-z]+:\\/\\//i.test(u))}")


def _screenshot(driver, path):
    assert driver.save_screenshot(str(path))
    shot = cv2.imread(str(path))
    assert shot is not None and shot.shape[0] > 100 and shot.shape[1] > 100
    assert float(np.std(shot)) > 5  # not a blank page


def test_a_run_page_in_a_browser(tmp_path, browser):
    out = tmp_path / "run"
    assert paddysim_main(["run", "scenario", "crossing_farmer", "--frames", "20",
                          "--detector", "oracle", "--quiet", "--out", str(out)]) == 0
    page = _open(browser, out / "report.html")
    assert page["tables"] >= 6 and page["remote"] == []
    for name in ("MOTA", "IDF1", "HOTA", "IDSW", "mIoU", "stage", "min distance (m)"):
        assert name in page["headers"], name
    alts = [alt for _, _, alt in page["images"]]
    assert "iou_per_frame.png" in alts and "track_timeline.png" in alts
    assert any("closest" in a for a in alts) and any("first detected" in a for a in alts)
    assert all(done and width > 0 for done, width, _ in page["images"]), page["images"]
    # the thumbnails are frames of the video, not the grey stand-in
    assert "no video in this folder" not in browser.page_source
    _screenshot(browser, tmp_path / "run.png")


def test_a_suite_page_and_its_scenario_pages_in_a_browser(tmp_path, browser, make_scenario):
    make_scenario({"seed": 3, "duration": 0.5,
                   "camera": {"rate": 10, "width": 160, "height": 120},
                   "transplanter": {"speed": 0.7, "start_pass": 2, "start_along": 10.0},
                   "actors": [{"kind": "farmer", "height": 1.7, "start": [8.0, -1.0],
                               "heading": 90}],
                   "expect": {"tracking.IDSW": {"max": 0}, "detection.mIoU": {"min": 0.5}}},
                  name="tiny_report")
    out = tmp_path / "suite"
    assert paddysim_main(["suite", "--scenarios", str(tmp_path / "tiny_report.yaml"),
                          "--detector", "oracle", "--quiet", "--out", str(out)]) == 0
    page = _open(browser, out / "report.html")
    assert {"scenario", "tracking.IDSW", "detection.mIoU", "result"} <= set(page["headers"])
    assert page["remote"] == []
    browser.find_element("link text", "tiny_report").click()
    run = browser.execute_script(
        "return [location.pathname, [...document.images].map(i => i.naturalWidth)]")
    assert run[0].endswith("/tiny_report/report.html")
    assert run[1] and all(w > 0 for w in run[1])
    _screenshot(browser, tmp_path / "suite.png")


def test_a_benchmark_page_in_a_browser(tmp_path, browser):
    from report_folders import make_benchmark

    from paddysim.report import write_report

    folder = make_benchmark(tmp_path / "bench")
    write_report(folder)
    page = _open(browser, folder / "report.html")
    assert page["remote"] == []
    assert {"condition", "recall", "case", "collision_rate"} <= set(page["headers"])
    (thumb,) = [img for img in page["images"] if "crossing_near_mid seed 1" in img[2]]
    assert thumb[0] and thumb[1] > 0  # the critical moment's JPEG decoded
    _screenshot(browser, tmp_path / "benchmark.png")
