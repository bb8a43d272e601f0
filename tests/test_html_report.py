"""The diagnosis report (`gimbal diagnose --report`, issue 19) in a real browser: Debian's
headless Chromium driven by Selenium through Debian's chromedriver. Each page must load with no
console error, carry every curve of every plot (counted in the DOM), a findings row per finding
of the JSON printed beside it, show a curve's value under the pointer, zoom on a band, and print
to A4 without a plot cut across pages. Bad data gives a page that says what was refused."""

import base64
import io
import json
import re
import shutil
import subprocess

import numpy as np
import pytest
from pypdf import PdfReader
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.actions.action_builder import ActionBuilder
from selenium.webdriver.common.print_page_options import PrintOptions

from conftest import ROOT

GIMBAL = ROOT / "target" / "release" / "gimbal"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"


def read_csv(path):
    """A CSV's columns by name, its `#` comment lines skipped."""
    lines = [line for line in open(path) if not line.startswith("#")]
    return np.genfromtxt(lines, delimiter=",", names=True)


def measured_frf():
    """The embedded response's columns by name."""
    return read_csv(ROOT / "data" / "measured_frf.csv")


def diagnose(*args, ok=True):
    out = subprocess.run([str(GIMBAL), "diagnose", *map(str, args), "--json"], capture_output=True, text=True,
                         cwd=ROOT)
    assert (out.returncode == 0) == ok, out.stderr
    return json.loads(out.stdout) if ok else out.stderr


@pytest.fixture(scope="module")
def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    for flag in ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--window-size=1200,1000"]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield driver
    driver.quit()


def load(browser, path):
    """Open the page; returns the console messages it logged."""
    browser.get(path.as_uri())
    browser.execute_script("return document.readyState")
    return browser.get_log("browser")


@pytest.fixture(scope="module")
def frf_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("frf") / "report.html"
    result = diagnose("data/measured_frf.csv", "--report", out)
    return out, result


@pytest.fixture(scope="module")
def record_report(tmp_path_factory):
    """The embedded open-loop record with two faults a logger makes: the current clipped at 60 %
    of its peak, and a dropout of 60 samples."""
    folder = tmp_path_factory.mktemp("record")
    data = read_csv(ROOT / "data" / "open_loop_steps.csv")
    limit = 0.6 * np.max(np.abs(data["current"]))
    data["current"] = np.clip(data["current"], -limit, limit)
    data = np.delete(data, np.s_[900:960])
    path = folder / "faulty_steps.csv"
    with open(path, "w") as f:
        f.write(",".join(data.dtype.names) + "\n")
        for row in data:
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    out = folder / "report.html"
    result = diagnose(path, "--report", out)
    return out, result, limit


def series_per_panel(browser, chart):
    return browser.execute_script(
        "return Array.from(document.querySelectorAll('#' + arguments[0] + ' g.panel'))"
        ".map(p => Array.from(p.querySelectorAll('polyline.series')).map(l => l.dataset.label))", chart)


def test_the_frf_page_loads_clean_with_every_series(browser, frf_report):
    path, _ = frf_report
    assert load(browser, path) == []
    html = path.read_text()
    assert not re.search(r"""(src|href)=["']https?:""", html), "nothing is fetched from the network"
    panels = series_per_panel(browser, "frf")
    model = ["measured", "baseline model", "extended model"]
    assert panels == [model, model, ["coherence"]]
    for quantity, unit in [("gain", "dB"), ("phase", "deg"), ("coherence", "1"), ("frequency", "Hz")]:
        assert f"{quantity} ({unit})" in browser.find_element("id", "frf").text
    points = browser.execute_script(
        "return document.querySelector('#frf polyline.series').getAttribute('points').trim().split(/\\s+/).length")
    assert points == len(measured_frf())


def test_the_findings_table_holds_the_jsons_values(browser, frf_report):
    path, result = frf_report
    load(browser, path)
    rows = browser.execute_script(
        "return Array.from(document.querySelectorAll('table.findings tbody tr')).map(r => ({"
        "effect: r.querySelector('.effect').textContent,"
        "values: Object.fromEntries(Array.from(r.cells[1].querySelectorAll('.value'))"
        "  .map(v => [v.dataset.name, [Number(v.dataset.value), v.textContent]])),"
        "plant: Object.fromEntries(Array.from(r.cells[2].querySelectorAll('.value'))"
        "  .map(v => [v.dataset.name, Number(v.dataset.value)]))}))")
    assert len(result["findings"]) >= 2
    assert [r["effect"] for r in rows] == [f["effect"] for f in result["findings"]]
    for row, finding in zip(rows, result["findings"]):
        assert set(row["values"]) == set(finding["params"])
        for name, value in finding["params"].items():
            shown, text = row["values"][name]
            assert shown == value
            assert float(text) == pytest.approx(value, rel=1e-4, abs=5e-6)  # as the text report rounds
        assert row["plant"] == finding["plant_parameters"]
    calibrated = browser.execute_script(
        "return Array.from(document.querySelectorAll('table.calibrated tbody tr')).map(r => r.cells[0].textContent)")
    assert calibrated == [p["name"] for p in result["uncertainty"]["parameters"]]
    cells = browser.execute_script("return document.querySelectorAll('table.heatmap tbody td').length")
    assert cells == len(calibrated) ** 2


def pointer_at(browser, chart, panel, series, index):
    """Client coordinates of a curve's `index`-th point, and its values."""
    return browser.execute_script("""
        const panel = document.querySelectorAll('#' + arguments[0] + ' g.panel')[arguments[1]];
        const line = panel.querySelectorAll('polyline.series')[arguments[2]];
        const xy = line.getAttribute('data-xy').trim().split(/\\s+/).map(Number);
        const point = line.points.getItem(arguments[3]);
        const svg = line.ownerSVGElement, p = svg.createSVGPoint();
        p.x = point.x; p.y = point.y;
        const c = p.matrixTransform(line.getScreenCTM());
        return [c.x, c.y, xy[2 * arguments[3]], xy[2 * arguments[3] + 1]];""", chart, panel, series, index)


def hover(browser, x, y):
    actions = ActionBuilder(browser)
    actions.pointer_action.move_to_location(int(round(x)), int(round(y)))
    actions.perform()
    return browser.execute_script(
        "const r = document.querySelector('.readout:not([hidden])'); return r ? r.textContent : null")


def shown_number(readout, prefix):
    line = next(l for l in readout.splitlines() if l.startswith(prefix))
    return float(line[len(prefix):].split()[0])


def test_hovering_a_point_shows_its_value(browser, frf_report):
    path, _ = frf_report
    load(browser, path)
    browser.execute_script("document.getElementById('frf').scrollIntoView()")
    measured = measured_frf()
    for panel, column in [(0, "mag_db"), (1, "phase_deg")]:
        x, y, f, value = pointer_at(browser, "frf", panel, 0, 100)
        readout = hover(browser, x, y)
        assert readout, "a read-out shows"
        assert f == pytest.approx(measured["freq_hz"][100], rel=1e-6)
        assert value == pytest.approx(measured[column][100], rel=1e-6)
        assert shown_number(readout, "frequency ") == pytest.approx(f, rel=1e-3)
        assert shown_number(readout, "measured: ") == pytest.approx(value, rel=1e-3, abs=1e-3)
        assert "dB" in readout if panel == 0 else "deg" in readout


def test_a_drag_zooms_on_a_band_and_a_double_click_restores(browser, frf_report):
    path, _ = frf_report
    load(browser, path)
    browser.execute_script("document.getElementById('frf').scrollIntoView()")
    x0, y0, _, _ = pointer_at(browser, "frf", 0, 0, 60)
    x1, _, _, _ = pointer_at(browser, "frf", 0, 0, 120)
    ActionChains(browser).move_by_offset(0, 0).perform()
    actions = ActionBuilder(browser)
    actions.pointer_action.move_to_location(int(x0), int(y0)).pointer_down().move_to_location(int(x1), int(y0)) \
        .pointer_up()
    actions.perform()
    transform = browser.execute_script("return document.querySelector('#frf g.zoomed').getAttribute('transform')")
    assert transform.startswith("translate(") and "scale(" in transform
    visible = browser.execute_script(
        "return Array.from(document.querySelectorAll('#frf .xtick')).filter(t => t.style.display !== 'none')"
        ".map(t => Number(t.textContent))")
    f = measured_frf()["freq_hz"]
    assert visible and min(visible) >= f[60] * 0.95 and max(visible) <= f[120] * 1.05, visible
    x, y, _, value = pointer_at(browser, "frf", 0, 0, 90)
    assert shown_number(hover(browser, x, y), "measured: ") == pytest.approx(value, rel=1e-3, abs=1e-3)
    ActionChains(browser).double_click().perform()
    assert browser.execute_script("return document.querySelector('#frf g.zoomed').getAttribute('transform')") == ""


def pdf_pages(browser):
    options = PrintOptions()
    options.page_width, options.page_height = 21.0, 29.7
    pdf = PdfReader(io.BytesIO(base64.b64decode(browser.print_page(options))))
    return [page.extract_text() for page in pdf.pages]


def test_printing_to_a4_cuts_no_plot(browser, frf_report, record_report):
    for path in [frf_report[0], record_report[0]]:
        load(browser, path)
        pages = pdf_pages(browser)
        figures = browser.execute_script("return document.querySelectorAll('figure.chart').length")
        assert figures >= 1 and len(pages) >= 2
        for k in range(1, figures + 1):
            top = [n for n, text in enumerate(pages) if f"Figure {k}." in text]
            bottom = [n for n, text in enumerate(pages) if f"Figure {k}:" in text]
            assert top and top == bottom, (path.name, k, top, bottom)


def test_a_record_page_marks_the_datas_faults(browser, record_report):
    path, result, limit = record_report
    assert load(browser, path) == []
    panels = series_per_panel(browser, "record-1")
    model = ["measured", "baseline model", "extended model"]
    assert panels == [["recorded command"], model, model]
    kinds = {f["kind"] for f in result["records"][0]["data_findings"]}
    assert {"clipped", "gap"} <= kinds, kinds
    current = browser.execute_script("""
        const panel = document.querySelectorAll('#record-1 g.panel')[2];
        return {dots: (panel.querySelector('path.dots') || {getAttribute: () => ''}).getAttribute('d'),
                levels: panel.querySelectorAll('line.level').length,
                gaps: panel.querySelectorAll('rect.band-data').length,
                notes: Array.from(panel.querySelectorAll('text.note')).map(t => t.textContent)}""")
    assert current["dots"].count("M") >= 10, "the clipped samples are marked"
    clipped = next(f for f in result["records"][0]["data_findings"] if f["kind"] == "clipped")
    limits = 2 if "limit" in clipped else sum(v is not None for v in clipped["limits"])
    assert clipped.get("limits", [None, None])[1] == pytest.approx(limit, rel=1e-3) or "limit" in clipped
    assert current["levels"] == limits and current["gaps"] == 1
    assert any("clipped" in n for n in current["notes"])
    assert "gap: no samples" in browser.find_element("css selector", "ul.data-findings").text


def test_bad_data_gives_a_page_that_says_what_was_refused(browser, tmp_path):
    broken = tmp_path / "broken.csv"
    broken.write_text("time,u_cmd,theta\n0,0,0\n0.01,zero,0\n")
    out = tmp_path / "report.html"
    stderr = diagnose(broken, "--report", out, ok=False)
    assert load(browser, out) == []
    page = browser.find_element("tag name", "main").text
    assert "Diagnosis refused" in page and "broken.csv" in page
    message = stderr.removeprefix("error: ").strip()
    assert message in browser.find_element("css selector", "pre.error").text
    assert browser.execute_script("return document.querySelectorAll('figure.chart').length") == 0


def test_a_file_that_cannot_be_written_leaves_a_page_that_says_so_not_a_result(browser, tmp_path):
    """The page is written last: when --write-params fails after the diagnosis ran, the command
    fails and its page says what could not be written, with no result on it."""
    out = tmp_path / "report.html"
    unwritable = tmp_path / "no such folder" / "calibrated.ssv"
    stderr = diagnose(ROOT / "data" / "measured_frf.csv", "--write-params", unwritable, "--report", out, ok=False)
    assert load(browser, out) == []
    page = browser.find_element("tag name", "main").text
    assert "Diagnosis not completed" in page and "Diagnosis refused" not in page
    message = stderr.removeprefix("error: ").strip()
    assert "no such folder" in message and message in browser.find_element("css selector", "pre.error").text
    assert browser.execute_script("return document.querySelectorAll('figure.chart').length") == 0


def test_the_page_carries_its_provenance_and_the_calibrated_ssv(browser, frf_report):
    path, result = frf_report
    load(browser, path)
    command = browser.find_element("css selector", "pre.command").text
    assert "diagnose data/measured_frf.csv" in command and "--report" in command
    link = browser.find_element("css selector", "ul.sources a").get_attribute("href")
    assert link == (ROOT / "data" / "measured_frf.csv").as_uri()
    href = browser.find_element("css selector", "a[download='calibrated_plant.ssv']").get_attribute("href")
    ssv = base64.b64decode(href.split(",", 1)[1]).decode()
    for name, value in result["extended_parameters"].items():
        assert f'name="{name}"' in ssv
    embedded = browser.find_element("css selector", "a[download='diagnosis.json']").get_attribute("href")
    assert json.loads(base64.b64decode(embedded.split(",", 1)[1])) == result


def test_low_coherence_points_are_marked_and_shaded(browser, tmp_path):
    """The embedded response with the coherence of 20 points lowered to 0.5, as a disturbance
    in a band would leave it."""
    lines = open(ROOT / "data" / "measured_frf.csv").read().splitlines()
    header = next(k for k, line in enumerate(lines) if not line.startswith("#"))
    out_lines = lines[:header + 1]
    for k, line in enumerate(lines[header + 1:]):
        cells = line.split(",")
        if 60 <= k < 80:
            cells[3] = "0.5"
        out_lines.append(",".join(cells))
    path = tmp_path / "disturbed.csv"
    path.write_text("\n".join(out_lines) + "\n")
    report = tmp_path / "report.html"
    result = diagnose(path, "--report", report)
    assert load(browser, report) == []
    [finding] = result["data_findings"]
    assert finding["kind"] == "low_coherence" and finding["points"] == 20
    marks = browser.execute_script("""
        return Array.from(document.querySelectorAll('#frf g.panel')).map(p => ({
            dots: Array.from(p.querySelectorAll('path.dots')).map(d => d.getAttribute('d').split('M').length - 1),
            bands: p.querySelectorAll('rect.band-data').length}))""")
    assert [m["dots"] for m in marks] == [[20], [20], [20]]
    assert all(m["bands"] == 1 for m in marks)
    assert "low coherence (0.50 at worst) at 20 point(s)" in browser.find_element("css selector", "ul.data-findings").text
