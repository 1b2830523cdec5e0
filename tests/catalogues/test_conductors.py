"""The conductor catalogue (issue 12 section 1): every entry is self-consistent against an
independent computation from its stranding, and span files use it by name."""

import math

import pytest

from sbopt.catalogues import conductor_entry, conductor_names
from sbopt.io.catalogue_tables import conductor_table
from sbopt.io.span_file import SpanFileError, parse_span

DENSITY = {"aluminium": 2703.0, "aluminium-alloy": 2690.0, "aluminium-annealed": 2703.0,
           "steel": 7780.0}  # kg/m^3


def _span(conductor, **span):
    return parse_span({"conductor": conductor,
                       "span": {"length": 350.0, "tension": 27840.0, **span}}, "test")


@pytest.mark.parametrize("code", conductor_names())
def test_every_entry_is_consistent_with_its_stranding(code):
    """The stranding's outer diameter is within 1 % of the stated diameter, and the stated
    mass is 0-5 % above the straight wires' mass (densities of EC aluminium, 6201 alloy and
    galvanised steel; the lay lengthens the wires)."""
    e = conductor_entry(code)
    c = _span({"catalogue": code}).conductor
    assert c.stranded_diameter_m == pytest.approx(e["diameter"], rel=0.01)
    wire_mass = sum(lay["wires"] * math.pi * lay["wire_diameter"] ** 2 / 4
                    * DENSITY[lay["material"]] for lay in e["layers"])
    assert 1.0 <= e["mass_per_length"] / wire_mass <= 1.05
    assert c.min_bending_stiffness_n_m2 < c.bending_stiffness_n_m2 <= c.max_bending_stiffness_n_m2
    assert c.rated_tensile_strength_n > 0
    if any(lay["material"] == "aluminium-annealed" for lay in e["layers"]):  # ACSS
        assert c.thermal_expansion_per_k is None and c.elastic_modulus_pa is None
    else:
        assert c.thermal_expansion_per_k > 0


def test_drake_by_name_is_the_thesis_conductor_and_keys_override():
    """Drake: D 28.14 mm, 1.628 kg/m, EI 1602 N m^2 (thesis Table 2.1), 26/7 stranding with
    EI_min 44.35 N m^2; modulus by mixtures 73.9 GPa (55 x 402.9 + 190 x 65.6) / 468.5."""
    for name in ("Drake", "DRAKE", "drake acsr 795 kcmil 26/7"):
        c = _span({"catalogue": name}).conductor
        assert c.diameter_m == pytest.approx(0.028143, abs=2e-5)
        assert c.mass_per_length_kg_m == pytest.approx(1.628, abs=1e-3)
        assert c.bending_stiffness_n_m2 == 1602.0
        assert c.min_bending_stiffness_n_m2 == pytest.approx(44.35, abs=0.01)
        assert c.elastic_modulus_pa == pytest.approx(73.9e9, rel=2e-3)
    c = _span({"catalogue": "drake", "bending_stiffness": 800.0,
               "rated_tensile_strength": 139200.0}).conductor
    assert c.bending_stiffness_n_m2 == 800.0 and c.rated_tensile_strength_n == 139200.0


def test_a_catalogue_conductor_with_tension_in_percent_rts():
    s = parse_span({"conductor": {"catalogue": "Hawk"},
                    "span": {"length": 300.0, "tension_percent_rts": 20.0}}, "t")
    assert s.tension_n == pytest.approx(0.2 * 19500 * 4.4482216, rel=1e-4)  # RTS to 1 N


def test_unknown_names_list_the_near_matches():
    with pytest.raises(SpanFileError, match="conductor.catalogue.*drake"):
        _span({"catalogue": "Drak"})
    with pytest.raises(SpanFileError, match="sbopt catalogue conductors"):
        _span({"catalogue": "Unobtainium"})


def test_the_listing_has_every_entry_with_its_source():
    t = conductor_table()
    grades = [n for n in conductor_names() if n.endswith(("-high-strength", "-hs285"))]
    assert len(t) == len(conductor_names()) - len(grades) >= 20
    assert t["source"].str.len().min() > 20
    assert set(t["family"]) >= {"ACSR", "AAAC", "ACSS"}


def test_aaac_rated_strength_is_the_stranded_share_of_the_wires_strength():
    """ASTM B399: an AAAC's rated strength is about 90-93 % of the sum of its 6201-T81 wires'
    strength (ASTM B398: 46 ksi = 317 MPa for wires over 0.1 in): an independent check of
    each 6201 entry's strength against its stranding."""
    for code in conductor_names():
        e = conductor_entry(code)
        if not e["name"].endswith("mm") or "6201" not in e["name"]:
            continue
        area = sum(lay["wires"] * math.pi * lay["wire_diameter"] ** 2 / 4 for lay in e["layers"])
        assert 0.85 <= e["rated_tensile_strength"] / (area * 317e6) <= 0.98, code


# --- issue 31 section 4: ACSS, each entry against its source and its stranding ------------

IN, LB_KFT, KLB = 0.0254, 0.45359237 / 304.8, 4448.2216152605
ACSS = {  # CME ACSS data sheet (catalogue-sources): OD in, lb/kft, RBS klb std/high/HS285,
    # aluminium wires x diameter (in), steel wires x diameter (in)
    "partridge": (0.642, 366.9, (8.9, 9.7, 11.4), (26, 0.1013), (7, 0.0788)),
    "linnet": (0.720, 462, (11.2, 12.3, 14.4), (26, 0.1137), (7, 0.0884)),
    "ibis": (0.783, 546, (13.0, 14.2, 16.5), (26, 0.1236), (7, 0.0961)),
    "hawk": (0.858, 655.3, (15.6, 17.1, 19.8), (26, 0.1354), (7, 0.1053)),
    "dove": (0.927, 765.2, (18.2, 19.9, 23.1), (26, 0.1463), (7, 0.1138)),
    "drake": (1.108, 1093, (25.9, 28.0, 32.6), (26, 0.1749), (7, 0.1360)),
    "cardinal": (1.196, 1227, (26.0, 28.0, 32.3), (54, 0.1329), (7, 0.1329)),
    "falcon": (1.545, 2042, (42.6, 46.6, 53.7), (54, 0.1716), (19, 0.1030)),
    "lapwing": (1.504, 1790, (27.9, 29.6, 33.5), (45, 0.1880), (7, 0.1253)),
}


@pytest.mark.parametrize("name", sorted(ACSS))
def test_acss_entries_are_their_datasheet_and_their_stranding(name):
    """The datasheet's values (converted here, independently of the catalogue file), the three
    steel grades, and the stranding: ASTM B232 layers give the outside diameter to the
    datasheet's last digit (0.001 in) and a mass 1.5-2.5 % above the straight wires' (the lay), as catalogue-sources found."""
    od, w, rbs, (na, da), (ns, ds) = ACSS[name]
    code = f"{name}-acss"
    e = conductor_entry(code)
    assert e["diameter"] == pytest.approx(od * IN, abs=1e-6)
    assert e["mass_per_length"] == pytest.approx(w * LB_KFT, abs=1e-4)
    for suffix, value in zip(("", "-high-strength", "-hs285"), rbs):
        assert conductor_entry(code + suffix)["rated_tensile_strength"] == pytest.approx(
            value * KLB, abs=1.0)
    alu = [lay for lay in e["layers"] if lay["material"] == "aluminium-annealed"]
    steel = [lay for lay in e["layers"] if lay["material"] == "steel"]
    assert sum(lay["wires"] for lay in alu) == na and sum(lay["wires"] for lay in steel) == ns
    assert all(lay["wire_diameter"] == pytest.approx(da * IN, abs=1e-6) for lay in alu)
    c = _span({"catalogue": code}, tension=10000.0).conductor
    n_layers = len(e["layers"])
    stranded = ds * IN * (2 * len(steel) - 1) + 2 * da * IN * len(alu)  # touching layers
    half_digit = 0.0005 * IN + 1e-9  # the datasheet gives OD to 0.001 in
    assert abs(stranded - od * IN) <= half_digit  # the datasheet's own wires
    assert abs(c.stranded_diameter_m - od * IN) <= half_digit + 2e-6, n_layers  # the catalogue
    bare = (na * math.pi * (da * IN) ** 2 / 4 * 2703.0 + ns * math.pi * (ds * IN) ** 2 / 4
            * 7780.0)
    assert 1.015 <= w * LB_KFT / bare <= 1.025


def test_a_tension_by_temperature_on_acss_asks_for_modulus_and_expansion():
    span = {"temperature": -5.0, "reference": {"temperature": 15.0, "tension_percent_rts": 20.0}}
    with pytest.raises(SpanFileError, match=r"conductor\.elastic_modulus.*ACSS.*"
                                            r"thermal_expansion"):
        parse_span({"conductor": {"catalogue": "drake-acss"},
                    "span": {"length": 350.0, **span}}, "t")
    with pytest.raises(SpanFileError, match=r"missing: thermal_expansion"):
        parse_span({"conductor": {"catalogue": "drake-acss", "elastic_modulus": 65e9},
                    "span": {"length": 350.0, **span}}, "t")
    s = parse_span({"conductor": {"catalogue": "drake-acss", "elastic_modulus": 65e9,
                                  "thermal_expansion": 19.4e-6},
                    "span": {"length": 350.0, **span}}, "t")
    assert s.tension_n > 0.2 * 25.9 * KLB  # colder than the reference: tighter
    # a tension given directly needs neither
    s = parse_span({"conductor": {"catalogue": "Drake-ACSS-HS285"},
                    "span": {"length": 350.0, "tension_percent_rts": 20.0}}, "t")
    assert s.tension_n == pytest.approx(0.2 * 32.6 * KLB, abs=1.0)
