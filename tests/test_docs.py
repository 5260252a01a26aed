"""The documentation site: it builds with warnings as errors, its generated tables list exactly what the code
holds, its internal links resolve, its pages load in a browser, and its gallery's pictures are reproducible.

The site is built once per session (a module fixture) from a copy of docs/ in pytest's temporary folder, whose
siblings (shadeview/, benchmarks/, tests/, ...) are links into the checkout, so sphinx-gallery's generated
folders and the build never land in the checkout. Needs the ``docs`` extra (sphinx and its extensions).
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from conftest import require

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

import tables  # noqa: E402  (docs/_ext/tables.py: importable without Sphinx)

LINKED = ("shadeview", "shaders", "benchmarks", "meshes", "tests", "pyproject.toml", "README.md")


def _has_sphinx() -> bool:
    return all(importlib.util.find_spec(m) for m in ("sphinx", "myst_parser", "furo", "sphinx_gallery", "sphinxarg"))


# --- the build ----------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The built HTML folder; the build's time and log on ``site.log``."""
    require(_has_sphinx(), 'needs the docs extra: pip install -e ".[docs]"')
    top = tmp_path_factory.mktemp("site")
    shutil.copytree(ROOT / "docs", top / "docs", ignore=shutil.ignore_patterns("_build", "auto_examples", "__pycache__"))
    for name in LINKED:
        (top / name).symlink_to(ROOT / name)
    out = top / "html"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SHADEVIEW_EXAMPLES_OUT": str(tmp_path_factory.mktemp("pictures"))}
    started = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", str(top / "docs"), str(out)],
                       capture_output=True, text=True, env=env, timeout=600)
    seconds = time.perf_counter() - started
    assert r.returncode == 0, f"the site did not build with -W:\n{r.stdout[-3000:]}\n{r.stderr[-6000:]}"
    print(f"the site built in {seconds:.1f} s")
    return out


def test_the_site_builds_with_warnings_as_errors(site):
    for page in ("index.html", "getting-started.html", "shading.html", "internals.html", "guide/viewer.html",
                 "internals/readme-map.html",
                 "auto_examples/index.html", "reference/api.html", "reference/cli.html", "reference/limits.html"):
        assert (site / page).is_file(), page


# --- reading the built pages --------------------------------------------------------------------------------------

class _Page(HTMLParser):
    """Every table's rows (cells' text), every link and image, every element id of one HTML page."""

    def __init__(self):
        super().__init__()
        self.tables, self.links, self.ids, self.text = [], [], set(), []
        self._row = self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []
        elif tag == "a" and a.get("href"):
            self.links.append(a["href"])
        elif tag in ("img", "script", "link") and (a.get("src") or a.get("href")):
            self.links.append(a.get("src") or a.get("href"))

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(" ".join("".join(self._cell).split()))
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.tables[-1].append(self._row)
            self._row = None

    def handle_data(self, data):
        self.text.append(data)
        if self._cell is not None:
            self._cell.append(data)


def read(path: Path) -> _Page:
    p = _Page()
    p.feed(path.read_text(encoding="utf-8"))
    return p


def table_with(page: _Page, first_header: str) -> list[list[str]]:
    """The body rows of the page's table whose first header cell is ``first_header``."""
    for t in page.tables:
        if t and t[0] and t[0][0] == first_header:
            return t[1:]
    raise AssertionError(f"no table headed {first_header!r}")


# --- each table against the code ----------------------------------------------------------------------------------

def extensions_diff(site) -> set:
    shown = {(r[0], r[1]) for r in table_with(read(site / "reference" / "gltf-extensions.html"), "extension")}
    return shown ^ {(name, v[0]) for name, v in tables.gltf_extensions().items()}


def schema_diff(site) -> set:
    shown = {(r[0], r[1].strip("`")) for r in table_with(read(site / "reference" / "scene-schema.html"), "table")}
    return shown ^ {(t, k) for t, fields in tables.schema_tables().items() for k in fields}


def cli_diff(site) -> set:
    """Option strings the command-line page shows per subcommand, against build_parser()'s."""
    page = (site / "reference" / "cli.html").read_text(encoding="utf-8")
    diff = set()
    for command, options in tables.cli_options().items():
        start = page.find(f'id="{command}"')
        assert start >= 0, f"no section for {command}"
        end = min([page.find(f'id="{c}"', start + 1) for c in tables.cli_options() if page.find(f'id="{c}"', start + 1) > 0]
                  or [len(page)])
        shown = set(re.findall(r"(?<![\w-])(--?[a-z][a-z0-9-]*)", re.sub(r"<[^>]+>", " ", page[start:end])))
        diff |= {(command, o) for o in options if o not in shown}
    return diff


def limits_diff(site) -> set:
    shown = {(r[0], r[1]) for r in table_with(read(site / "reference" / "limits.html"), "constant")}
    # Found again here by a plain regular expression over the source, not by tables.py's AST walk.
    found = set()
    for path in (ROOT / "shadeview").rglob("*.py"):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        for name in re.findall(r"^([A-Z][A-Z0-9_]*)\s*(?::[^=\n]+)?=", path.read_text(encoding="utf-8"), re.M):
            if "MAX" in name.split("_"):
                found.add((name, module))
    return shown ^ found


def keys_diff(site) -> set:
    b = tables.bindings()
    shown = {(r[0], r[2]) for r in table_with(read(site / "reference" / "keys.html"), "key")}
    return shown ^ {(b.key_label(x), x.action) for x in b.BINDINGS}


def mutants_diff(site) -> set:
    shown = {r[0] for r in table_with(read(site / "reference" / "mutants.html"), "planted bug")}
    return shown ^ {m.name for m in tables.mutants()}


def api_diff(site) -> set:
    import shadeview

    shown = set(re.findall(r'id="shadeview\.(\w+)"', (site / "reference" / "api.html").read_text(encoding="utf-8")))
    return set(shadeview.__all__) - shown


def test_the_generated_tables_list_exactly_what_the_code_holds(site):
    for diff in (extensions_diff, schema_diff, cli_diff, limits_diff, keys_diff, mutants_diff, api_diff):
        assert diff(site) == set(), diff.__name__


def test_a_planted_extension_scene_key_or_option_breaks_the_comparison(site, monkeypatch):
    from shadeview.model import scene

    monkeypatch.setitem(tables.gltf_extensions(), "KHR_planted", ("implemented", "a planted extension", "none"))
    assert extensions_diff(site) == {("KHR_planted", "implemented")}
    monkeypatch.setitem(scene.MATERIAL_FIELDS, "planted", scene.MATERIAL_FIELDS["alpha"])
    assert schema_diff(site) == {("material", "planted")}

    import shadeview.cli as cli

    real = cli.build_parser

    def planted():
        p = real()
        sub = next(a for a in p._actions if a.__class__.__name__ == "_SubParsersAction")
        sub.choices["render"].add_argument("--planted-option")
        return p

    monkeypatch.setattr(cli, "build_parser", planted)
    assert cli_diff(site) == {("render", "--planted-option")}


def test_the_table_builders_follow_the_code(monkeypatch):
    """Without a build: what the builders emit follows a change of the code's tables."""
    from shadeview.model import scene

    monkeypatch.setitem(tables.gltf_extensions(), "KHR_planted", ("ignored", "planted", "nothing"))
    monkeypatch.setitem(scene.MATERIAL_FIELDS, "planted", scene.MATERIAL_FIELDS["alpha"])
    assert "`KHR_planted`" in tables.markdown(*tables.extension_rows())
    assert "| material | `planted` |" in tables.markdown(*tables.schema_rows())
    names = {name for _, name, _, _ in tables.limit_constants()}
    assert {"MAX_SESSIONS", "DEFAULT_MAX_FACES", "MAX_JOBS", "MAX_NESTING"} <= names
    assert not {n for n in names if n.startswith("_")}


# --- where the README went ---------------------------------------------------------------------------------------

def readme_map() -> list[tuple[str, str]]:
    """(heading, page) for each row of docs/internals/readme-map.md: a section of the old one-page README and
    the page of docs/ that holds it now."""
    text = (ROOT / "docs" / "internals" / "readme-map.md").read_text(encoding="utf-8")
    return re.findall(r"^\| #+ (.+?) \| \[[^\]]+\]\(\.\./([^)]+)\) \|$", text, re.M)


def _page_source(page: str) -> str:
    return (ROOT / "docs" / page).read_text(encoding="utf-8")


def unmapped(read=_page_source) -> list[tuple[str, str]]:
    """The map's rows whose page has no heading of that text (at any level)."""
    return [(h, p) for h, p in readme_map() if not re.search(rf"^#+ {re.escape(h)}$", read(p), re.M)]


def test_every_section_of_the_readme_map_is_a_heading_of_its_page():
    rows = readme_map()
    assert len(rows) >= 32, "the map lost rows: the old README had 32 sections"
    assert len({h for h, _ in rows}) == len(rows)
    assert unmapped() == []


def test_the_map_check_fails_on_a_heading_that_moved():
    """A page that loses a mapped heading (renamed here) fails the check above, and only its row."""
    heading, page = readme_map()[3]

    def renamed(p):
        return re.sub(rf"^(#+) {re.escape(heading)}$", r"\1 Renamed", _page_source(p), flags=re.M) if p == page \
            else _page_source(p)

    assert unmapped(renamed) == [(heading, page)]


# --- the Python on the pages runs ---------------------------------------------------------------------------------

# A page's sample names a file of the reader's own; it runs on one of the checkout's.
STAND_INS = {'"scene.toml"': '"benchmarks/hero.toml"'}


def python_samples() -> list[tuple[str, str]]:
    """(where, code) for each ```python block of the README and the site's hand-written pages."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    found = []
    for page in pages:
        if "_build" in page.parts or "auto_examples" in page.parts:
            continue
        text = page.read_text(encoding="utf-8")
        for m in re.finditer(r"```python\n(.*?)\n```", text, re.S):
            found.append((f"{page.relative_to(ROOT)}:{text.count(chr(10), 0, m.start()) + 1}", m.group(1)))
    return found


def test_the_pages_show_python_samples():
    where = [w.split(":")[0] for w, _ in python_samples()]
    assert "README.md" in where and "docs/guide/python-api.md" in where and len(where) >= 4


@pytest.mark.parametrize("where, code", python_samples(), ids=[w for w, _ in python_samples()])
def test_a_python_sample_of_a_page_runs(where, code):
    for name, stand_in in STAND_INS.items():
        code = code.replace(name, stand_in)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"{where}:\n{code}\n{r.stderr[-3000:]}"


# --- links --------------------------------------------------------------------------------------------------------

def test_internal_links_resolve(site):
    pages = {p: read(p) for p in site.rglob("*.html")}
    broken = []
    for path, page in pages.items():
        for link in page.links:
            u = urlparse(link)
            if u.scheme or link.startswith(("//", "mailto:", "javascript:")):
                continue
            target = path if not u.path else (path.parent / unquote(u.path)).resolve()
            if not target.exists():
                broken.append(f"{path.relative_to(site)}: {link}")
            elif u.fragment and target.suffix == ".html" and u.fragment not in pages[target].ids:
                broken.append(f"{path.relative_to(site)}: {link} (no such anchor)")
    assert not broken, "\n".join(broken[:30])


# --- in a browser -------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    chromium, driver_path = shutil.which("chromium"), shutil.which("chromedriver")
    require(chromium is not None and driver_path is not None, "needs chromium and chromium-driver")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--window-size=1200,900",
                 f"--user-data-dir={tempfile.mkdtemp(prefix='shadeview-docs-chromium-')}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_path), options=opts)
    yield driver
    driver.quit()


def open_page(browser, path: Path):
    browser.get_log("browser")  # drop what an earlier page logged
    browser.get(path.as_uri())
    browser.execute_script("window.scrollTo(0, document.body.scrollHeight)")  # lazy images load too
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        if browser.execute_script("return [...document.images].every(i => i.complete)"):
            break
        time.sleep(0.2)


@pytest.mark.parametrize("page", ["index.html", "auto_examples/index.html", "shading.html"])
def test_the_pages_load_every_image_and_log_no_error(site, browser, page):
    open_page(browser, site / page)
    images = browser.execute_script("return [...document.images].map(i => [i.currentSrc || i.src, i.naturalWidth])")
    assert images, "no image on the page"
    assert [src for src, width in images if not width] == []
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == []


# --- the gallery's pictures are reproducible ----------------------------------------------------------------------

@pytest.mark.parametrize("example", ["plot_hero", "plot_shadows", "plot_captions", "plot_diagram", "plot_illumination"])
def test_a_gallery_picture_equals_a_fresh_render_of_its_script(site, tmp_path, example):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "SHADEVIEW_EXAMPLES_OUT": str(tmp_path)}
    r = subprocess.run([sys.executable, str(ROOT / "docs" / "examples" / f"{example}.py")], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    (fresh,) = tmp_path.glob("*.png")
    shown = site / "_images" / f"sphx_glr_{example}_001.png"
    assert shown.read_bytes() == fresh.read_bytes()
