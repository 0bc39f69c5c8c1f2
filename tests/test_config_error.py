"""lppa_jax.config_error.ConfigError: the fields a refusal names, kept apart from its prose."""
import pytest

from lppa_jax.config_error import ConfigError


def test_fields_render_as_the_caller_names_them():
    err = ConfigError("{} must exceed {} (a {{literal}} brace)", ("n_interactions", 100), ("n_bootstrap", 500))
    assert isinstance(err, ValueError)
    assert str(err) == "n_interactions=100 must exceed n_bootstrap=500 (a {literal} brace)"
    assert err.render(lambda f, v: f"<{f}:{v}>") == "<n_interactions:100> must exceed <n_bootstrap:500> (a {literal} brace)"
    assert err.fields == (("n_interactions", 100), ("n_bootstrap", 500))


def test_a_bare_field_is_named_without_a_value():
    err = ConfigError("{}: unknown parameter", ("grid", ConfigError.BARE))
    assert str(err) == "grid: unknown parameter"
    assert err.render(lambda f, v: "--" + f if v is ConfigError.BARE else f"--{f} {v}") == "--grid: unknown parameter"


def test_within_puts_a_context_first_and_can_keep_the_inner_names():
    inner = ConfigError("learner params: {} out of range", ("epsilon", 1.5))
    outer = inner.within("{} point epsilon 1.5: ", ("grid", ConfigError.BARE), literal=True)
    flag = lambda f, v: "--" + f if v is ConfigError.BARE else f"--{f} {v}"
    assert str(outer) == "grid point epsilon 1.5: learner params: epsilon=1.5 out of range"
    assert outer.render(flag) == "--grid point epsilon 1.5: learner params: epsilon=1.5 out of range"
    plain = inner.within("{}: ", ("strategies", "lppa"))
    assert plain.render(flag) == "--strategies lppa: learner params: --epsilon 1.5 out of range"
    with pytest.raises(ConfigError, match="strategies=lppa: learner params: epsilon=1.5"):
        raise plain
