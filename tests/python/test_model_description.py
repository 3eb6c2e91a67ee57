"""modelDescription completeness, over both exported FMUs of both example machines, read from
the .fmu files as any tool reads them:

- every variable has a description of its own (not empty, not its name);
- every Real has a unit, except the listed dimensionless factors; every unit it names is
  declared in UnitDefinitions, and every declared unit's BaseUnit exponents are those of its
  name (against the SI table below, written from the unit names, not from the exporter);
- every Real parameter has a min and a max with min <= start <= max; an input's start, where
  it has a range, lies in it;
- DefaultExperiment's stepSize divides the controller's T2 (the RSM's third bearing samples at
  the offset t0 = T2 / 2, which the default step T2 does not divide: see docs/conformance.md);
- documentation/index.html lists every variable once, with the XML's causality, variability,
  unit, start, min, max and description.
"""

import html
import math
import re
import zipfile
import xml.etree.ElementTree as ET

import pytest

from conftest import exported

# SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) of every unit name the FMUs may use.
SI = {
    "m": {"m": 1}, "s": {"s": 1}, "A": {"A": 1}, "rad": {"rad": 1}, "Hz": {"s": -1},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "rad/s": {"s": -1, "rad": 1},
    "m/s2": {"m": 1, "s": -2},
    "m/s": {"m": 1, "s": -1},
    "A/m": {"A": 1, "m": -1},
    "A.s/m": {"A": 1, "s": 1, "m": -1},
    "A/(m.s)": {"A": 1, "m": -1, "s": -1},
}
DIMENSIONLESS = {"imbalance.scale", "crack.depth"}  # a factor on the machine file's imbalance; a depth over the diameter
DIMENSIONLESS_SUFFIXES = (".fault.supply_factor", ".fault.lost_samples")  # a factor on U_max, a probability per sample


def _read(path):
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml")), z.read("documentation/index.html").decode()


@pytest.fixture(scope="module", params=[(m, k) for m in ("test-stand", "rsm") for k in ("rotor", "amb")],
                ids=lambda p: f"{p[0]}-{p[1]}")
def fmu(request):
    machine, kind = request.param
    fm = exported(machine)
    root, page = _read(getattr(fm, kind))
    return {"root": root, "page": page, "controller": _read(fm.amb)[0], "label": f"{machine}-{kind}"}


def _variables(root):
    return list(root.iter("ScalarVariable"))


def test_every_variable_has_its_own_description(fmu):
    bad = [v.get("name") for v in _variables(fmu["root"]) if not (v.get("description") or "").strip()
           or v.get("description") == v.get("name")]
    assert not bad, f"{fmu['label']}: no description: {bad}"


def test_every_real_has_a_declared_unit_with_the_right_base_units(fmu):
    declared = {}
    for u in fmu["root"].iter("Unit"):
        base = u.find("BaseUnit")
        declared[u.get("name")] = {k: int(x) for k, x in (base.attrib if base is not None else {}).items() if int(x) != 0}
    for name, exponents in declared.items():
        assert name in SI, f"{fmu['label']}: unit {name} is not in the SI table"
        assert exponents == SI[name], f"{fmu['label']}: unit {name}: {exponents} != {SI[name]}"
    for v in _variables(fmu["root"]):
        real = v.find("Real")
        if real is None:
            continue
        unit = real.get("unit")
        if v.get("name") in DIMENSIONLESS or v.get("name").endswith(DIMENSIONLESS_SUFFIXES):
            assert unit is None, v.get("name")
            continue
        assert unit is not None, f"{fmu['label']}: {v.get('name')} has no unit"
        assert unit in declared, f"{fmu['label']}: {v.get('name')}: unit {unit} not in UnitDefinitions"


def test_real_parameters_have_a_range_holding_their_start(fmu):
    for v in _variables(fmu["root"]):
        real = v.find("Real")
        if real is None or v.get("causality") not in ("parameter", "input"):
            continue
        name, lo, hi = v.get("name"), real.get("min"), real.get("max")
        if v.get("causality") == "parameter":
            assert lo is not None and hi is not None, f"{fmu['label']}: parameter {name} has no min/max"
        if lo is not None and hi is not None:
            lo, hi = float(lo), float(hi)
            assert lo <= hi and math.isfinite(lo) and math.isfinite(hi), (fmu["label"], name, lo, hi)
            start = real.get("start")
            assert start is not None, f"{fmu['label']}: {name} has no start"
            assert lo <= float(start) <= hi, f"{fmu['label']}: {name}: start {start} outside [{lo}, {hi}]"


def _whole_multiple(x, step):
    n = round(x / step)
    return abs(n * step - x) <= 1e-12 * max(abs(x), step)


def test_default_step_divides_T2(fmu):
    step = float(fmu["root"].find("DefaultExperiment").get("stepSize"))
    t2 = [float(v.find("Real").get("start")) for v in _variables(fmu["controller"]) if v.get("name") == "T2"]
    assert len(t2) == 1 and step > 0
    assert _whole_multiple(t2[0], step), f"{fmu['label']}: stepSize {step} does not divide T2 = {t2[0]}"
    assert round(t2[0] / step) >= 1


def _page_rows(page):
    rows = re.findall(r"<tr>((?:<td>.*?</td>)+)</tr>", page)
    return [[html.unescape(c) for c in re.findall(r"<td>(.*?)</td>", r)] for r in rows]


def _same_number(cell, attr):
    if attr is None:
        return cell == ""
    return cell != "" and float(cell) == float(attr)


def test_documentation_page_lists_every_variable(fmu):
    rows = {r[0]: r for r in _page_rows(fmu["page"])}
    variables = _variables(fmu["root"])
    assert len(rows) == len(variables), (fmu["label"], len(rows), len(variables))
    for v in variables:
        name = v.get("name")
        assert name in rows, f"{fmu['label']}: {name} is not on the documentation page"
        _, causality, variability, unit, start, lo, hi, description = rows[name]
        typ = v[0]
        assert (causality, variability) == (v.get("causality", "local"), v.get("variability", "continuous")), name
        assert unit == (typ.get("unit") or ""), name
        assert description == v.get("description"), name
        if typ.tag in ("Real", "Integer"):
            for cell, attr in ((start, typ.get("start")), (lo, typ.get("min")), (hi, typ.get("max"))):
                assert _same_number(cell, attr), (fmu["label"], name, cell, attr)
