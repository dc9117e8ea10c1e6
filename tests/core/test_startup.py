"""Each command imports what it needs: ``--help`` and ``--version`` no numerical
stack, ``plugins`` none either (the built-in plugins list their classes by
reference), a deterministic run neither chaospy, scikit-learn, dask nor matplotlib,
nor the modules of the plugins it does not use (checked through ``sys.modules`` in
a fresh interpreter)."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

HEAVY = ("numpy", "scipy", "chaospy", "xarray", "netCDF4", "dask", "distributed", "matplotlib")
#: what listing the plugins must not import
NOT_FOR_PLUGINS = (
    "numpy",
    "scipy",
    "chaospy",
    "numpoly",
    "xarray",
    "pandas",
    "sklearn",
    "dask",
    "distributed",
    "netCDF4",
    "matplotlib",
)
#: what a run without uncertain parameters must not import: UQ, Dask and plotting
#: libraries, and the modules of the plugin classes it does not use
NOT_FOR_DETERMINISTIC = (
    "scipy",
    "chaospy",
    "numpoly",
    "sklearn",
    "dask",
    "distributed",
    "matplotlib",
    "uqrail_methods.collocation",
    "uqrail_methods.galerkin",
    "uqrail_methods.monte_carlo",
    "uqrail_methods.regression",
    "uqrail_metrics.gb5599",
    "uqrail_metrics.sobol",
    "uqrail_sdof.model",
)
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def loaded_after(argv: list[str], modules: tuple[str, ...]) -> tuple[list[str], str]:
    """Which of ``modules`` a fresh interpreter holds after ``uqrail <argv>``, and its stdout."""
    code = textwrap.dedent(
        f"""
        import sys
        from uqrail.cli import main
        status = main({argv!r})
        loaded = sorted(
            m for m in {modules!r}
            if m in sys.modules or any(k.startswith(m + ".") for k in sys.modules)
        )
        print("status:", status, "loaded:", ",".join(loaded), file=sys.stderr)
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("status: 0 loaded:"), proc.stderr
    loaded = last.removeprefix("status: 0 loaded:").strip()
    return (loaded.split(",") if loaded else []), proc.stdout


@pytest.mark.parametrize("argument", ["--help", "--version"])
def test_no_heavy_module_is_imported(argument):
    code = textwrap.dedent(
        f"""
        import sys
        from uqrail.cli import main
        try:
            main([{argument!r}])
        except SystemExit:
            pass
        heavy = sorted({{m.split(".")[0] for m in sys.modules}} & set({HEAVY!r}))
        print("loaded:", ",".join(heavy), file=sys.stderr)
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.strip().endswith("loaded:"), proc.stderr


def test_listing_the_plugins_imports_no_numerical_library():
    loaded, listing = loaded_after(["plugins"], NOT_FOR_PLUGINS)
    assert loaded == []
    # and the listing is whole: a class of every built-in plugin, with its summary
    for name in ("sdof", "vehicle10", "periodic-symplectic", "xiang2016", "galerkin-pce", "sobol"):
        assert f" {name} " in listing
    assert "Intrusive polynomial chaos" in listing


def test_a_deterministic_run_imports_no_uq_dask_or_plotting_library(tmp_path):
    study = EXAMPLES / "xiang2016" / "deterministic.toml"
    out = tmp_path / "deterministic.nc"
    loaded, _ = loaded_after(["run", str(study), "-o", str(out), "-q"], NOT_FOR_DETERMINISTIC)
    assert loaded == []
    assert out.is_file()


def test_the_blas_limit_reaches_a_library_that_a_method_loads_when_it_runs():
    # the sdof model loads no scipy: a method importing scipy.linalg in its run (as the
    # built-in ones now do) must still run on one BLAS thread in every BLAS library
    code = textwrap.dedent(
        """
        import sys
        from threadpoolctl import threadpool_info
        import uqrail
        from uqrail.runner import run_built
        built = uqrail.build_study(uqrail.Study.from_file(sys.argv[1]))
        assert "scipy.linalg" not in sys.modules
        seen = []
        original = type(built.method)._run
        def spy(self, problem, rng, progress):
            import scipy.linalg
            seen.append(sorted({i["num_threads"] for i in threadpool_info()}))
            return original(self, problem, rng, progress)
        type(built.method)._run = spy
        before = {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
        run_built(built)
        print(seen)
        # and after the run scipy's BLAS has the count numpy's has again
        after = {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
        print(after == before, len(threadpool_info()))
        """
    )
    study = EXAMPLES / "sdof" / "white_noise.toml"
    env = {**os.environ, "UQRAIL_BLAS_THREADS": "1"}
    proc = subprocess.run(
        [sys.executable, "-c", code, str(study)], capture_output=True, text=True, env=env
    )
    assert proc.returncode == 0, proc.stderr
    seen, restored = proc.stdout.strip().splitlines()
    assert seen == "[[1]]"
    assert restored.startswith("True") and int(restored.split()[1]) >= 2, restored


def test_the_lazy_names_resolve():
    import uqrail

    for name in uqrail.__all__:
        assert getattr(uqrail, name) is not None
    with pytest.raises(AttributeError):
        uqrail.no_such_name  # noqa: B018
