"""The machine a run is computed on, as a sweep records it and a figure states it."""
from __future__ import annotations

import time


def utc_now() -> str:
    """The time stamp a sweep records when it finishes and a command's figure carries, e.g. "2026-12-24 11:21 UTC"."""
    return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())


def recorded_hardware(config: dict) -> str:
    """A sweep's config.json ``host_cpu`` and ``device``, as a figure or a comparison states them."""
    return ", ".join(str(x) for x in (config.get("host_cpu"), config.get("device")) if x) or "hardware not recorded"


def machine_cpu() -> str:
    """The host CPU's model and widest vector unit, e.g. ``"Intel(R) Xeon(R) Processor @ 2.60GHz, AVX-512"``.
    XLA compiles for the host's vector units, so the IK plans' and the learner's last bits, and through the
    reach's contacts whole outcomes, differ between CPU kinds: a sweep records it (config.json ``host_cpu``)."""
    import platform

    try:
        with open("/proc/cpuinfo") as f:
            lines = f.read().splitlines()
    except OSError:
        return platform.processor() or platform.machine() or "unknown"
    model = next((ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("model name")), platform.machine())
    flags = set(next((ln.split(":", 1)[1].split() for ln in lines if ln.startswith("flags")), []))
    vector = "AVX-512" if "avx512f" in flags else "AVX2" if "avx2" in flags else "no AVX2"
    return f"{model}, {vector}"
