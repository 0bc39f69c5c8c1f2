"""The names every layer shares, in a module that imports nothing: the built-in strategies (their ids, the
``run_strategy`` of a sweep's arrays, are their positions here; ``lppa_jax.registry`` adds others after them)
and the world names a sweep accepts.  The command line and the verdicts read them from here, so that a light
path (``--help``, a refusal of bad input, reading results) never imports jax and no module keeps a copy."""

STRATEGY_NAMES = ("lppa", "random", "variance", "riac", "alpgmm")
STRATEGY_IDS = {name: i for i, name in enumerate(STRATEGY_NAMES)}
THESIS_STRATEGIES = STRATEGY_NAMES[:3]          # §8.2.2's comparison: the default of a sweep
PEER_STRATEGIES = STRATEGY_NAMES[3:]            # the peers from the learning-progress literature (docs/design/peers.md)

# analytic, pure JAX: lppa_jax.worlds.toy, lppa_jax.worlds.positive_control, lppa_jax.worlds.progress_control
PURE_WORLDS = ("toy", "control", "control-curves")
