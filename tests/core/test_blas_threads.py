"""The BLAS threads of an in-process solve: one by default, set by the study or the
environment, applied while the method runs and recorded in the result."""

import pytest
from threadpoolctl import threadpool_info

import uqrail
from uqrail.cli import main
from uqrail.compute import BLAS_THREADS_VARIABLE, ComputeSettings, blas_threads
from uqrail.runner import run_built

STUDY = """
[study]
seed = 1
[model]
name = "sdof"
[excitation]
name = "white-noise"
[frequency]
min = 1.0
max = 40.0
points = 16
[method]
name = "deterministic"
"""


def _blas_threads_now():
    return {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}


def test_the_limit_holds_while_the_method_runs_and_is_recorded(monkeypatch):
    monkeypatch.delenv(BLAS_THREADS_VARIABLE, raising=False)
    built = uqrail.build_study(uqrail.Study.from_text(STUDY))
    seen = []
    original = type(built.method)._run

    def spy(self, problem, rng, progress):
        seen.append(_blas_threads_now())
        return original(self, problem, rng, progress)

    monkeypatch.setattr(type(built.method), "_run", spy)
    before = _blas_threads_now()
    result = run_built(built)
    assert seen == [{1}] and result.attrs["blas_threads"] == 1
    assert _blas_threads_now() == before  # restored afterwards
    monkeypatch.setenv(BLAS_THREADS_VARIABLE, "2")
    assert run_built(built).attrs["blas_threads"] == 2
    study = uqrail.Study.from_text(STUDY + "[compute]\nblas_threads = 3\n")
    assert run_built(uqrail.build_study(study)).attrs["blas_threads"] == 3


@pytest.mark.parametrize("value", [0, -1, 1.5, True])
def test_bad_study_values_are_refused(value):
    with pytest.raises(uqrail.ValidationError, match="blas_threads"):
        ComputeSettings(blas_threads=value)


def test_a_bad_environment_value_is_one_message(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(BLAS_THREADS_VARIABLE, "many")
    with pytest.raises(uqrail.UqrailError, match=BLAS_THREADS_VARIABLE):
        blas_threads(ComputeSettings())
    path = tmp_path / "s.toml"
    path.write_text(STUDY)
    assert main(["run", str(path), "-o", str(tmp_path / "o.nc"), "-q"]) == 2
    assert BLAS_THREADS_VARIABLE in capsys.readouterr().err


def test_the_load_time_variables_are_set_for_the_run_and_restored(monkeypatch):
    from uqrail.compute import BLAS_LOAD_VARIABLES, blas_environment

    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")
    for name in BLAS_LOAD_VARIABLES[1:]:
        monkeypatch.delenv(name, raising=False)
    import os

    with blas_environment(1):
        assert {os.environ[name] for name in BLAS_LOAD_VARIABLES} == {"1"}
    assert os.environ["OPENBLAS_NUM_THREADS"] == "3"
    assert not any(name in os.environ for name in BLAS_LOAD_VARIABLES[1:])
    with pytest.raises(RuntimeError), blas_environment(2):
        raise RuntimeError
    assert os.environ["OPENBLAS_NUM_THREADS"] == "3"
