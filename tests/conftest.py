"""Shared fixtures: one renderer per GL backend, the sample meshes, strict mode,
the tiers' markers (put on each test from what it uses; README, "Tests"), the
reference's disk cache, and the suite's own hygiene (nothing written outside
pytest's temporary folders and its cache, no test above ``MAX_TEST_RSS_MB`` of
resident memory). Under pytest-xdist each worker has its own renderers; the
memory figures come back to the controller in the reports."""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

ROOT = Path(__file__).resolve().parent.parent

# A load on a machine busy with other work can outlast the progress line's second; the tests that count stderr's
# lines must not see it. The progress test sets 0 itself.
os.environ.setdefault("SHADEVIEW_PROGRESS_AFTER", "60")

# .ci/run sets this: there a missing OSMesa or Xvfb is a failure, never a skip.
STRICT = os.environ.get("SHADEVIEW_TEST_STRICT") == "1"

# Every backend a framebuffer test runs on; ``--backends egl`` (or SHADEVIEW_TEST_BACKENDS=egl) keeps some:
# the mutation check (tests/mutation.py) runs its quick passes on EGL alone.
BACKENDS = ("egl", "osmesa")

# The tiers (README, "Tests"): markers each test gets from the fixtures it uses or the file it is in.
GL_FIXTURES = {"renderer", "egl_renderer", "osmesa_renderer"}
FIXTURE_MARKS = {"browser": {"browser", "page"}, "window": {"display"}}
META_FILES = {"test_lint.py", "test_readme.py", "test_mutation.py", "test_written_once.py"}
# Slow: the tests named in tests/slow_tests.txt, measured over 2 s of CPU on EGL (tests/slow_tests.py writes
# it from a run's --time-log); an OSMesa case is slow where its EGL twin is.
SLOW_LIST = Path(__file__).with_name("slow_tests.txt")
SLOW = frozenset(line.strip() for line in (SLOW_LIST.read_text().splitlines() if SLOW_LIST.exists() else ())
                 if line.strip() and not line.startswith("#"))

# What one test may add to the process's resident memory (its peak less the
# resident memory it started with, after freed memory went back to the system):
# a fresh process starts near 150 MB, so a test that passes this bound would
# take a process past 600 MB on its own. The largest test adds 270 to 350 MB
# (README, "Tests"); the figures are printed at the end of every run.
MAX_TEST_RSS_MB = 450

# Hypothesis keeps no example database (the tests are derandomized) and its
# other caches live in a temporary folder, not .hypothesis/ in the checkout.
settings.register_profile("shadeview", database=None)
settings.load_profile("shadeview")
_HYPOTHESIS_HOME = tempfile.mkdtemp(prefix="shadeview-hypothesis-")
set_hypothesis_home_dir(_HYPOTHESIS_HOME)


def require(available: bool, reason: str) -> None:
    """Skip when ``available`` is false, or fail under SHADEVIEW_TEST_STRICT (CI)."""
    if available:
        return
    if STRICT:
        pytest.fail(f"{reason} (SHADEVIEW_TEST_STRICT=1: CI must have it)")
    pytest.skip(reason)


def sample_mesh(name: str) -> Path:
    """A mesh shipped in meshes/ (the sample models are listed in meshes/SOURCES.md)."""
    return ROOT / "meshes" / name


@pytest.fixture(scope="session")
def artifacts(tmp_path_factory) -> Path:
    """Where failing tests leave pictures: pytest's temporary folder, named in the failure."""
    return tmp_path_factory.mktemp("artifacts")


def _peak_rss_mb() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return 0.0


def _reset_peak_rss() -> bool:
    try:  # Linux resets the high-water mark when "5" is written here
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _rss_now_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _trim() -> None:
    """Hand freed heap memory back to the system (glibc keeps it otherwise), so each
    test starts from what the process really holds."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def _cpu_seconds() -> float:
    """This process's CPU time and that of the subprocesses it waited for: a test's cost, whatever else
    shares the cores (wall time is not, on a machine that others share)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


@pytest.fixture(autouse=True)
def _rss_bound(request):
    _trim()
    measured = _reset_peak_rss()
    start = _rss_now_mb()
    cpu, wall = _cpu_seconds(), time.perf_counter()
    yield
    log = request.config.getoption("time_log")
    if log:  # tests/slow_tests.py reads it
        with open(log, "a") as fh:
            fh.write(f"{_cpu_seconds() - cpu:.3f} {time.perf_counter() - wall:.3f} {request.node.nodeid}\n")
    if measured:
        peak = _peak_rss_mb()
        request.node.user_properties.append(("shadeview_rss", (start, peak)))  # to xdist's controller too
        log = request.config.getoption("rss_log")
        if log:
            with open(log, "a") as fh:
                fh.write(f"{start:.0f} {peak:.0f} {request.node.nodeid}\n")
        assert peak - start <= MAX_TEST_RSS_MB, (
            f"this test took the process from {start:.0f} to {peak:.0f} MB resident, more than {MAX_TEST_RSS_MB} MB")


@pytest.fixture(autouse=True)
def _warnings_anew():
    """Each test is a run of its own: a warning given in an earlier one is given again (core.errors.warn)."""
    from shadeview.core.errors import forget_warnings

    forget_warnings()


_PEAKS: list[tuple] = []
_GROWTH: list[tuple] = []


_renderers: dict[str, object] = {}


def _renderer(backend: str):
    from shadeview import BackendError, Renderer

    if backend not in _renderers:
        try:
            _renderers[backend] = Renderer(backend=backend)
        except BackendError as exc:
            _renderers[backend] = exc
    r = _renderers[backend]
    if isinstance(r, Exception):
        require(False, f"{backend} backend unavailable here (osmesa needs libosmesa6): {r}")
    return r


def pytest_addoption(parser):
    group = parser.getgroup("shadeview")
    group.addoption("--backends", default=os.environ.get("SHADEVIEW_TEST_BACKENDS", ",".join(BACKENDS)),
                    help="comma-separated GL backends the framebuffer tests run on (default: egl,osmesa; "
                         "the others' cases are deselected)")
    group.addoption("--osmesa-matrix", action="store_true",
                    help="run every parametrized case on OSMesa too (default: each GL test function's first case "
                         "there, the rest on EGL alone)")
    group.addoption("--rss-log", default=os.environ.get("SHADEVIEW_RSS_LOG"), metavar="FILE",
                    help="append each test's starting and peak resident memory (MB) to FILE")
    group.addoption("--time-log", metavar="FILE",
                    help="append each test's CPU seconds (with its subprocesses') and wall seconds to FILE")
    group.addoption("--no-reference-cache", action="store_true",
                    help="cast every CPU reference afresh (neither read nor write the pytest cache's copies)")
    group.addoption("--expect-package", default=os.environ.get("SHADEVIEW_EXPECT_PACKAGE"), metavar="DIR",
                    help="fail at once unless the shadeview under test is the one in DIR (the mutation check)")


def pytest_configure(config):
    import reference

    if getattr(config, "cache", None) is not None and not config.getoption("no_reference_cache"):
        reference.use_disk(config.cache.mkdir("shadeview-reference"))
    expected = config.getoption("expect_package")
    if expected:  # the mutation check: fail at once if the mutant copy is not the package under test
        import shadeview

        if not os.path.realpath(shadeview.__file__).startswith(os.path.realpath(expected)):
            raise pytest.UsageError(f"testing {shadeview.__file__}, not the copy in {expected}")


def pytest_collection_modifyitems(config, items):
    wanted = [b.strip() for b in config.getoption("backends").split(",") if b.strip()]
    unknown = set(wanted) - set(BACKENDS)
    if unknown:
        raise pytest.UsageError(f"--backends: unknown {sorted(unknown)}; choose from {', '.join(BACKENDS)}")
    keep, drop = [], []
    # OSMesa draws with the same Mesa rasterizer as EGL (llvmpipe here); what it can break is the context, its
    # framebuffer and its limits, which one case of a test function meets as well as its whole parameter grid.
    # So each function runs its first case on OSMesa and the grid on EGL, unless --osmesa-matrix.
    every_osmesa = config.getoption("osmesa_matrix")
    osmesa_seen = set()
    for item in items:
        backend = getattr(getattr(item, "callspec", None), "params", {}).get("renderer")
        skip = backend is not None and backend not in wanted
        if backend == "osmesa" and not skip and not every_osmesa:
            function = item.nodeid.partition("[")[0]
            skip = function in osmesa_seen
            osmesa_seen.add(function)
        (drop if skip else keep).append(item)
        _mark(item)
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep


def _compare():
    """checks.compare_with_reference: a file that imports it compares with the reference too."""
    import checks

    return checks.compare_with_reference


def _mark(item) -> None:
    names = set(getattr(item, "fixturenames", ()))
    module = getattr(item, "module", None)
    if names & GL_FIXTURES:
        item.add_marker(pytest.mark.gl)
    if module is not None and any(getattr(v, "__module__", None) == "reference" or v is _compare()
                                  for v in vars(module).values()):
        item.add_marker(pytest.mark.reference)
    for mark, fixtures in FIXTURE_MARKS.items():
        if names & fixtures:
            item.add_marker(getattr(pytest.mark, mark))
            # One worker each under xdist (--dist loadgroup): the file's browser and server are started once,
            # and two Xvfb displays cannot pick the same free number at once.
            item.add_marker(pytest.mark.xdist_group(mark))
    if item.path.name in META_FILES:
        item.add_marker(pytest.mark.meta)
    base, _, ids = item.nodeid.partition("[")
    twin = base + ("[" + "-".join("egl" if i == "osmesa" else i for i in ids[:-1].split("-")) + "]" if ids else "")
    if twin in SLOW or base in SLOW:
        item.add_marker(pytest.mark.slow)


@pytest.fixture(params=BACKENDS)
def renderer(request):
    """A renderer for each backend; OSMesa skips only where libosmesa6 is missing."""
    r = _renderer(request.param)
    with r.current():
        assert r.ctx.error == "GL_NO_ERROR", "GL error left by an earlier test"
    yield r
    with r.current():
        err = r.ctx.error
    assert err == "GL_NO_ERROR", f"GL error after the test: {err}"


@pytest.fixture
def egl_renderer():
    return _renderer("egl")


@pytest.fixture
def osmesa_renderer():
    return _renderer("osmesa")


def _stray_files() -> set[str] | None:
    """Untracked or ignored files in the checkout, less the venv, the install's egg-info, bytecode and
    pytest's cache (.pytest_cache, gitignored: the reference's copies and the last failures live there)."""
    import subprocess

    try:
        r = subprocess.run(["git", "status", "--porcelain", "--ignored", "--untracked-files=all"], cwd=ROOT,
                           capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if r.returncode != 0:
        return None  # not a git checkout: nothing to compare
    paths = {line[3:] for line in r.stdout.splitlines() if line[:2] in ("??", "!!")}
    return {p for p in paths if not (p.startswith((".venv/", ".pytest_cache/")) or ".egg-info/" in p
                                     or "__pycache__/" in p)}


def _controller(config) -> bool:
    """Not an xdist worker: the process that sees the whole session."""
    return not hasattr(config, "workerinput")


def pytest_sessionstart(session):
    if _controller(session.config):
        session.config._shadeview_stray = _stray_files()


def pytest_runtest_logreport(report):
    if report.when != "teardown":
        return
    for key, value in report.user_properties:
        if key == "shadeview_rss":
            start, peak = value
            _PEAKS.append((peak, report.nodeid))
            _GROWTH.append((peak - start, report.nodeid))


def pytest_sessionfinish(session, exitstatus):
    for r in _renderers.values():
        if not isinstance(r, Exception):
            r.close()
    shutil.rmtree(_HYPOTHESIS_HOME, ignore_errors=True)
    if not _controller(session.config):
        return
    before = getattr(session.config, "_shadeview_stray", None)
    after = _stray_files() if before is not None else None
    if after is not None and after - before:
        new = sorted(after - before)
        session.config._shadeview_wrote = new
        session.exitstatus = 1  # the suite wrote into the checkout: a failure, not a warning


def pytest_terminal_summary(terminalreporter):
    wrote = getattr(terminalreporter.config, "_shadeview_wrote", None)
    if wrote:
        terminalreporter.write_line(f"FAILED: the tests wrote into the checkout, outside pytest's tmp: {wrote[:10]}",
                                    red=True)
    if _PEAKS:
        peak, test = max(_PEAKS)
        growth, grower = max(_GROWTH)
        workers = " of one xdist worker" if getattr(terminalreporter.config.option, "numprocesses", None) else ""
        terminalreporter.write_line(f"peak resident memory{workers}: {peak:.0f} MB, in {test}; the most one test "
                                    f"added: {growth:.0f} MB, {grower} (bound {MAX_TEST_RSS_MB} MB)")
    import reference

    if any(reference.STATS.values()):  # this process's calls (a worker's go uncounted here)
        terminalreporter.write_line("CPU reference: " + ", ".join(f"{v} {k}" for k, v in reference.STATS.items()))
