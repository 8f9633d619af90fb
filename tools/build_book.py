"""Build the book, executing its notebooks in parallel first (the README's build command).

Run from the repository root, in the environment of ``requirements.txt``::

    python tools/build_book.py                  # = jupyter-book build . -W -n --keep-going
    python tools/build_book.py --jobs 1         # the notebooks one at a time
    python tools/build_book.py --path-output /tmp/b   # any jupyter-book build option

``jupyter-book build .`` alone gives the same book: with ``execute_notebooks: cache``
(``_config.yml``) it executes, one after the other, every notebook whose code is not
in the execution cache ``_build/.jupyter_cache`` and then renders the pages. Jupyter
Book 1 has no option to execute in parallel, so this script first fills that cache
itself, with jupyter-cache (the library the build reads it with), running one
notebook per core at a time; the build then finds every notebook executed and only
renders. On two cores that halves the longest part of a cold build.

A notebook that fails here is not cached: the build executes it again and reports the
error, with its traceback, exactly as a plain ``jupyter-book build`` would.

Every execution here (and in the Sphinx build and the tests) reads the kernel's replies
through ``book/_ext/kernel_channels.py``, which keeps nbclient from waiting out a cell's
timeout after a widget cell (its docstring says why).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def toc_files(root: Path = ROOT) -> list[str]:
    """Every file named in ``_toc.yml``, in reading order (without suffix)."""
    toc = yaml.safe_load((root / "_toc.yml").read_text())
    files = [toc["root"]]

    def walk(entries):
        for entry in entries or []:
            if "file" in entry:
                files.append(entry["file"])
            walk(entry.get("sections"))
            walk(entry.get("chapters"))

    walk(toc.get("parts", []))
    walk(toc.get("chapters", []))
    return files


def book_notebooks(root: Path = ROOT) -> list[Path]:
    """The notebooks of the table of contents, in its order (the pages the build
    executes; the others are Markdown)."""
    return [root / f"{f}.ipynb" for f in toc_files(root) if (root / f"{f}.ipynb").exists()]


def cache_dir(build_args: list[str], root: Path = ROOT) -> Path:
    """Where ``jupyter-book build`` with these options keeps its execution cache."""
    out = root
    for i, arg in enumerate(build_args):
        if arg == "--path-output" and i + 1 < len(build_args):
            out = Path(build_args[i + 1])
        elif arg.startswith("--path-output="):
            out = Path(arg.split("=", 1)[1])
    return (out / "_build" / ".jupyter_cache").resolve()


def _execute_one(cache_path: str, notebook: str, timeout: int,
                 allow_errors: bool) -> tuple[str, bool, float, str]:
    """Execute one notebook into the cache (in its own process; see :func:`execute`)."""
    from jupyter_cache import get_cache
    from jupyter_cache.executors import load_executor

    if str(ROOT / "book" / "_ext") not in sys.path:
        sys.path.insert(0, str(ROOT / "book" / "_ext"))
    from kernel_channels import poll_in_slices

    poll_in_slices()  # a widget's state sent back must not hold up the reply (module doc)

    cache = get_cache(cache_path)
    record = cache.add_nb_to_project(notebook)
    start = time.perf_counter()
    result = load_executor("local-serial", cache=cache).run_and_cache(
        filter_pks=[record.pk], timeout=timeout, allow_errors=allow_errors)
    seconds = time.perf_counter() - start
    ok = notebook in result.succeeded
    message = "" if ok else (cache.get_project_record(record.pk).traceback or "")[-400:]
    return notebook, ok, seconds, message


def execute(notebooks: list[Path], cache_path: Path, jobs: int, timeout: int,
            allow_errors: bool) -> list[str]:
    """Execute, ``jobs`` at a time, the notebooks whose code the cache lacks.

    Returns the notebooks that failed (they are left to the build, which reports
    them). The later chapters, the longer ones, are started first.
    """
    from jupyter_cache import get_cache

    cache = get_cache(str(cache_path))
    missing = []
    for nb in notebooks:
        try:
            cache.match_cache_file(str(nb))
        except KeyError:
            missing.append(nb)
    if not missing:
        print(f"build_book: all {len(notebooks)} notebooks are in the cache")
        return []
    missing.sort(key=lambda p: p.name, reverse=True)
    print(f"build_book: executing {len(missing)} of {len(notebooks)} notebooks,"
          f" {jobs} at a time, into {cache_path}", flush=True)
    failed = []
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(_execute_one, str(cache_path), str(nb), timeout,
                               allow_errors) for nb in missing]
        for future in as_completed(futures):
            notebook, ok, seconds, message = future.result()
            name = Path(notebook).name
            print(f"build_book:   {name}: {'ok' if ok else 'FAILED'} ({seconds:.0f} s)",
                  flush=True)
            if not ok:
                failed.append(name)
                print(message, flush=True)
    return failed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="notebooks executed at once (default: the number of cores)")
    args, build_args = parser.parse_known_args(argv)
    build_args = build_args or ["-W", "-n", "--keep-going"]
    config = yaml.safe_load((ROOT / "_config.yml").read_text()).get("execute", {})
    if config.get("execute_notebooks", "auto") == "cache":
        execute(book_notebooks(), cache_dir(build_args), max(1, args.jobs),
                int(config.get("timeout", 30)), bool(config.get("allow_errors", False)))
    exe = Path(sys.executable).with_name("jupyter-book")
    command = [str(exe) if exe.exists() else "jupyter-book", "build", str(ROOT), *build_args]
    print("build_book:", " ".join(command), flush=True)
    return subprocess.call(command, cwd=ROOT)


if __name__ == "__main__":
    sys.exit(main())
