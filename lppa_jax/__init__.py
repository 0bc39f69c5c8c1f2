"""lppa_jax: LPPA developmental exploration (learning progress + predictability splitting) in JAX/MJX."""
