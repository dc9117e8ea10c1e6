"""Plugin discovery through entry points: listing, lookup, failures, duplicates."""

import importlib.metadata
import sys
import types

import pytest

import uqrail
from uqrail import registry as reg
from uqrail.errors import (
    DuplicatePluginError,
    PluginLoadError,
    PluginLoadWarning,
    PluginNotFoundError,
)
from uqrail.interfaces import UQMethod


def _fake_method(method_name):
    class Fake(UQMethod):
        name = method_name
        description = "a fake method\nsecond line"
        propagates_uncertainty = False

        def _run(self, problem, rng, progress):
            raise AssertionError("not run")

    return Fake


def _plugin_module(modname, *classes):
    module = types.ModuleType(modname)

    @uqrail.hookimpl
    def uqrail_uq_methods():
        return list(classes)

    module.uqrail_uq_methods = uqrail_uq_methods
    return module


@pytest.fixture
def fake_entry_points(monkeypatch):
    """Replace the installed entry points with fakes; returns the list to fill."""
    eps = []
    real = importlib.metadata.entry_points

    def entry_points(**kwargs):
        if kwargs.get("group") == reg.ENTRY_POINT_GROUP:
            return list(eps)
        return real(**kwargs)

    monkeypatch.setattr(reg.importlib.metadata, "entry_points", entry_points)
    return eps


def _ep(name, module, monkeypatch, obj=None):
    if obj is not None:
        monkeypatch.setitem(sys.modules, module, obj)
    return importlib.metadata.EntryPoint(name, module, reg.ENTRY_POINT_GROUP)


def test_builtins_come_from_entry_points():
    registry = reg.PluginRegistry(autoload=True)
    entries = {(e.kind, e.name): e for e in registry.entries()}
    for key in (("model", "sdof"), ("uq_method", "deterministic"), ("excitation", "white-noise")):
        assert key in entries
        assert entries[key].distribution == "uqrail"
    assert entries[("model", "sdof")].plugin == "sdof"


def test_autoload_switch(monkeypatch):
    monkeypatch.setenv(reg.AUTOLOAD_ENV, "1")
    assert reg.PluginRegistry().entries() == []


def test_unknown_name_lists_installed_and_suggests():
    registry = reg.PluginRegistry(autoload=True)
    with pytest.raises(PluginNotFoundError) as info:
        registry.get("uq_method", "determinstic")
    message = str(info.value)
    assert "Did you mean 'deterministic'?" in message
    installed = message.split("Installed uq_method plugins: ")[1]
    assert "'deterministic'" in installed.split(", ")
    with pytest.raises(PluginNotFoundError, match="unknown plugin kind"):
        registry.get("metod", "x")


def test_failing_import_warns_and_names_entry_point(fake_entry_points, monkeypatch):
    good = _plugin_module("fake_good", _fake_method("fake-good"))
    fake_entry_points.append(_ep("good", "fake_good", monkeypatch, good))
    fake_entry_points.append(_ep("broken", "fake_module_that_does_not_exist", monkeypatch))
    with pytest.warns(PluginLoadWarning, match="'broken' = 'fake_module_that_does_not_exist'"):
        registry = reg.PluginRegistry(autoload=True)
    assert registry.names("uq_method") == ["fake-good"]
    assert registry.entry("uq_method", "fake-good").description == "a fake method"


def test_two_plugins_with_one_name_is_an_error(fake_entry_points, monkeypatch):
    first = _plugin_module("fake_a", _fake_method("same"))
    second = _plugin_module("fake_b", _fake_method("same"))
    fake_entry_points.append(_ep("a", "fake_a", monkeypatch, first))
    fake_entry_points.append(_ep("b", "fake_b", monkeypatch, second))
    registry = reg.PluginRegistry(autoload=True)
    with pytest.raises(DuplicatePluginError, match="two plugins provide a uq_method named 'same'"):
        registry.get("uq_method", "same")


def test_wrong_class_is_skipped_with_a_warning():
    registry = reg.PluginRegistry(autoload=False)
    registry.register(_plugin_module("fake_bad", object), name="bad")
    with pytest.warns(PluginLoadWarning, match="not a named UQMethod subclass"):
        assert registry.names("uq_method") == []


def test_register_by_hand_and_refresh():
    registry = reg.PluginRegistry(autoload=False)
    registry.register(_plugin_module("fake_x", _fake_method("by-hand")), name="x")
    assert registry.get("uq_method", "by-hand").name == "by-hand"
    with pytest.raises(DuplicatePluginError):
        registry.register(_plugin_module("fake_y"), name="x")
    assert reg.refresh() is reg.get_registry()


def _ref_module(modname, *refs):
    module = types.ModuleType(modname)

    @uqrail.hookimpl
    def uqrail_uq_methods():
        return list(refs)

    module.uqrail_uq_methods = uqrail_uq_methods
    return module


def test_a_referenced_class_is_listed_without_importing_its_module(monkeypatch, tmp_path):
    (tmp_path / "fake_lazy_target.py").write_text(
        "from uqrail.interfaces import UQMethod\n"
        "class Fake(UQMethod):\n"
        "    name = 'lazy-one'\n"
        "    description = 'a lazy method'\n"
        "    propagates_uncertainty = False\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "fake_lazy_target", raising=False)
    ref = uqrail.PluginRef("fake_lazy_target:Fake", "lazy-one", "a lazy method\nmore")
    registry = reg.PluginRegistry(autoload=False)
    registry.register(_ref_module("fake_refs", ref), name="refs")
    assert registry.names("uq_method") == ["lazy-one"]
    assert registry.entry("uq_method", "lazy-one").description == "a lazy method"
    assert "fake_lazy_target" not in sys.modules
    cls = registry.get("uq_method", "lazy-one")
    assert cls is sys.modules["fake_lazy_target"].Fake
    assert registry.get("uq_method", "lazy-one") is cls
    monkeypatch.delitem(sys.modules, "fake_lazy_target")


def test_a_broken_reference_fails_on_use_naming_the_plugin():
    registry = reg.PluginRegistry(autoload=False)
    refs = [
        uqrail.PluginRef("fake_module_that_does_not_exist:X", "missing", "gone"),
        uqrail.PluginRef("uqrail.errors:NoSuchClass", "no-attribute", "none"),
        uqrail.PluginRef("uqrail.errors:__all__", "not-a-class", "a list"),
        uqrail.PluginRef("uqrail.errors:UqrailError", "wrong-kind", "not a method"),
    ]
    registry.register(_ref_module("fake_broken_refs", *refs), name="broken")
    assert registry.names("uq_method") == ["missing", "no-attribute", "not-a-class", "wrong-kind"]
    messages = {
        "missing": "importing 'fake_module_that_does_not_exist' failed",
        "no-attribute": "has no attribute 'NoSuchClass'",
        "not-a-class": "is not a class",
        "wrong-kind": "not a UQMethod subclass",
    }
    for name, message in messages.items():
        with pytest.raises(PluginLoadError, match=message) as info:
            registry.get("uq_method", name)
        assert f"{name!r}" in str(info.value)


def test_a_reference_whose_class_has_another_name_is_refused(monkeypatch):
    target = types.ModuleType("fake_renamed_target")
    target.Fake = _fake_method("real-name")
    monkeypatch.setitem(sys.modules, "fake_renamed_target", target)
    registry = reg.PluginRegistry(autoload=False)
    ref = uqrail.PluginRef("fake_renamed_target:Fake", "declared-name", "x")
    registry.register(_ref_module("fake_renamed", ref), name="renamed")
    with pytest.raises(PluginLoadError, match="the class's name is 'real-name'"):
        registry.get("uq_method", "declared-name")


@pytest.mark.parametrize("target", ["no_colon", ":Cls", "module:", ""])
def test_a_reference_needs_module_and_class(target):
    with pytest.raises(ValueError, match=r"package\.module:ClassName"):
        uqrail.PluginRef(target, "x", "y")


def test_two_references_to_one_class_are_one_plugin(monkeypatch):
    target = types.ModuleType("fake_shared_target")
    target.Fake = _fake_method("shared")
    monkeypatch.setitem(sys.modules, "fake_shared_target", target)
    ref = uqrail.PluginRef("fake_shared_target:Fake", "shared", "x")
    other = uqrail.PluginRef("fake_other_target:Fake", "shared", "x")
    registry = reg.PluginRegistry(autoload=False)
    registry.register(_ref_module("fake_s1", ref), name="s1")
    registry.register(_ref_module("fake_s2", ref), name="s2")
    assert registry.get("uq_method", "shared") is target.Fake
    registry.register(_ref_module("fake_s3", other), name="s3")
    with pytest.raises(DuplicatePluginError, match="named 'shared'"):
        registry.get("uq_method", "shared")


def test_every_builtin_reference_matches_its_class():
    # what `uqrail plugins` prints without importing a class is what the class says
    registry = reg.PluginRegistry(autoload=True)
    builtin = [e for e in registry.entries() if e.distribution == "uqrail"]
    assert len(builtin) >= 20
    for entry in builtin:
        assert isinstance(entry.source, uqrail.PluginRef), entry.name
        cls = entry.cls
        assert issubclass(cls, reg.base_class(entry.kind))
        assert cls.name == entry.name
        assert str(cls.description).strip().splitlines()[0] == entry.description, entry.name


def _with_a_broken_method():
    registry = reg.PluginRegistry(autoload=True)
    broken = uqrail.PluginRef("fake_module_that_does_not_exist:Method", "broken-method", "x")
    registry.register(_ref_module("fake_broken_method", broken), name="broken")
    return registry


def test_a_broken_method_the_study_does_not_use_does_not_stop_it():
    # the methods listed in messages (those taking dependent inputs, those propagating
    # uncertainty) skip one that does not import; using it names the plugin
    from uqrail.study import Study, build_study

    registry = _with_a_broken_method()
    sdof = (
        '[model]\nname = "sdof"\n[excitation]\nname = "white-noise"\n'
        "[frequency]\nmin = 1.0\nmax = 10.0\npoints = 4\n"
        '[[uncertain]]\nparameter = "k"\ndistribution = "uniform"\nlower = 9e3\nupper = 1.1e4\n'
        '[[uncertain]]\nparameter = "c"\ndistribution = "uniform"\nlower = 15.0\nupper = 25.0\n'
    )
    correlated = '[correlation]\nparameters = ["k", "c"]\nmatrix = [[1.0, 0.5], [0.5, 1.0]]\n'
    build_study(Study.from_text(sdof + correlated + '[method]\nname = "monte-carlo"\n'), registry)
    with pytest.raises(uqrail.StudyError, match="methods that take dependent parameters") as info:
        galerkin = '[method]\nname = "galerkin-pce"\n'
        build_study(Study.from_text(sdof + correlated + galerkin), registry)
    assert "monte-carlo" in str(info.value) and "broken-method" not in str(info.value)
    with pytest.raises(uqrail.StudyError, match="ignores uncertainty") as info:
        build_study(Study.from_text(sdof + '[method]\nname = "deterministic"\n'), registry)
    assert "collocation" in str(info.value) and "broken-method" not in str(info.value)
    with pytest.raises(PluginLoadError, match="listed by plugin 'broken' of <registered>"):
        registry.get("uq_method", "broken-method")


def test_a_class_and_a_reference_to_it_are_one_plugin(monkeypatch):
    target = types.ModuleType("fake_both_target")
    target.Fake = _fake_method("both-ways")
    monkeypatch.setitem(sys.modules, "fake_both_target", target)
    registry = reg.PluginRegistry(autoload=False)
    registry.register(_plugin_module("fake_as_class", target.Fake), name="as-class")
    ref = uqrail.PluginRef("fake_both_target:Fake", "both-ways", "a fake method")
    registry.register(_ref_module("fake_as_ref", ref), name="as-ref")
    assert registry.get("uq_method", "both-ways") is target.Fake
