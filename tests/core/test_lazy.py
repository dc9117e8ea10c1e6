"""A package's names imported from its submodules on first use (uqrail.lazy.attach)."""

import subprocess
import sys
import textwrap

import pytest

from uqrail.lazy import attach


def test_a_plugin_package_imports_a_submodule_when_a_name_is_first_used():
    code = textwrap.dedent(
        """
        import sys
        import uqrail_track
        assert "uqrail_track.symplectic" not in sys.modules, "imported with the package"
        assert "numpy" not in sys.modules
        receptance = uqrail_track.receptance
        from uqrail_track.symplectic import receptance as direct
        assert receptance is direct
        assert "receptance" in dir(uqrail_track) and "receptance" in uqrail_track.__all__
        assert "uqrail_track.fields" not in sys.modules, "only the submodule asked for"
        print("ok")
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"


@pytest.mark.parametrize(
    "package",
    [
        "uqrail_irregularity",
        "uqrail_methods",
        "uqrail_metrics",
        "uqrail_sdof",
        "uqrail_track",
        "uqrail_vehicle10",
    ],
)
def test_every_listed_name_of_a_plugin_package_resolves(package):
    module = __import__(package)
    assert module.__all__, package
    for name in module.__all__:
        assert getattr(module, name) is not None
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018


def test_a_name_under_two_submodules_is_refused():
    with pytest.raises(ValueError, match="'x' is listed under two submodules"):
        attach("some_package", {"a": ["x"], "b": ["x"]})
