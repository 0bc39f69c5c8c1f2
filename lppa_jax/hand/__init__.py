"""The hand forward model (thesis §6.2.2, §8.3): ``model`` (the design and the public names), ``config``
(sizes, ``HandModelConfig``; light, no jax), ``network`` (the LSTM and one model's functions), ``stacked``
(stacks of models in one vmap), ``retraining`` (the sweep's schedule, retrain-and-evaluate, summary entry)."""
