"""DVC's plots page with Vega, Vega-Lite and Vega-Embed inlined, so it draws offline.

`dvc plots show` fills an HTML template, and DVC's own loads the three libraries from a
CDN: without a network (and on many lab machines) the page stays blank. `make install`
runs this module: it fetches the pinned npm tarballs with `npm pack` (the registry's own
client; nothing else of npm's is installed), checks each against its pinned SHA-512 and
writes `offline_plots.html` with their minified builds inlined to the file that
`.dvc/config`'s `plots.html_template` names. The versions are the 5.x line that DVC's
Vega-Lite v5 templates are written for.

    python -m preempt.offline_plots --out .venv/share/preempt/dvc_plots.html \
        --tarballs .venv/share/preempt/npm
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import shutil
import subprocess
import sys
import tarfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from preempt.errors import UserError
from preempt.io import write_text

TEMPLATE = Path(__file__).with_name("offline_plots.html")
#: what DVC substitutes in a template; inlined code must not contain them
DVC_PLACEHOLDERS = ("{plot_divs}", "{scripts}", "{refresh_tag}")


@dataclass(frozen=True)
class Library:
    """One npm package pinned by version and by the SHA-512 of its tarball."""

    name: str
    version: str
    build: str  # the minified browser build inside the tarball
    integrity: str  # npm's form: "sha512-" + base64 of the tarball's SHA-512

    @property
    def spec(self) -> str:
        return f"{self.name}@{self.version}"

    @property
    def tarball(self) -> str:
        return f"{self.name}-{self.version}.tgz"


LIBRARIES = (
    Library(
        "vega",
        "5.33.1",
        "package/build/vega.min.js",
        "sha512-1fArfVDUqVbb5z8n+/nVQb+VNBzx8svY6CrsyTK4Ujm4yrd9I1auoKxBAPXLCavY1LcrbHUskQbGUP8gXOzyQw==",
    ),
    Library(
        "vega-lite",
        "5.23.0",
        "package/build/vega-lite.min.js",
        "sha512-l4J6+AWE3DIjvovEoHl2LdtCUkfm4zs8Xxx7INwZEAv+XVb6kR6vIN1gt3t2gN2gs/y4DYTs/RPoTeYAuEg6mA==",
    ),
    Library(
        "vega-embed",
        "6.29.0",
        "package/build/vega-embed.min.js",
        "sha512-PmlshTLtLFLgWtF/b23T1OwX53AugJ9RZ3qPE2c01VFAbgt3/GSNI/etzA/GzdrkceXFma+FDHNXUppKuM0U6Q==",
    ),
)


class OfflinePlotsError(UserError):
    """The page cannot be built: npm is missing, or a tarball is not the pinned one."""


def integrity(path: Path) -> str:
    """npm's integrity string of a file (what the registry publishes for a tarball)."""
    digest = hashlib.sha512(path.read_bytes()).digest()
    return "sha512-" + base64.b64encode(digest).decode()


def fetch(library: Library, folder: Path) -> Path:
    """The library's tarball in `folder`, packed from the registry unless already there."""
    path = folder / library.tarball
    if not path.is_file():
        npm = shutil.which("npm")
        if npm is None:
            raise OfflinePlotsError(
                f"npm not found: it fetches {library.spec} for the offline plots page; "
                "install it (apt-get install npm) and rerun make install"
            )
        folder.mkdir(parents=True, exist_ok=True)
        done = subprocess.run(
            [npm, "pack", "--silent", "--pack-destination", str(folder), library.spec],
            capture_output=True,
            text=True,
            check=False,
        )
        if done.returncode != 0 or not path.is_file():
            last = (done.stderr.strip().splitlines() or ["no output"])[-1]
            raise OfflinePlotsError(f"npm pack {library.spec} failed: {last}")
    found = integrity(path)
    if found != library.integrity:
        raise OfflinePlotsError(
            f"{path}: {found[:24]}... is not the pinned {library.integrity[:24]}...; "
            "delete the file and rerun make install"
        )
    return path


def build_script(tarball: Path, member: str) -> str:
    """The minified build `member` of an npm tarball, as text."""
    with tarfile.open(tarball) as archive:
        handle = archive.extractfile(member)
        if handle is None:
            raise OfflinePlotsError(f"{tarball}: {member} is not a file")
        return handle.read().decode("utf-8")


def inline(code: str) -> str:
    """A `<script>` element holding `code`; `</script` inside it would end the element."""
    return "<script>\n" + code.replace("</script", "<\\/script") + "\n</script>"


def page(template: str, scripts: Mapping[str, str]) -> str:
    """The template with each `<!-- inline: NAME -->` marker replaced by NAME's script."""
    if DVC_PLACEHOLDERS[0] not in template:
        raise OfflinePlotsError(f"{TEMPLATE.name}: lacks DVC's {DVC_PLACEHOLDERS[0]}")
    for name, code in scripts.items():
        marker = f"<!-- inline: {name} -->"
        if marker not in template:
            raise OfflinePlotsError(f"{TEMPLATE.name}: lacks the marker {marker}")
        clash = [p for p in DVC_PLACEHOLDERS if p in code]
        if clash:
            raise OfflinePlotsError(f"{name}: its code contains DVC's placeholder {clash[0]}")
        template = template.replace(marker, inline(code))
    return template


def build(out: Path, tarballs: Path) -> None:
    """Fetch and check the pinned libraries, then write the page template to `out`."""
    scripts = {lib.name: build_script(fetch(lib, tarballs), lib.build) for lib in LIBRARIES}
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text(out, page(TEMPLATE.read_text(encoding="utf-8"), scripts))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m preempt.offline_plots", description=__doc__, allow_abbrev=False
    )
    parser.add_argument("--out", type=Path, required=True, help="the template to write")
    parser.add_argument("--tarballs", type=Path, required=True, help="where npm packs them")
    args = parser.parse_args(argv)
    try:
        build(args.out, args.tarballs)
    except UserError as error:
        sys.stderr.write(f"error: {error}\n")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
