"""Rendering: terminal/Markdown/HTML content, determinism, escaping, and the page in a
real headless Chromium (loads without console errors, sorts on a click, shows every entry)."""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from ivos_bench.leaderboard.ranking import rank
from ivos_bench.leaderboard.render import format_html, format_markdown, format_terminal, render
from ivos_bench.leaderboard.schema import entry_from_dict
from ivos_bench.leaderboard.store import load_entries, save_entry
from ivos_bench.resources import data_dir

BOARD = data_dir("leaderboard")


def measured(name: str, miou: float, **extra: Any) -> dict[str, Any]:
    return {"schema_version": 1, "name": name, "kind": "measured", "protocol": "hri",
            "dataset": {"name": "ivos", "fingerprint": "00ff00ff00ff00ff"},
            "segmenter": {"spec": "x"}, "package_version": "0.1.0", "date": "2026-12-15",
            "scores": {"scale": {"mIoU": miou}, "tasks": {"mIoU": miou / 2}}, **extra}


@pytest.fixture
def board(tmp_path: Path) -> Path:
    """The shipped entries plus measured ones, one with a hostile name."""
    folder = tmp_path / "board"
    shutil.copytree(BOARD, folder)
    save_entry(entry_from_dict(measured("Ours", 70.5, link="https://example.org/ours")), folder)
    evil = '<script>alert(1)</script> | "x"'
    save_entry(entry_from_dict(measured(evil, 20.0, description="<img src=x onerror=alert(2)>")),
               folder)
    return folder


def test_terminal_and_markdown_show_every_entry(board: Path) -> None:
    items = load_entries(board)
    tables = rank(items)
    text, md = format_terminal(tables), format_markdown(tables)
    for item in items:
        assert item.entry.name in text
    assert "ivos / hri / scale (dataset 00ff00ff00ff)" in md
    scale = md.split("## ivos / hri / scale")[1].split("## ")[0]
    rows = [line for line in scale.splitlines() if line.startswith("| ") and "method" not in line]
    assert [r.split(" | ")[1] for r in rows][:2] == ["[Ours](https://example.org/ours)",
                                                     "[MotAdapt-2](https://github.com/MSiam/motion_adaptation)"]
    assert "\\| \"x\"" in scale  # the pipe of the hostile name is escaped, not a column
    assert all(r.count(" | ") == rows[0].count(" | ") for r in rows)
    assert "77.3*" in md and "derived as (J-Mean + F-Mean) / 2" in md


def test_html_is_self_contained_escaped_and_deterministic(board: Path, tmp_path: Path) -> None:
    paths = render(board, tmp_path / "out")
    assert [p.name for p in paths] == ["leaderboard.md", "index.html"]
    page = paths[1].read_text()
    assert "<script>alert(1)</script>" not in page and "<img src=x" not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    # nothing is fetched: no external URL in src/href other than entry links, a strict CSP
    assert not re.search(r'(src|href)="(?!#|https://(github\.com/MSiam|example\.org))', page)
    assert "default-src 'none'" in page
    assert page.count("<svg") == len(rank(load_entries(board)))
    again = render(board, tmp_path / "out2")
    assert [p.read_bytes() for p in again] == [p.read_bytes() for p in paths]
    assert format_html([]).count("<table") == 0


# --------------------------------------------------------------------------- browser


def _chromium() -> tuple[str, str] | None:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


@pytest.fixture
def browser(tmp_path: Path) -> Iterator[Any]:
    found = _chromium()
    if found is None:
        if os.environ.get("CI"):
            pytest.fail("CI is set but chromium/chromedriver are missing (see .ci/run)")
        pytest.skip("chromium and chromedriver are not installed "
                    "(apt-get install chromium chromium-driver)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = found[0]
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-dev-shm-usage", f"--user-data-dir={tmp_path / 'profile'}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(found[1]), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def test_page_in_headless_chromium(board: Path, tmp_path: Path, browser: Any) -> None:
    from selenium.webdriver.common.by import By

    page = render(board, tmp_path / "site")[1]
    browser.get(page.as_uri())
    errors = [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
    assert errors == [], errors

    items = load_entries(board)
    tables = rank(items)
    sections = browser.find_elements(By.CSS_SELECTOR, "section[data-table]")
    assert [s.get_attribute("data-table") for s in sections] == [t.key for t in tables]
    shown = {r.get_attribute("data-entry")
             for r in browser.find_elements(By.CSS_SELECTOR, "tbody tr")}
    assert shown == {i.id for i in items}, "every entry appears in some table"
    for section, table in zip(sections, tables, strict=True):
        assert len(section.find_elements(By.CSS_SELECTOR, "tbody tr")) == len(table.rows)
        assert len(section.find_elements(By.CSS_SELECTOR, "svg rect")) == \
            sum(r.value is not None for r in table.rows)
    assert browser.execute_script("return document.title") == "ivos-bench leaderboard"
    # the hostile name is shown as text, not run
    assert any('<script>alert(1)</script> | "x"' in s.text for s in sections)

    davis = next(s for s in sections
                 if s.get_attribute("data-table") == "davis-2016/unsupervised/val")

    def column(name: str) -> list[str]:
        heads = [h.text.strip(" ▲▼") for h in davis.find_elements(By.CSS_SELECTOR, "thead th")]
        i = heads.index(name)
        return [r.find_elements(By.TAG_NAME, "td")[i].text
                for r in davis.find_elements(By.CSS_SELECTOR, "tbody tr")]

    def click(name: str) -> None:
        for th in davis.find_elements(By.CSS_SELECTOR, "thead th"):
            if th.text.strip(" ▲▼") == name:
                th.click()
                return
        raise AssertionError(name)

    assert column("method")[0] == "MotAdapt-2"
    click("method")
    names = column("method")
    assert names == sorted(names, key=str.lower)
    click("method")
    assert column("method") == sorted(names, key=str.lower, reverse=True)
    click("J-Recall")  # higher is better: the first click puts the best on top
    recall = [float(v) for v in column("J-Recall")]
    assert recall == sorted(recall, reverse=True) and column("method")[0] == "ARP"
    click("F-Decay")  # lower is better: the first click puts the lowest on top
    assert [float(v) for v in column("F-Decay")] == sorted(float(v) for v in column("F-Decay"))
    click("#")
    assert column("#") == [str(i) for i in range(1, 10)]
    assert browser.get_log("browser") == []
