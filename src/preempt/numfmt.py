"""Numbers as messages show them: a limit in an error reads `1e12`, not `1e+12`.

Shared by the libraries' input checks (`preempt.makespan.params`) and the commands'
argparse types (`preempt.stages.arguments`), so a range reads the same wherever it is
refused.
"""

from __future__ import annotations


def sci(x: float) -> str:
    """A limit for a message: 1e12 (not 1e+12), 0.5, or the exact digits of an integer that
    a short form would round."""
    text = f"{x:g}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}e{int(exponent)}"
    return str(x) if isinstance(x, int) and float(text) != x else text
