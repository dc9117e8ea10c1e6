"""Constructor-keyword settings of plugins (uqrail.interfaces.configurable)."""

from uqrail.interfaces.configurable import Configurable


class _Plugin(Configurable):
    _unreported_settings = ["secret"]  # noqa: RUF012 (a list, as a plugin author may write it)

    def __init__(self, order: int = 2, *, tol: float = 1e-8, secret: str = "", **extra) -> None:
        self.order = order
        self.tol = tol
        self.secret = secret


class _Other(Configurable):
    def __init__(self, order: int = 3) -> None:
        self.order = order


def test_settings_are_the_constructor_keywords_less_the_unreported():
    assert _Plugin.setting_names() == ("order", "tol")
    assert _Plugin(order=4, tol=1e-6, secret="x").get_params() == {"order": 4, "tol": 1e-6}
    assert repr(_Plugin()) == "_Plugin(order=2, tol=1e-08)"


def test_each_class_keeps_its_own_settings():
    assert _Other.setting_names() == ("order",)
    assert _Plugin.setting_names() == ("order", "tol")
    assert _Other(order=5).get_params() == {"order": 5}
