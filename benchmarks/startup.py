"""What a user waits for: whole ``uqrail`` processes beside the method alone.

Run from the repository root::

    python benchmarks/startup.py              # prints a markdown table
    python benchmarks/startup.py --repeat 9 --output benchmarks/startup_results.md

Each row is a fresh process, started the way the ``uqrail`` console script
starts (``from uqrail.cli import main``), timed from the parent (wall clock,
and the child's CPU time, user + system, from ``resource``): the median and
the smallest of ``--repeat`` rounds after one untimed round, each round
running every row once (interleaved, so that a change of the host's load falls
on all rows alike). The floors beside
them are the bare interpreter and ``import numpy, xarray, netCDF4``, the
modules a run cannot do without (and, for comparison, with ``scipy.linalg``,
which a deterministic run no longer imports); on a shared host
the ratios to those floors are what carry over to another machine, not the
seconds. The method alone is timed inside one process after its imports:
building the study (the model and its checks; a fresh model each time, so the
track's condensation is included), the run as ``uqrail run`` makes it
(:func:`uqrail.runner.run_built`, with its BLAS limit) and writing the
netCDF file.

The interpreter caches compiled bytecode in a temporary folder
(``PYTHONPYCACHEPREFIX``; ``PYTHONDONTWRITEBYTECODE`` is unset for the
children), as an installed package has it: otherwise every run would compile
uqrail's own source again. ``--no-bytecode-cache`` measures that case.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "examples" / "xiang2016" / "deterministic.toml"
CLI = "import sys; from uqrail.cli import main; sys.exit(main(sys.argv[1:]))"

#: the method alone, inside one process: (label, seconds) lines on stdout
IN_PROCESS = textwrap.dedent(
    """
    import statistics, sys, tempfile, time
    from pathlib import Path
    import uqrail
    from uqrail.io import save
    from uqrail.runner import run_built
    study = uqrail.Study.from_file(sys.argv[1])
    repeat = int(sys.argv[2])
    steps = {"build": [], "method": [], "write": []}
    clocks = (time.perf_counter, time.process_time)
    folder = Path(tempfile.mkdtemp())
    for i in range(repeat + 1):  # the first untimed
        t0 = [c() for c in clocks]
        built = uqrail.build_study(study)
        t1 = [c() for c in clocks]
        dataset = run_built(built, progress=False)
        t2 = [c() for c in clocks]
        save(dataset, folder / f"r{i}.nc")
        t3 = [c() for c in clocks]
        if i:
            for key, (a, b) in zip(steps, ((t0, t1), (t1, t2), (t2, t3))):
                steps[key].append((b[0] - a[0], b[1] - a[1]))
    for key, values in steps.items():
        walls, cpus = zip(*values)
        print(key, statistics.median(walls), min(walls), statistics.median(cpus))
    """
)


def child_env(bytecode_cache: Path | None, source: Path = ROOT) -> dict[str, str]:
    """The environment of the timed children, importing uqrail from ``source``."""
    env = dict(os.environ)
    paths = [str(source), str(source / "plugins")]
    if env.get("PYTHONPATH"):
        paths.append(env["PYTHONPATH"])
    env["PYTHONPATH"] = os.pathsep.join(paths)
    if bytecode_cache is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(bytecode_cache)
    else:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        env.pop("PYTHONPYCACHEPREFIX", None)
    return env


def run_once(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of one run of ``argv``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(argv, env=env, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{argv} failed:\n{proc.stderr}")
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="timed runs per row")
    parser.add_argument("--output", help="also write the table to this markdown file")
    parser.add_argument(
        "--baseline",
        type=Path,
        metavar="SOURCE",
        help="also time the uqrail rows with the uqrail of another source tree (an older "
        "commit's, unpacked by git archive), interleaved with this one's",
    )
    parser.add_argument(
        "--no-bytecode-cache",
        action="store_true",
        help="compile uqrail's source in every run (PYTHONDONTWRITEBYTECODE=1)",
    )
    args = parser.parse_args(argv)
    py = sys.executable
    with tempfile.TemporaryDirectory() as folder:
        cache = None if args.no_bytecode_cache else Path(folder) / "pycache"
        env = child_env(cache)
        out = str(Path(folder) / "deterministic.nc")
        rows = [
            ("bare interpreter (`python -c pass`)", [py, "-c", "pass"]),
            ("`import numpy`", [py, "-c", "import numpy"]),
            ("`import numpy, xarray, netCDF4`", [py, "-c", "import numpy, xarray, netCDF4"]),
            (
                "`import numpy, xarray, netCDF4, scipy.linalg`",
                [py, "-c", "import numpy, xarray, netCDF4, scipy.linalg"],
            ),
            ("`uqrail --help`", [py, "-c", CLI, "--help"]),
            ("`uqrail --version`", [py, "-c", CLI, "--version"]),
            ("`uqrail plugins`", [py, "-c", CLI, "plugins"]),
            (
                "`uqrail run deterministic.toml` (whole process)",
                [py, "-c", CLI, "run", str(STUDY), "-o", out, "--force", "-q"],
            ),
        ]
        envs = {label: env for label, _ in rows}
        if args.baseline is not None:
            base_env = child_env(cache, args.baseline.resolve())
            for label, command in list(rows):
                if label.startswith("`uqrail"):
                    rows.append((f"{label}, baseline", command))
                    envs[f"{label}, baseline"] = base_env
        load_before = os.getloadavg()
        started = time.perf_counter()
        # interleaved: each round runs every row once, so a change of the host's load
        # during the run falls on all rows alike; the first round is untimed
        times: dict[str, list[tuple[float, float]]] = {label: [] for label, _ in rows}
        for round_ in range(args.repeat + 1):
            for label, command in rows:
                measured = run_once(command, envs[label])
                if round_:
                    times[label].append(measured)
            print(f"round {round_} done, load {os.getloadavg()[0]:.2f}", file=sys.stderr)
        results = [(label, *map(list, zip(*times[label], strict=True))) for label, _ in rows]
        proc = subprocess.run(
            [py, "-c", IN_PROCESS, str(STUDY), str(args.repeat)],
            env=env,
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        )
        inside = {}
        for line in proc.stdout.splitlines():
            key, median, smallest, cpu = line.split()
            inside[key] = (float(median), float(smallest), float(cpu))
        elapsed = time.perf_counter() - started
        load_after = os.getloadavg()
    lines = table(results, inside, args, load_before, load_after, elapsed)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.output:
        Path(args.output).write_text(text)
    return 0


def table(results, inside, args, load_before, load_after, elapsed) -> list[str]:
    """The markdown report."""

    def medians(label_part: str) -> tuple[float, float]:
        _, walls, cpus = next(r for r in results if label_part in r[0])
        return statistics.median(walls), statistics.median(cpus)

    bare_wall, bare_cpu = medians("bare interpreter")
    floor_wall, floor_cpu = medians("netCDF4`")
    lines = [
        "# Start-up: whole `uqrail` processes beside the method alone",
        "",
        f"`python benchmarks/startup.py --repeat {args.repeat}"
        + (" --no-bytecode-cache" if args.no_bytecode_cache else "")
        + (f" --baseline {args.baseline}" if args.baseline else "")
        + f"`; {platform.python_implementation()} {platform.python_version()}, "
        f"{os.cpu_count()} CPUs, {platform.machine()}.",
        f"Load average (1, 5, 15 min) before: {', '.join(f'{x:.2f}' for x in load_before)}; "
        f"after: {', '.join(f'{x:.2f}' for x in load_after)} ({elapsed:.0f} s in all).",
        "Bytecode: "
        + (
            "compiled in every run (no cache)."
            if args.no_bytecode_cache
            else "cached after the untimed round, as an installed package has it."
        ),
        "Rows interleaved: each of the "
        f"{args.repeat} timed rounds runs every row once. Wall: median and smallest; CPU: the "
        "child's user + system time, median (less disturbed by other work on a shared host "
        "than the wall clock). Absolute times depend on the host and its load: the ratios to "
        "the floors are the figures to compare.",
        *(
            [f"Baseline rows: the uqrail of `{args.baseline}`, in the same rounds."]
            if args.baseline
            else []
        ),
        "",
        "| process | wall median (s) | wall min (s) | CPU median (s) "
        "| wall × bare interpreter | wall × floor | CPU × floor |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for label, walls, cpus in results:
        wall, cpu = statistics.median(walls), statistics.median(cpus)
        lines.append(
            f"| {label} | {wall:.3f} | {min(walls):.3f} | {cpu:.3f} "
            f"| {wall / bare_wall:.1f} | {wall / floor_wall:.2f} | {cpu / floor_cpu:.2f} |"
        )
    lines += [
        "",
        "Floor: `import numpy, xarray, netCDF4`, which a run that writes a netCDF result "
        f"cannot avoid ({floor_wall:.3f} s wall, {floor_cpu:.3f} s CPU; bare interpreter "
        f"{bare_wall:.3f} s, {bare_cpu:.3f} s).",
        "",
        "The same study inside one process, after its imports (median of "
        f"{args.repeat} after an untimed one; the method as `uqrail run` calls it, BLAS "
        "limit included):",
        "",
        "| step | wall median (s) | wall min (s) | CPU median (s) |",
        "|---|---:|---:|---:|",
    ]
    for key, label in (
        ("build", "building the study (model, checks)"),
        ("method", "the deterministic method on the three speeds (`run_built`)"),
        ("write", "writing the netCDF file"),
    ):
        wall, smallest, cpu = inside[key]
        lines.append(f"| {label} | {wall:.3f} | {smallest:.3f} | {cpu:.3f} |")
    return lines


if __name__ == "__main__":
    sys.exit(main())
