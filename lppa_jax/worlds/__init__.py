"""The worlds a learner can explore: ``robot`` (the thesis's simulated UR10, MuJoCo), and three analytic
worlds in pure JAX for tests and quick looks: ``toy``, ``positive_control`` and ``progress_control``."""
