"""A command's ``main(argv)`` run in the test's own process, as its command line would run it: a fresh
process costs ≈ 4 s of imports (jax, ml_dtypes, mujoco) on the 2-core CPU, so each command's refusals are
checked here and one of them, as a user types it, in a subprocess."""
import subprocess
import sys


def _error_lines(stderr: str) -> list[str]:
    # A missing optional backend (MJX Warp) logs one "Failed to import …" line at its first import.
    return [line for line in stderr.strip().splitlines() if not line.startswith("Failed to import")]


def in_process(main, argv, capsys) -> tuple[int, list[str], str]:
    """(exit status, stderr lines, stderr) of ``main(argv)``; argparse's own errors raise SystemExit."""
    try:
        code = main(argv)
    except SystemExit as stop:
        code = stop.code
    err = capsys.readouterr().err
    return code, _error_lines(err), err


def as_typed(module: str, argv, **kwargs) -> tuple[int, list[str], str]:
    """The same for ``python -m module *argv`` in a fresh process."""
    p = subprocess.run([sys.executable, "-m", module, *argv], capture_output=True, text=True, timeout=120, **kwargs)
    return p.returncode, _error_lines(p.stderr), p.stderr


def assert_one_line_refusal(result, context) -> None:
    code, lines, err = result
    assert code == 2, (context, err)
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in err, (context, err)
