"""The names every layer shares, in a module that imports nothing: the strategies (their ids are the int32
``LearnerParams.strategy`` values, in this order) and the world names a sweep accepts.  The command line,
the verdicts and the learner read them from here, so that a light path (``--help``, a refusal of bad
input, reading results) never imports jax and no module keeps a copy."""

STRATEGY_NAMES = ("lppa", "random", "variance", "riac", "alpgmm")
STRATEGY_IDS = {name: i for i, name in enumerate(STRATEGY_NAMES)}
THESIS_STRATEGIES = STRATEGY_NAMES[:3]          # §8.2.2's comparison: the default of a sweep
PEER_STRATEGIES = STRATEGY_NAMES[3:]            # plug-ins with state of their own (lppa_jax.peers.registry)

# analytic, pure JAX: lppa_jax.toy_world, lppa_jax.control_world, lppa_jax.progress_control_world
PURE_WORLDS = ("toy", "control", "control-curves")
