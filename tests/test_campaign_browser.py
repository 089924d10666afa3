"""The campaign page (emc.campaign.page) in a real headless Chromium, opened from disk as a
user would: every run is listed, the family, reason, time/bound and text filters hide the
right rows and update the "N of M runs shown" count, header clicks sort (numbers as
numbers, blanks last, toggling direction), and every thumbnail loads.

Needs Debian's chromium and chromium-driver (`apt-get install -y chromium chromium-driver`)
and selenium; skipped without them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("selenium")

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
    pytest.skip("needs /usr/bin/chromium and /usr/bin/chromedriver (apt-get install -y chromium chromium-driver)",
                allow_module_level=True)

import cv2  # noqa: E402
from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.support.ui import Select, WebDriverWait  # noqa: E402
from test_campaign_report import campaign_records  # noqa: E402

from emc.campaign.page import write_index  # noqa: E402

THUMB_SOURCE_SIZE = (120, 90)  # width, height of the end pictures written for the test
WINDOW_SIZE = (1400, 1000)
WAIT_S = 10.0
RECORDS = campaign_records()
ALL_RUNS = [r["run"] for r in RECORDS]


@pytest.fixture(scope="module")
def page_url(tmp_path_factory) -> str:
    """The page of RECORDS, with a real end picture for every run that has one."""
    out_dir = tmp_path_factory.mktemp("campaign")
    (out_dir / "runs").mkdir()
    width, height = THUMB_SOURCE_SIZE
    for index, record in enumerate(RECORDS):
        if record["files"]["png"]:
            picture = np.full((height, width, 3), (40 * index, 160, 90), dtype=np.uint8)
            assert cv2.imwrite(str(out_dir / record["files"]["png"]), picture)
    return write_index(RECORDS, out_dir).as_uri()


@pytest.fixture(scope="module")
def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu",
                     f"--window-size={WINDOW_SIZE[0]},{WINDOW_SIZE[1]}"):
        options.add_argument(argument)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    yield driver
    driver.quit()


@pytest.fixture
def loaded(browser, page_url):
    """The browser on a freshly loaded page (no filter, no sort)."""
    browser.get(page_url)
    return browser


def visible_runs(driver) -> list[str]:
    """data-run of the rows a user sees, top to bottom."""
    return [row.get_attribute("data-run") for row in driver.find_elements(By.CSS_SELECTOR, "#runs tr.run")
            if row.is_displayed()]


def shown_text(driver) -> str:
    return driver.find_element(By.ID, "shown").text


def test_the_table_lists_every_run_in_order(loaded):
    assert visible_runs(loaded) == ALL_RUNS
    assert shown_text(loaded) == f"{len(ALL_RUNS)} of {len(ALL_RUNS)} runs shown"


def test_the_family_filter_shows_only_that_family(loaded):
    family = Select(loaded.find_element(By.ID, "family"))
    family.select_by_value("escape")
    assert visible_runs(loaded) == ["escape-00000", "escape-00001", "escape-00002"]
    assert shown_text(loaded) == "3 of 6 runs shown"
    family.select_by_value("hospital_2019")
    assert visible_runs(loaded) == ["h2019-00000"]
    family.select_by_value("")
    assert visible_runs(loaded) == ALL_RUNS


def test_the_reason_filter_combines_with_the_family_filter(loaded):
    Select(loaded.find_element(By.ID, "reason")).select_by_value("collision")
    assert visible_runs(loaded) == ["hospital-00000"]
    assert shown_text(loaded) == "1 of 6 runs shown"
    Select(loaded.find_element(By.ID, "family")).select_by_value("escape")
    assert visible_runs(loaded) == []
    assert shown_text(loaded) == "0 of 6 runs shown"


def test_the_min_ratio_filter_hides_faster_runs_and_runs_without_a_bound(loaded):
    min_ratio = loaded.find_element(By.ID, "min-ratio")
    min_ratio.send_keys("1.4")  # ratios: 1.5, 1.2, 2.0, 1.25, none, 1.1
    assert visible_runs(loaded) == ["escape-00000", "escape-00002"]
    assert shown_text(loaded) == "2 of 6 runs shown"
    min_ratio.clear()
    min_ratio.send_keys("1.2")
    assert visible_runs(loaded) == ["escape-00000", "escape-00001", "escape-00002", "hospital-00000"]


def test_the_search_matches_run_ids_and_messages_ignoring_case(loaded):
    search = loaded.find_element(By.ID, "search")
    search.send_keys("ALERT")
    assert visible_runs(loaded) == ["hospital-00001"]
    search.clear()
    search.send_keys("h2019")
    assert visible_runs(loaded) == ["h2019-00000"]


def test_header_clicks_sort_numbers_both_ways_with_blanks_last(loaded):
    ratio_header = loaded.find_element(By.CSS_SELECTOR, '#runs th[data-key="ratio"]')
    ratio_header.click()
    ascending = ["h2019-00000", "escape-00001", "hospital-00000", "escape-00000", "escape-00002", "hospital-00001"]
    assert visible_runs(loaded) == ascending
    assert ratio_header.get_attribute("aria-sort") == "ascending"
    ratio_header.click()
    assert visible_runs(loaded) == ["escape-00002", "escape-00000", "hospital-00000", "escape-00001",
                                    "h2019-00000", "hospital-00001"]
    assert ratio_header.get_attribute("aria-sort") == "descending"
    # Sim times 30, 24, 40, 50, 1, 55: numerically, 1 comes first (as text it would not).
    loaded.find_element(By.CSS_SELECTOR, '#runs th[data-key="sim_time"]').click()
    assert visible_runs(loaded) == ["hospital-00001", "escape-00001", "escape-00000", "escape-00002",
                                    "hospital-00000", "h2019-00000"]
    assert ratio_header.get_attribute("aria-sort") is None
    # A filter keeps the sorted order.
    Select(loaded.find_element(By.ID, "family")).select_by_value("escape")
    assert visible_runs(loaded) == ["escape-00001", "escape-00000", "escape-00002"]


def test_every_thumbnail_loads_and_links_to_its_picture(loaded):
    expected = [r["files"]["png"] for r in RECORDS if r["files"]["png"]]
    thumbs = loaded.find_elements(By.CSS_SELECTOR, "img.thumb")
    assert [t.get_attribute("src").rsplit("/", 2)[-2:] for t in thumbs] == [p.split("/") for p in expected]
    loaded.execute_script("window.scrollTo(0, document.body.scrollHeight);")  # lazy images load near view
    WebDriverWait(loaded, WAIT_S).until(lambda d: d.execute_script(
        "return Array.from(document.querySelectorAll('img.thumb')).every(i => i.complete && i.naturalWidth > 0);"))
    widths = loaded.execute_script("return Array.from(document.querySelectorAll('img.thumb'), i => i.naturalWidth);")
    assert widths == [THUMB_SOURCE_SIZE[0]] * len(expected)
    for thumb in thumbs:
        link = thumb.find_element(By.XPATH, "..")
        assert link.get_attribute("href") == thumb.get_attribute("src")
