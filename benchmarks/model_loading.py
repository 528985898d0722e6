"""Model loading: the cost of unit annotations.

The gallery's quarter-car model (a bond graph with its parameter values, inputs, outputs and
settings) is loaded from the same file with and without ten unit annotations, in one process.
pint's unit registry is built once per process, when the first unit is checked; the first
load with units pays for it, every later one only parses its units. Target (issue 12): a file
with ten unit annotations loads in under 1.5x the time of the same file without them.

Run: ``python benchmarks/model_loading.py``.
"""

from __future__ import annotations

import re
import statistics
import tempfile
import time
from pathlib import Path

from bondsim.io import load

GALLERY = Path(__file__).parent.parent / "examples" / "gallery" / "quarter_car.toml"
_QUANTITY = re.compile(r'\{ value = (.+?), unit = "[^"]*" \}')


def texts() -> tuple[str, str]:
    """The gallery's quarter car with its nine unit annotations and one more (``t``), and the
    same file with the units removed."""
    annotated = GALLERY.read_text() + '\n[units]\nt = "s"\n'
    return annotated, _QUANTITY.sub(r"\1", GALLERY.read_text())


def timed(path: Path, repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        load(path)
        times.append(time.perf_counter() - start)
    return times


def main(repeat: int = 20) -> None:
    folder = Path(tempfile.mkdtemp())
    plain, annotated = folder / "plain.toml", folder / "units.toml"
    with_text, plain_text = texts()
    plain.write_text(plain_text)
    annotated.write_text(with_text)
    units = with_text.count("unit = ") + 1
    load(plain)  # imports and first derivation, outside the measurement
    first = timed(annotated, 1)[0]  # builds the unit registry
    without = timed(plain, repeat)
    with_units = timed(annotated, repeat)
    median_without = statistics.median(without)
    median_with = statistics.median(with_units)
    print(f"{units} unit annotations, median of {repeat} loads in one process\n")
    print("| file | load (ms) | ratio |")
    print("|---|---:|---:|")
    print(f"| without units | {median_without * 1e3:.1f} | 1.00 |")
    print(f"| with units | {median_with * 1e3:.1f} | {median_with / median_without:.2f} |")
    print(f"| with units, first load (builds the registry) | {first * 1e3:.1f} | "
          f"{first / median_without:.2f} |")


if __name__ == "__main__":
    main()
