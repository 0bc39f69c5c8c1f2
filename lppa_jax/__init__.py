"""lppa_jax: LPPA developmental exploration (learning progress + predictability splitting) in JAX/MJX."""
from lppa_jax.progress import learning_progress  # noqa: F401  (light: pure jax.numpy, no mujoco)
