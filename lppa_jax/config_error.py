"""``ConfigError``: a configuration value outside its rules, with the fields it names kept apart from its prose,
so that a caller can name them in its own words without parsing the message (the sweep command writes
``--interactions 100`` where the library writes ``n_interactions=100``).  Imports nothing.

    raise ConfigError("{} must exceed {} (interactions count the bootstrap)",
                      ("n_interactions", 100), ("n_bootstrap", 500))
    str(err)                                     # 'n_interactions=100 must exceed n_bootstrap=500 (…)'
    err.render(lambda field, value: …)           # the same message with each field named by the caller
"""
from __future__ import annotations


class ConfigError(ValueError):
    """``template`` holds one ``{}`` per named field, in order (a literal brace doubled); ``fields`` are
    (field, value) pairs, the field spelled as its owner spells it: ``n_interactions`` (an
    ``ExperimentConfig`` field), ``hand.steps`` (a field of its ``HandModelConfig``), ``epsilon`` (a
    ``LearnerParams`` field), ``alpgmm.k_max`` (a peer's parameter).  ``literal``: fields that keep their
    own names whoever renders the message (a grid point's, which are not the caller's options).  A field whose
    value is ``BARE`` is named alone, without a value (``grid``: the message is about that option)."""

    BARE = type("Bare", (), {"__repr__": lambda self: "BARE"})()

    def __init__(self, template: str, *fields: tuple[str, object], literal: tuple[int, ...] = ()):
        self.template, self.fields, self.literal = template, tuple((str(f), v) for f, v in fields), tuple(literal)
        super().__init__(self.render())

    @staticmethod
    def plain(field: str, value) -> str:
        """A field as the library names it: ``field=value``, or ``field`` alone for a ``BARE`` one."""
        return field if value is ConfigError.BARE else f"{field}={value}"

    def render(self, name=None) -> str:
        """The message, each field rendered by ``name(field, value)`` (default and for literal fields:
        ``plain``)."""
        return self.template.format(*((ConfigError.plain if i in self.literal or name is None else name)(f, v)
                                      for i, (f, v) in enumerate(self.fields)))

    def within(self, template: str, *fields: tuple[str, object], literal: bool = False) -> "ConfigError":
        """This error in a context: ``template`` (with its own fields, first) followed by this message;
        ``literal``: this message's fields keep their own names (the context's own fields do not)."""
        n = len(fields)
        inner = tuple(range(n, n + len(self.fields))) if literal else tuple(n + i for i in self.literal)
        return ConfigError(template + self.template, *fields, *self.fields, literal=inner)
