"""README.md's "Using the pieces in your own code" block runs as written (extracted from the file)."""
import os

import numpy as np

README = os.path.join(os.path.dirname(__file__), os.pardir, "README.md")


def readme_block(heading: str) -> str:
    """The first ```python block under ``## heading``."""
    with open(README) as f:
        text = f.read()
    section = text.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_own_world_block_runs_as_written(capsys):
    code = readme_block("Using the pieces in your own code")
    assert "learner.ask" in code and "learner.tell" in code and "jax.jit" in code
    namespace = {"__name__": "readme"}
    exec(compile(code, "README.md", "exec"), namespace)
    state = namespace["state"]
    assert int(state.t) == 500 and int(state.n_dropped) == 0          # 300 bootstrap rows + 200 told
    assert np.all(np.isfinite(np.asarray(state.memory.effect)))
    assert np.asarray(state.memory.scored)[300:].sum() > 180            # the loop's predictions were scored
    assert int(state.splits.n) >= 1                                     # the example shows a split happen
    assert capsys.readouterr().out.startswith("leaves ")
