"""`dvc plots show` draws offline: its page inlines Vega, Vega-Lite and Vega-Embed.

The builder (`preempt.offline_plots`) is checked on small inputs; the page itself is
rendered by `dvc plots show` from a clone of the committed plot data (DVCLive's training
curves and the Fig. 6 sweep) and opened in headless Chromium with the network cut off
(a dead proxy and every host name unresolvable): every plot must have drawn, nothing
may be logged as an error, and the screenshot must not be blank. DVC's own page, opened
the same way, draws nothing, which shows the network really was off.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

import pytest
from dvc_render.html import PAGE_HTML
from PIL import Image

from preempt import offline_plots
from preempt.offline_plots import LIBRARIES, Library, OfflinePlotsError
from preempt.paths import PROJECT_ROOT

INSTALLED = PROJECT_ROOT / ".venv" / "share" / "preempt" / "dvc_plots.html"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
#: a console message that means a plot failed: an exception, Vega's error level, a fetch
CONSOLE_ERROR = re.compile(r'CONSOLE.*"(Uncaught|ERROR|Failed to load)')


def test_the_page_inlines_each_library_and_escapes_script_ends() -> None:
    template = offline_plots.TEMPLATE.read_text()
    scripts = {lib.name: f"var {lib.name.replace('-', '_')} = '</script>';" for lib in LIBRARIES}
    page = offline_plots.page(template, scripts)
    assert "<!-- inline:" not in page and "{plot_divs}" in page
    assert page.count("<\\/script>") == len(LIBRARIES) and "cdn" not in page.lower()
    assert page.index("var vega =") < page.index("var vega_lite =") < page.index("var vega_embed")


def test_the_page_refuses_code_dvc_would_rewrite() -> None:
    template = offline_plots.TEMPLATE.read_text()
    with pytest.raises(OfflinePlotsError, match=r"vega: its code contains DVC's .*\{scripts\}"):
        offline_plots.page(template, {"vega": "x = '{scripts}'"})
    with pytest.raises(OfflinePlotsError, match="lacks the marker <!-- inline: d3 -->"):
        offline_plots.page(template, {"d3": ""})


def _tarball(path: Path, member: str, text: str) -> Path:
    with tarfile.open(path, "w:gz") as archive:
        data = text.encode()
        info = tarfile.TarInfo(member)
        info.size = len(data)
        archive.addfile(info, io.BytesIO(data))
    return path


def test_a_tarball_is_used_only_if_it_is_the_pinned_one(tmp_path: Path) -> None:
    fake = _tarball(tmp_path / "vega-5.33.1.tgz", "package/build/vega.min.js", "var vega;")
    pinned = Library("vega", "5.33.1", "package/build/vega.min.js", offline_plots.integrity(fake))
    assert offline_plots.fetch(pinned, tmp_path) == fake  # already there: npm is not asked
    assert offline_plots.build_script(fake, pinned.build) == "var vega;"
    with pytest.raises(OfflinePlotsError, match="is not the pinned sha512-"):
        offline_plots.fetch(LIBRARIES[0], tmp_path)  # the real pin: this file is not it


def test_config_names_the_page_make_install_writes() -> None:
    from dvc.repo import Repo

    with Repo(str(PROJECT_ROOT)) as repo:
        named = repo.config["plots"]["html_template"]
    assert (PROJECT_ROOT / ".dvc" / named).resolve() == INSTALLED.resolve()
    makefile = (PROJECT_ROOT / "Makefile").read_text()
    assert "PLOTS_PAGE := $(VENV)/share/preempt/dvc_plots.html" in makefile


def _chromium(url: str, profile: Path, *mode: str) -> subprocess.CompletedProcess[str]:
    """Headless Chromium on `url` with no network; `mode`: --dump-dom or --screenshot=..."""
    assert CHROMIUM is not None
    argv = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",  # CI runs as root
        "--disable-gpu",
        "--no-first-run",
        f"--user-data-dir={profile}",
        "--proxy-server=127.0.0.1:9",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--enable-logging=stderr",
        "--v=0",
        "--window-size=1200,1600",
        "--virtual-time-budget=5000",
        *mode,
        url,
    ]
    return subprocess.run(argv, capture_output=True, text=True, timeout=120, check=False)


def _plots_show(repo: Path, *args: str) -> Path:
    """`dvc plots show ARGS` in `repo`; the page it wrote."""
    dvc = Path(sys.executable).with_name("dvc")
    done = subprocess.run(
        [str(dvc), "plots", "show", *args], cwd=repo, capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return Path(done.stdout.strip().splitlines()[-1].removeprefix("file://"))


@pytest.fixture(scope="module")
def committed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A clone of the committed project: its plot data, with the installed page beside it."""
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (apt-get install chromium; .ci/run does)")
    assert INSTALLED.is_file(), f"{INSTALLED} missing: run make install"
    repo = tmp_path_factory.mktemp("plots") / "repo"
    subprocess.run(["git", "clone", "-q", str(PROJECT_ROOT), str(repo)], check=True)
    (repo / ".venv/share/preempt").mkdir(parents=True)
    shutil.copy(INSTALLED, repo / ".venv/share/preempt/dvc_plots.html")
    return repo


@pytest.mark.slow
def test_the_plots_page_draws_offline(committed: Path, tmp_path: Path) -> None:
    page = _plots_show(committed)  # .dvc/config's template, resolved in the clone
    html = page.read_text()
    assert re.findall(r"<script[^>]*\bsrc=", html) == []  # nothing to load
    plots = len(re.findall(r'<div id = "', html))
    assert plots >= 10  # the training curves and the sweep

    dom = _chromium(page.as_uri(), tmp_path / "profile", "--dump-dom")
    assert dom.stdout.count('class="vega-embed') == plots, dom.stderr[-3000:]
    assert dom.stdout.count("<canvas") == plots  # vega-embed's renderer: one canvas a plot
    errors = [line for line in dom.stderr.splitlines() if CONSOLE_ERROR.search(line)]
    assert errors == []

    shot = tmp_path / "plots.png"
    _chromium(page.as_uri(), tmp_path / "profile", f"--screenshot={shot}")
    with Image.open(shot) as image:
        grey = image.convert("L")
        inked = sum(grey.histogram()[:200]) / (grey.width * grey.height)
    assert inked > 0.01, f"{shot}: {inked:.4f} of the pixels are not near-white"
    if os.environ.get("PREEMPT_KEEP_SCREENSHOT"):
        shutil.copy(shot, os.environ["PREEMPT_KEEP_SCREENSHOT"])


@pytest.mark.slow
def test_dvc_s_own_page_is_blank_offline(committed: Path, tmp_path: Path) -> None:
    """The control: DVC's default page loads Vega from a CDN, which this browser cannot reach."""
    default = tmp_path / "dvc_default.html"
    default.write_text(PAGE_HTML)
    page = _plots_show(committed, "--html-template", str(default), "-o", "cdn_plots")
    assert "cdn.jsdelivr.net" in page.read_text()
    dom = _chromium(page.as_uri(), tmp_path / "profile", "--dump-dom")
    assert 'class="vega-embed' not in dom.stdout
    assert "vegaEmbed is not defined" in dom.stderr
