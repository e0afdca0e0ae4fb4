"""`demlab course build --out SITE`: the course as a static website (Sphinx + MyST-NB).

    demlab course build --out site                   # every lesson, solution notebooks, executed
    demlab course build --out site --student         # the student notebooks (exercises left to do)
    demlab course build --out site --execute 04_friction      # execute only these (others as stored)
    demlab course build --out site --lessons 02_normal_contact 04_friction

Pages: the index (every lesson, linked; an animation of lesson 10's silo), the README's quick tour, one page per lesson (its notebook,
executed: figures and animations as the notebook draws them), the grading instructions, and the
lecture's French terms as the lessons give them (« ... »). Open SITE/index.html in a browser, or
serve the folder (`python -m http.server -d SITE`).

Sphinx with MyST-NB is the tool (the engine under Jupyter Book 1): pip-installable
(`pip install 'demlab[site]'`), it executes notebooks as it reads them and renders their outputs,
and its HTML is self-contained. Mathematics is drawn by a local copy of MathJax when one is
installed (Debian's libjs-mathjax; .ci/run installs it), so pages load nothing from the network;
without it formulas stay as TeX text. Sliders (demlab/explore.py) draw their static fallback here
(DEMLAB_WIDGETS=0 while executing): a static page has no kernel to re-run a scene.

Executing every lesson takes minutes (each notebook runs its simulations); tests build all the
pages with one lesson executed.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import sys
import tempfile
import time

from .errors import SceneError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MATHJAX = "/usr/share/javascript/mathjax"
# MathJax 2 pieces for TeX input and CommonHTML output (4 MB of the package's 50)
MATHJAX_PARTS = ["MathJax.js", "config/TeX-AMS_CHTML.js", "extensions", "jax/input/TeX", "jax/element",
                 "jax/output/CommonHTML", "fonts/HTML-CSS/TeX/woff"]
SKIP = {"wrong", "__pycache__", ".ipynb_checkpoints", ".pytest_cache"}


def lesson_names(folder: str) -> list[str]:
    """The lesson folders (NN_topic, holding a lesson.ipynb) of solutions/ or lessons/, in order."""
    if not os.path.isdir(folder):
        raise SceneError(f"{folder}: no such folder; fix: build from a demlab checkout (solutions/ and lessons/ "
                         f"sit beside the package), or give --root")
    return sorted(d for d in os.listdir(folder) if re.match(r"\d\d_", d) and
                  os.path.exists(os.path.join(folder, d, "lesson.ipynb")))


def _markdown_of(path: str) -> str:
    with open(path, encoding="utf-8") as f:
        nb = json.load(f)
    return "\n\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")


def lesson_title(path: str) -> str:
    """The notebook's first heading."""
    m = re.search(r"^#\s+(.+)$", _markdown_of(path), re.M)
    return m.group(1).strip() if m else os.path.basename(os.path.dirname(path))


def french_terms(path: str) -> list[tuple[str, str]]:
    """(French, English) pairs of a lesson: a French term in « » or in (*italics*) right after the
    English words it names (a bold phrase, or the words since the last heading mark, colon or stop)."""
    text = _markdown_of(path)
    pairs = []
    for m in re.finditer(r"\(\s*(?:«\s*([^»]+?)\s*»|\*([^*\n][^*]{1,60}?)\*)\s*\)", text):
        french = " ".join((m.group(1) or m.group(2)).split())
        before = text[max(0, m.start() - 200):m.start()].rstrip()
        bold = re.search(r"\*\*([^*]+)\*\*\s*$", before)
        if bold:
            english = bold.group(1)
        else:
            # the words since the last break (heading mark, punctuation, list item, an earlier term),
            # after their last article: "... stand at the angle of repose" -> "angle of repose"
            english = re.split(r"[#:.;,—()*\n]|\s-\s|\d+\.\s", before)[-1]
            english = re.split(r"\b(?:the|a|an)\s+", english, flags=re.I)[-1]
            english = " ".join(english.split()[-6:])
        english = english.strip(" *,-")
        if english and french.lower() not in (f.lower() for f, _ in pairs):
            pairs.append((french, english))
    return pairs


def _readme_section(title: str, readme: str) -> str:
    """The text of the README section `## title` (up to the next ## heading)."""
    m = re.search(rf"^## {re.escape(title)}\s*$(.*?)(?=^## |\Z)", readme, re.M | re.S)
    if not m:
        raise SceneError(f"README.md has no section '## {title}'; fix: keep that heading (the site quotes it)")
    return m.group(1).strip() + "\n"


def write_sources(src: str, *, root: str, student: bool, lessons: list[str] | None) -> list[str]:
    """Lay out the Sphinx source folder `src`: the lesson folders (notebook, exercises, checks),
    index, tour, grading and glossary pages. Returns the lesson names included."""
    folder = os.path.join(root, "lessons" if student else "solutions")
    names = lesson_names(folder)
    if lessons:
        unknown = [x for x in lessons if x not in names]
        if unknown:
            raise SceneError(f"--lessons {' '.join(unknown)}: no such lesson in {folder}; fix: one of {', '.join(names)}")
        names = [x for x in names if x in lessons]
    for name in names:
        shutil.copytree(os.path.join(folder, name), os.path.join(src, "lessons", name),
                        ignore=lambda d, files: [f for f in files if f in SKIP])
    with open(os.path.join(root, "README.md"), encoding="utf-8") as f:
        readme = f.read()
    version = "student notebooks: the exercises are left to do" if student else "solution notebooks, executed"
    _write_animation(src)
    toc = "\n".join(f"lessons/{n}/lesson" for n in names)
    table = "\n".join(f"| [{lesson_title(os.path.join(src, 'lessons', n, 'lesson.ipynb'))}](lessons/{n}/lesson.ipynb) |"
                      for n in names)
    _write(src, "index.md", f"""# demlab: a course on the Discrete Element Method

A teaching toolkit for the Discrete Element Method in 2D (rigid disks, the lecture's regularised
contact, the leapfrog scheme), after G. Mollon's lecture « Mécanique des matériaux granulaires ».
This site shows the {version}.

```{{figure}} _static/silo.gif
:alt: a small silo discharging through its orifice
:width: 280px

A small silo discharging (lesson 10): 78 disks, coloured by speed.
```

| lesson |
|---|
{table}

```{{toctree}}
:maxdepth: 1
:caption: Start

tour
```

```{{toctree}}
:maxdepth: 1
:caption: Lessons

{toc}
```

```{{toctree}}
:maxdepth: 1
:caption: Course

grading
glossary
```
""")
    _write(src, "tour.md", "# A quick tour\n\n" + _readme_section("A quick tour", readme))
    _write(src, "grading.md", "# Lessons and grading\n\n" + _readme_section("Lessons", readme))
    rows = []
    for n in names:
        for french, english in french_terms(os.path.join(src, "lessons", n, "lesson.ipynb")):
            rows.append((french.lower(), f"| {french} | {english} | [{n[:2]}](lessons/{n}/lesson.ipynb) |"))
    _write(src, "glossary.md", "# The lecture's French terms\n\nThe lecture is in French; the lessons give its terms "
           "beside their English names.\n\n| français | English | lesson |\n|---|---|---|\n" +
           "\n".join(row for _, row in sorted(rows)) + "\n")
    return names


def _write_animation(src):
    """The index's animation: the small silo of lesson 10's slider, discharging (a few seconds)."""
    from .explore import silo_gif, small_silo
    os.makedirs(os.path.join(src, "_static"), exist_ok=True)
    with open(os.path.join(src, "_static", "silo.gif"), "wb") as f:
        f.write(silo_gif(small_silo(5.0)))


def _write(src, name, text):
    with open(os.path.join(src, name), "w", encoding="utf-8") as f:
        f.write(text)


def _conf(names, execute, student, mathjax: bool, timeout: float) -> str:
    try:
        import sphinx_book_theme  # noqa: F401
        theme = "sphinx_book_theme"
    except ImportError:
        theme = "alabaster"
    skip = [f"lessons/{n}/*" for n in names if execute is not None and n not in execute]
    lines = [
        'project = "demlab course"',
        'extensions = ["myst_nb"]',
        f'html_theme = "{theme}"',
        'html_title = "demlab course"',
        'myst_enable_extensions = ["dollarmath", "amsmath"]',
        'exclude_patterns = ["_build", "**/.ipynb_checkpoints"]',
        'nb_execution_mode = "force"',
        f"nb_execution_excludepatterns = {skip!r}",
        f"nb_execution_timeout = {int(timeout)}",
        # a student notebook stops at its first exercise: shown, not a failed build
        f"nb_execution_allow_errors = {student!r}",
        f"nb_execution_raise_on_error = {not student!r}",
        "nb_merge_streams = True",
        'nb_output_stderr = "remove"',     # Taichi's and the kernel's log lines, not the lesson's
        'html_static_path = ["_static"]',
        "html_show_sourcelink = False",
        'html_favicon = "_static/favicon.png"',   # else the browser asks for /favicon.ico, a 404
        'html_context = {"default_mode": "light"}',  # the theme logs an error on a first visit without it
        "smartquotes = False",            # titles and terms exactly as the notebooks write them
        'suppress_warnings = ["mystnb.unknown_mime_type", "myst.header"]',
    ]
    if mathjax:
        # Debian's MathJax is version 2: its own configuration, and MyST's (for version 3) left out
        lines += ['mathjax_path = "mathjax/MathJax.js?config=TeX-AMS_CHTML"', "myst_update_mathjax = False",
                  "mathjax3_config = None",
                  'mathjax2_config = {"tex2jax": {"inlineMath": [["\\\\(", "\\\\)"]], '
                  '"displayMath": [["\\\\[", "\\\\]"]]}}']
    return "\n".join(lines) + "\n"


def _copy_mathjax(static: str) -> bool:
    if not os.path.exists(os.path.join(MATHJAX, "MathJax.js")):
        return False
    for part in MATHJAX_PARTS:
        source, target = os.path.join(MATHJAX, part), os.path.join(static, "mathjax", part)
        if os.path.isdir(source):
            shutil.copytree(source, target, dirs_exist_ok=True)
        else:
            os.makedirs(os.path.dirname(target), exist_ok=True)
            shutil.copy(source, target)
    return True


def _favicon(path: str) -> None:
    """A 32 x 32 icon: three grains."""
    from PIL import Image, ImageDraw
    img = Image.new("RGBA", (32, 32), (0, 0, 0, 0))
    draw = ImageDraw.Draw(img)
    for cx, cy, r, colour in ((10, 22, 8, "#3b6ea5"), (24, 22, 7, "#e0a030"), (17, 9, 7, "#5a9e5a")):
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), fill=colour, outline="#222222")
    img.save(path)


def build_site(out: str, *, student: bool = False, lessons: list[str] | None = None,
               execute: list[str] | None = None, root: str = ROOT, jobs: int = 1, timeout: float = 1200.0,
               quiet: bool = True) -> dict:
    """Build the site into `out` (replaced). lessons: the lesson folders to include (default all);
    execute: those to execute (default all included; [] none: notebooks as stored). Returns
    dict(out, lessons, executed, seconds, mathjax)."""
    try:
        from sphinx.cmd.build import build_main
        import myst_nb  # noqa: F401
    except ImportError:
        raise SceneError("the course site needs Sphinx and MyST-NB; fix: pip install 'demlab[site]'") from None
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="demlab-site-") as src:
        names = write_sources(src, root=root, student=student, lessons=lessons)
        if execute is not None:
            unknown = [x for x in execute if x not in names]
            if unknown:
                raise SceneError(f"--execute {' '.join(unknown)}: not among the lessons built; fix: one of {', '.join(names)}")
        static = os.path.join(src, "_static")
        mathjax = _copy_mathjax(static)
        _favicon(os.path.join(static, "favicon.png"))
        _write(src, "conf.py", _conf(names, execute, student, mathjax, timeout))
        if os.path.isdir(out):
            shutil.rmtree(out)
        env = {"DEMLAB_WIDGETS": "0", "DEMLAB_PROGRESS": "0", "ENABLE_TAICHI_HEADER_PRINT": "0",
               "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)}
        saved = {k: os.environ.get(k) for k in env}
        os.environ.update(env)           # the notebooks' kernels inherit it
        try:
            args = ["-b", "html", "-j", str(jobs), src, out] + (["-q"] if quiet else [])
            status = build_main(args)
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        if status != 0:
            raise SceneError(f"the site build failed (Sphinx exit {status}); the messages above say which page; "
                             f"fix that notebook, or leave it out with --lessons")
    executed = names if execute is None else [n for n in names if n in execute]
    return dict(out=out, lessons=names, executed=executed, seconds=time.perf_counter() - t0, mathjax=mathjax)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog="demlab course", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    b = sub.add_parser("build", help="build the course website")
    b.add_argument("--out", required=True, help="the site's folder (replaced)")
    b.add_argument("--student", action="store_true", help="the student notebooks (lessons/) instead of the solutions")
    b.add_argument("--lessons", nargs="+", help="only these lessons (folder names, e.g. 04_friction)")
    b.add_argument("--execute", nargs="*", help="execute only these lessons (none: notebooks as stored)")
    b.add_argument("--jobs", type=int, default=1, help="Sphinx processes (notebooks executed in parallel)")
    b.add_argument("--root", default=ROOT, help="the checkout holding solutions/, lessons/ and README.md")
    b.add_argument("--verbose", action="store_true", help="Sphinx's messages")
    a = ap.parse_args(argv)
    info = build_site(a.out, student=a.student, lessons=a.lessons, execute=a.execute, root=a.root, jobs=a.jobs,
                      quiet=not a.verbose)
    print(f"{len(info['lessons'])} lessons ({len(info['executed'])} executed) in {info['seconds']:.0f} s: "
          f"open {os.path.join(info['out'], 'index.html')}"
          + ("" if info["mathjax"] else " (no local MathJax: formulas shown as TeX; apt-get install libjs-mathjax)"))
    return 0
