"""How long the cold book build and the test suite take, stage by stage.

Run from the repository root (the venv active)::

    python benchmarks/suite_stages.py             # build, notebooks, unit tests, browser
    python benchmarks/suite_stages.py --install   # and first a fresh venv from requirements.txt
    python benchmarks/suite_stages.py --quick     # the cold build and the browser only
    python benchmarks/suite_stages.py --workdir /tmp/s --keep --stages browser  # one stage

Everything runs on a clean copy of the committed tree (``git archive HEAD``, or the
working tree with ``--working-tree``) in a new temporary directory, so the build is
cold (no ``_build``, no execution cache) and nothing here touches the repository's
``_build``. Every stage imports the copy's ``deltalib`` (``PYTHONPATH``, inherited by
the notebook kernels). The stages, each one command timed on the wall clock:

* **install** (``--install``): ``python -m venv`` and ``pip install -r
  requirements.txt`` into it (what ``.ci/run`` does; pip's cache as it is); the later
  stages then use that environment;
* **build**: ``python tools/build_book.py``, the README's build command (every
  notebook executed, one per core, then ``jupyter-book build . -W -n --keep-going``),
  which the suite's ``test_book_builds`` runs too;
* **notebooks**: ``pytest --nbmake book/`` (every chapter executed as committed) and
  ``tests/test_notebook_variants.py`` (again with a student's changed parameters);
* **unit tests**: the rest of ``tests/`` (``deltalib``'s unit and property tests, the
  exercise checks, the benchmark's correctness);
* **browser**: the built pages in headless Chromium (``tests/test_book.py`` on the
  HTML of the build stage, ``DELTA_BOOK_PREBUILT=1``, without ``test_book_builds``,
  which is the build stage) and, where the tree has it, the notebooks in a real
  JupyterLab (``tests/test_jupyterlab.py``);
* **suite**: ``python -m pytest --durations=0``, the README's test command as CI runs
  it, in a second clean copy: the stages above interleaved on the two workers, each
  notebook executed once for nbmake and the build (tests/executions.py). Its time is
  the one the 5-minute target is about; the table adds its worker seconds by kind.

Every pytest stage uses the suite's own settings (two workers, ``--dist loadgroup``).
The table gives each stage's time and the two targets of issue 11: the cold build at
most 2 min, the suite at most 5 min on 2 cores (as the **suite** stage runs it; the
other stages, one after the other, show where the time goes). It runs the whole
suite twice, so it takes twice as long as the suite: the machine is shared, run it
when you need the numbers, not in a loop.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Targets of issue 11, in seconds.
COLD_BUILD_TARGET = 120.0
SUITE_TARGET = 300.0
#: Test files of the stages other than "unit tests".
BROWSER_TESTS = ("tests/test_book.py", "tests/test_jupyterlab.py")
VARIANT_TESTS = ("tests/test_notebook_variants.py",)


@dataclass
class Stage:
    """One timed command."""

    name: str
    seconds: float
    returncode: int
    log: Path

    @property
    def ok(self) -> bool:
        # pytest's 5 (nothing collected) is a failure too
        return self.returncode == 0


def _copy_tree(dest: Path, working_tree: bool) -> None:
    """The committed tree (or the working tree, without .git, _build, .venv) into dest."""
    if working_tree:
        ignore = shutil.ignore_patterns(".git", "_build", ".venv", "__pycache__",
                                        ".ipynb_checkpoints", ".hypothesis", "*.egg-info")
        shutil.copytree(ROOT, dest, ignore=ignore, dirs_exist_ok=True)
        return
    archive = dest / "HEAD.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "-o", str(archive),
                    "HEAD"], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(dest, filter="data")
    archive.unlink()


def _run(name: str, cmd: list[str], cwd: Path, env: dict[str, str], logs: Path) -> Stage:
    log = logs / f"{name.replace(' ', '_')}.log"
    print(f"  {name}: {' '.join(cmd)}", flush=True)
    t0 = time.perf_counter()
    with open(log, "w") as out:
        rc = subprocess.run(cmd, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT).returncode
    stage = Stage(name, time.perf_counter() - t0, rc, log)
    print(f"    {stage.seconds:.0f} s, exit code {rc}", flush=True)
    return stage


def _unit_test_files(tree: Path) -> list[str]:
    skip = set(BROWSER_TESTS) | set(VARIANT_TESTS)
    return sorted(str(p.relative_to(tree)) for p in (tree / "tests").glob("test_*.py")
                  if str(p.relative_to(tree)) not in skip)


STAGES = ("install", "build", "notebooks", "unit tests", "browser", "suite")


def run_stages(workdir: Path, *, install: bool = False, quick: bool = False,
               working_tree: bool = False, only: tuple[str, ...] | None = None) -> list[Stage]:
    """Copy the tree into ``workdir`` and time each stage there (see the module docstring).

    ``only``: run just these stages, in a copy already in ``workdir`` if there is one
    (e.g. the browser stage again on a kept build: ``--keep`` then ``--stages browser``).
    """
    tree, logs = workdir / "tree", workdir / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    if not (only and tree.is_dir()):
        tree.mkdir(parents=True)
        _copy_tree(tree, working_tree)
    wanted = set(only) if only else set(STAGES) - (
        {"notebooks", "unit tests", "suite"} if quick else set())
    if not install and not only:
        wanted.discard("install")
    env = {k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "VIRTUAL_ENV")}
    env["PYTHONPATH"] = str(tree)
    env["PYDEVD_DISABLE_FILE_VALIDATION"] = "1"
    python = sys.executable
    stages: list[Stage] = []
    if "install" in wanted:
        venv = workdir / "venv"
        subprocess.run([python, "-m", "venv", str(venv)], check=True)
        python = str(venv / "bin" / "python")
        subprocess.run([python, "-m", "pip", "install", "-q", "--upgrade", "pip"],
                       check=False, stdout=subprocess.DEVNULL)
        stages.append(_run("install", [python, "-m", "pip", "install", "-q", "-r",
                                       "requirements.txt"], tree, env, logs))
        env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
        env["VIRTUAL_ENV"] = str(venv)
    bindir = Path(python).parent
    jb = shutil.which("jupyter-book", path=str(bindir)) or "jupyter-book"
    env["PATH"] = f"{bindir}{os.pathsep}{env.get('PATH', '')}"
    pytest = [python, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
    if "build" in wanted:
        # the README's build command (the notebooks in parallel, then jupyter-book);
        # an older tree has only jupyter-book's
        command = ([python, "tools/build_book.py"] if (tree / "tools/build_book.py").exists()
                   else [jb, "build", ".", "-W", "-n", "--keep-going"])
        stages.append(_run("build", command, tree, env, logs))
    if "notebooks" in wanted:
        variants = [f for f in VARIANT_TESTS if (tree / f).exists()]
        stages.append(_run("notebooks", [*pytest, "book/", *variants], tree, env, logs))
    if "unit tests" in wanted:
        stages.append(_run("unit tests", [*pytest, *_unit_test_files(tree)], tree, env, logs))
    if "browser" in wanted:
        browser = [f for f in BROWSER_TESTS[: 1 if quick else None] if (tree / f).exists()]
        # test_book_builds is the build stage (on a prebuilt book it has no log to check)
        stages.append(_run("browser", [*pytest, *browser, "--deselect",
                                       "tests/test_book.py::test_book_builds"], tree,
                           dict(env, DELTA_BOOK_PREBUILT="1"), logs))
    if "suite" in wanted:
        # the README's test command as CI runs it, in a second clean copy (no _build,
        # no cache): the stages interleaved on the two workers
        fresh = workdir / "tree-suite"
        if not fresh.is_dir():
            fresh.mkdir(parents=True)
            _copy_tree(fresh, working_tree)
        stages.append(_run("suite", [python, "-m", "pytest", "--durations=0"], fresh,
                           dict(env, PYTHONPATH=str(fresh)), logs))
    return stages


def worker_seconds(log: Path) -> dict[str, float]:
    """The suite's test time by kind, from the ``--durations=0`` table of its log
    (worker seconds: setup, call and teardown summed over both workers)."""
    kinds: dict[str, float] = {}
    for line in log.read_text(errors="replace").splitlines():
        parts = line.split()
        if len(parts) < 3 or not parts[0].endswith("s") or parts[1] not in (
                "setup", "call", "teardown"):
            continue
        try:
            seconds = float(parts[0][:-1])
        except ValueError:
            continue
        node = parts[2]
        path = node.split("::")[0]
        if path.endswith(".ipynb"):
            kind = "notebooks (nbmake)"
        elif node.endswith("::test_book_builds"):
            kind = "book build"
        elif "test_page_in_browser" in node:
            kind = "page checks"
        elif path.endswith("test_notebook_variants.py"):
            kind = "changed parameters"
        elif path.endswith("test_jupyterlab.py"):
            kind = "JupyterLab and Notebook 7"
        else:
            kind = "other tests"
        kinds[kind] = kinds.get(kind, 0.0) + seconds
    return dict(sorted(kinds.items(), key=lambda kv: -kv[1]))


def format_table(stages: list[Stage]) -> str:
    """The stages with their times and the targets."""
    rows = [f"{'stage':<14}{'wall s':>9}{'min':>7}  result"]
    for s in stages:
        rows.append(f"{s.name:<14}{s.seconds:>9.0f}{s.seconds / 60:>7.1f}  "
                    f"{'ok' if s.ok else f'FAILED (exit {s.returncode}, see {s.log})'}")
    by = {s.name: s for s in stages}
    if "build" in by:
        build = by["build"].seconds
        rows.append(f"cold build: {build / 60:.1f} min (target <= {COLD_BUILD_TARGET / 60:.0f} "
                    f"min: {'met' if build <= COLD_BUILD_TARGET else 'NOT met'})")
    if all(n in by for n in ("build", "notebooks", "unit tests", "browser")):
        suite = sum(by[n].seconds for n in ("build", "notebooks", "unit tests", "browser"))
        rows.append(f"suite, its stages one after the other: {suite / 60:.1f} min (target <= "
                    f"{SUITE_TARGET / 60:.0f} min on 2 cores: "
                    f"{'met' if suite <= SUITE_TARGET else 'NOT met'})")
    if "suite" in by:
        suite = by["suite"].seconds
        rows.append(f"suite as CI runs it (python -m pytest, cold): {suite / 60:.1f} min "
                    f"(target <= {SUITE_TARGET / 60:.0f} min on 2 cores: "
                    f"{'met' if suite <= SUITE_TARGET else 'NOT met'}); worker seconds:")
        for kind, seconds in worker_seconds(by["suite"].log).items():
            rows.append(f"  {kind:<28}{seconds:>8.0f}")
    if "install" in by:
        rows.append(f"install into a fresh venv: {by['install'].seconds / 60:.1f} min "
                    "(not counted in the suite)")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--install", action="store_true",
                        help="first time pip install -r requirements.txt in a fresh venv")
    parser.add_argument("--quick", action="store_true",
                        help="only the cold build and the browser test of its pages")
    parser.add_argument("--working-tree", action="store_true",
                        help="copy the working tree (uncommitted changes too), not HEAD")
    parser.add_argument("--workdir", default=None,
                        help="where to put the copy (default: a new temporary directory)")
    parser.add_argument("--keep", action="store_true", help="keep the copy and the logs")
    parser.add_argument("--stages", default=None,
                        help=f"comma-separated subset of {', '.join(STAGES)} (reuses the copy "
                             "in --workdir if there is one)")
    args = parser.parse_args(argv)
    only = None
    if args.stages:
        only = tuple(x.strip() for x in args.stages.split(","))
        unknown = set(only) - set(STAGES)
        if unknown:
            parser.error(f"unknown stages {sorted(unknown)}; choose from {', '.join(STAGES)}")
    workdir = Path(args.workdir) if args.workdir else Path(
        tempfile.mkdtemp(prefix="suite-stages-"))
    workdir.mkdir(parents=True, exist_ok=True)
    print(f"# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
          f"Python {platform.python_version()}, {os.cpu_count()} cores, in {workdir}")
    try:
        stages = run_stages(workdir, install=args.install, quick=args.quick,
                            working_tree=args.working_tree, only=only)
        print(format_table(stages))
    finally:
        if not args.keep:
            shutil.rmtree(workdir / "tree", ignore_errors=True)
            shutil.rmtree(workdir / "venv", ignore_errors=True)
    print(f"logs in {workdir / 'logs'}" + ("" if not args.keep else f", the copy in {workdir}"))
    return 0 if all(s.ok for s in stages) else 1


if __name__ == "__main__":
    raise SystemExit(main())
