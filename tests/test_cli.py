"""The ``bondsim`` command, run as a subprocess on gallery models."""

import csv
import subprocess
import sys
from pathlib import Path

import pytest

GALLERY = Path(__file__).parent.parent / "examples" / "gallery"
MSD = str(GALLERY / "mass_spring_damper.toml")


def bondsim(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bondsim.cli", *args], capture_output=True,
                          text=True, timeout=120)


def test_check_prints_the_causality_report():
    run = bondsim("check", MSD)
    assert run.returncode == 0, run.stderr
    assert "bond 1 (F -> v): stroke at v (head)" in run.stdout
    assert "derivative causality: none" in run.stdout
    assert "ok: 2 states" in run.stdout


def test_check_warns_about_derivative_causality():
    run = bondsim("check", str(GALLERY / "parallel_capacitors.toml"))
    assert run.returncode == 0, run.stderr
    assert "warning: C:C2 is in derivative causality" in run.stdout


@pytest.mark.parametrize("option, expected", [
    (None, "dp_m/dt = F - b*p_m/m - k*q_k"),
    ("--latex", r"\dot{p}_{m} &= F - \frac{b p_{m}}{m} - k q_{k}"),
    ("--listing", "dp_m/dt = e[2]"),
])
def test_equations(option, expected):
    run = bondsim("equations", MSD, *([option] if option else []))
    assert run.returncode == 0, run.stderr
    assert expected in run.stdout


def test_linearize_numeric_at_a_point():
    run = bondsim("linearize", MSD, "--numeric", "--at", "b=0.5", "q_k=0.1")
    assert run.returncode == 0, run.stderr
    assert "A = [[-0.5, -4], [1, 0]]" in run.stdout
    assert "C = [[0, 4], [0, 1]]" in run.stdout
    assert "Fk/F = " in run.stdout and "Poles:" in run.stdout


def test_simulate_writes_csv_and_a_plot(tmp_path):
    out, png = tmp_path / "msd.csv", tmp_path / "msd.png"
    run = bondsim("simulate", MSD, "--t-end", "30", "-o", str(out), "--plot", str(png),
                  "--progress")
    assert run.returncode == 0, run.stderr
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["t", "p_m", "q_k", "F", "Fk", "x"]
    assert float(rows[-1][0]) == 30.0
    assert float(rows[-1][2]) == pytest.approx(0.25, abs=2e-3)  # F/k
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert "simulating" in run.stderr


def test_draw_svg(tmp_path):
    svg = tmp_path / "msd.svg"
    run = bondsim("draw", MSD, "-o", str(svg))
    assert run.returncode == 0, run.stderr
    assert svg.read_text().count('class="bond"') == 4


def test_a_broken_file_names_its_line(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text(Path(MSD).read_text().replace("1:v -> R:b", "1:v => R:b"))
    run = bondsim("check", str(broken))
    assert run.returncode == 2
    assert "broken.toml, line 9, column 5" in run.stderr


def test_usage_errors_exit_with_2(tmp_path):
    from bondsim.cli import main

    assert main(["linearize", MSD, "--at", "zz=1"]) == 2
    assert main(["check", str(tmp_path / "missing.toml")]) == 2
    assert main(["draw", MSD, "-o", str(tmp_path / "g.pdf")]) == 2
    assert main(["frobnicate"]) == 2
    assert main(["simulate", "--help"]) == 0
