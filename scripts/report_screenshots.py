"""Screenshots of diagnosis report pages (`gimbal diagnose --report`) in headless Chromium, for the
README: the top of each page, as a laptop shows it. Usage:

    .venv/bin/python scripts/report_screenshots.py REPORT.html OUT.png [REPORT.html OUT.png ...]
"""

import argparse
import pathlib
import shutil

from selenium import webdriver
from selenium.webdriver.chrome.service import Service

WIDTH = 1100


def browser(height):
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    for flag in ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 f"--window-size={WIDTH},{height}"]:
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"),
                            options=options)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pairs", nargs="+", help="REPORT.html OUT.png, repeated")
    parser.add_argument("--height", type=int, default=1700, help="pixels of the page's top to keep")
    args = parser.parse_args()
    if len(args.pairs) % 2:
        parser.error("give pairs of REPORT.html OUT.png")
    driver = browser(args.height)
    try:
        for page, png in zip(args.pairs[::2], args.pairs[1::2]):
            driver.get(pathlib.Path(page).resolve().as_uri())
            errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
            if errors:
                raise SystemExit(f"{page}: the page logged errors: {errors}")
            driver.save_screenshot(png)
            print(f"  {png}")
    finally:
        driver.quit()


if __name__ == "__main__":
    main()
