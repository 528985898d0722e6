"""Bond-graph drawings: strokes at the ends the causality report gives, SVG and PNG."""

import math
import xml.etree.ElementTree as ET

import pytest

import bondsim as bs
from bondsim.viz.drawing import draw, layout, stroke_ends

SVG = "{http://www.w3.org/2000/svg}"

MSD = bs.BondGraph.from_text("""
    Se:F -> 1:v
    1:v -> I:m
    1:v -> R:b
    1:v -> C:k      compliance = 1/k
""", name="mass_spring_damper")


def bond_groups(svg: str) -> dict[int, ET.Element]:
    root = ET.fromstring(svg)
    return {int(g.get("data-bond")): g for g in root.iter(f"{SVG}g") if g.get("class") == "bond"}


def test_mass_spring_damper_has_four_bonds_with_the_reported_strokes():
    """Mughal Ex. 5.6: strokes at v (from F), at m, at v (for b and k): b and k get flow."""
    report = MSD.assign_causality()
    groups = bond_groups(draw(MSD, engine="layered").svg())
    assert sorted(groups) == [1, 2, 3, 4]
    assert {n: g.get("data-stroke") for n, g in groups.items()} == {
        1: "head", 2: "head", 3: "tail", 4: "tail"}
    for number, group in groups.items():
        bond = MSD.bonds[number - 1]
        receiver = report.strokes[number]
        assert group.get("data-tail") == bond.tail and group.get("data-head") == bond.head
        assert group.get("data-stroke") == ("head" if receiver == bond.head else "tail")
        line = group.find(f"{SVG}line[@class='bond-line']")
        stroke = group.find(f"{SVG}line[@class='causal-stroke']")
        start = float(line.get("x1")), float(line.get("y1"))
        end = float(line.get("x2")), float(line.get("y2"))
        a = float(stroke.get("x1")), float(stroke.get("y1"))
        b = float(stroke.get("x2")), float(stroke.get("y2"))
        middle = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
        at = end if receiver == bond.head else start
        assert math.dist(middle, at) < 0.05  # the stroke sits on the receiving end
        bond_dir = (end[0] - start[0], end[1] - start[1])
        stroke_dir = (b[0] - a[0], b[1] - a[1])
        assert abs(bond_dir[0] * stroke_dir[0] + bond_dir[1] * stroke_dir[1]) < 1e-2 * (
            math.hypot(*bond_dir) * math.hypot(*stroke_dir))  # perpendicular
        arrow = group.find(f"{SVG}polyline[@class='half-arrow']")
        tip = tuple(float(v) for v in arrow.get("points").split()[0].split(","))
        assert math.dist(tip, end) < 0.05  # the half arrow points at the head
        assert group.find(f"{SVG}text").text == str(number)


def test_labels_and_highlights():
    bg = bs.BondGraph.from_text("Se:E -> 1:a\n1:a -> R:R1\n1:a -> 0:b\n0:b -> R:R2\n"
                                "0:b -> 1:c\n1:c -> R:R3\n1:c -> 0:d\n0:d -> C:C\n0:d -> C:C2\n")
    report = bg.assign_causality()
    svg = draw(bg, engine="layered").svg()
    root = ET.fromstring(svg)
    elements = {g.get("data-element"): g for g in root.iter(f"{SVG}g")
                if "element" in (g.get("class") or "").split()}
    assert {g.find(f"{SVG}text").text for g in elements.values()} >= {"Se:E", "1:a", "C:C2"}
    for name in report.derivative_causality:
        assert "derivative" in elements[name].get("class").split()
    for name in {n for loop in report.algebraic_loops for n in loop}:
        assert "algebraic-loop" in elements[name].get("class").split()
    assert report.derivative_causality and report.algebraic_loops
    assert "derivative causality" in svg and "algebraic loop" in svg


def test_sensors_are_drawn_as_signals_and_strokes_read_back():
    bg = bs.BondGraph.from_text("Se:F -> 1:v\n1:v -> I:m\n1:v -> Df:speed")
    drawing = draw(bg, engine="layered")
    assert [(s.sensor, s.target) for s in drawing.signals] == [("speed", "v")]
    assert stroke_ends(drawing.svg()) == {1: "head", 2: "head"}


def test_a_causal_conflict_is_drawn_without_strokes():
    bg = bs.BondGraph.from_text("Se:E1 -> 0:n\nSe:E2 -> 0:n\n0:n -> R:R")
    with pytest.warns(UserWarning, match="causal conflict"):
        drawing = draw(bg, engine="layered")
    assert {b.stroke for b in drawing.bonds} == {None}
    assert "no causality" in drawing.svg()


def test_layout_engines():
    with pytest.raises(bs.ModelError, match="unknown layout engine"):
        layout(MSD, "neato")
    assert set(layout(MSD, "layered")) == set(MSD.elements)


def test_png_renders(tmp_path):
    path = draw(MSD, engine="layered").save(tmp_path / "msd.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    with pytest.raises(bs.ModelError, match=".svg or .png"):
        draw(MSD).save(tmp_path / "msd.pdf")


def test_jupyter_shows_graphs_and_systems():
    assert MSD._repr_svg_().startswith("<svg")
    assert "\\dot{p}_{m}" in MSD.state_equations()._repr_latex_()
