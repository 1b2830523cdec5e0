"""Turbulence intensity from the terrain: CIGRE TB 273's typical intensities (the default
model), EN 1991-1-4 Eq (4.7) and Table 4.1, and sbopt's map of the TB 273 terrain categories
onto them."""

import math

import pytest

from sbopt.physics.span_model.tension import TERRAIN_CATEGORIES
from sbopt.physics.wind.turbulence import (EUROCODE_TERRAIN, TB273_TO_EUROCODE, TB273_TURBULENCE,
                                           turbulence_from_terrain, turbulence_intensity)
from sbopt.physics.wind.wind_power import turbulence_reduction


def test_tb273_typical_intensities_by_category():
    # TB 273's listed typical intensities (10 m, strong winds, as a secondary source quotes
    # them): 0.11 open sea or water, 0.18 open country, 0.25 suburb or open forest, 0.35 town
    # centre; sbopt assigns them to categories 1-4 in that order
    assert TB273_TURBULENCE == {1: 0.11, 2: 0.18, 3: 0.25, 4: 0.35}
    for cat, iu in ((1, 0.11), (2, 0.18), (3, 0.25), (4, 0.35)):
        est = turbulence_from_terrain(cat)
        assert est.intensity == iu and est.model == "tb273"
        assert f"category {cat}" in est.describe()
    est = turbulence_from_terrain(None)  # not given: category 1, the most severe, said so
    assert est.intensity == 0.11 and "assumed" in est.describe()
    with pytest.raises(ValueError, match="no height"):
        turbulence_from_terrain(2, 15.0)


def test_turbulence_reduction_at_two_intensities():
    # 1/sqrt(1 + (Iu/0.09)^2) by hand at Iu = 0.11 and 0.35 (where (Iu/0.09)^2 != Iu/0.09)
    assert turbulence_reduction(0.11) == pytest.approx(1 / math.sqrt(1 + (0.11 / 0.09) ** 2))
    assert turbulence_reduction(0.11) == pytest.approx(0.63324, abs=1e-5)
    assert turbulence_reduction(0.35) == pytest.approx(0.24904, abs=1e-5)
    assert turbulence_reduction(0.0) == 1.0


def test_table_4_1_values():
    # EN 1991-1-4:2005 Table 4.1: z0 and zmin (m) of categories 0, I, II, III, IV
    assert EUROCODE_TERRAIN == {"0": (0.003, 1.0), "I": (0.01, 1.0), "II": (0.05, 2.0),
                                "III": (0.3, 5.0), "IV": (1.0, 10.0)}


def test_eq_4_7_by_hand():
    # category II at 10 m: 1 / ln(10 / 0.05) = 1 / 5.2983 = 0.18874
    assert turbulence_intensity(0.05, 10.0, 2.0) == pytest.approx(0.18874, abs=1e-5)
    # below z_min the intensity is that at z_min: category IV, 5 m -> 1 / ln(10) = 0.43429
    assert turbulence_intensity(1.0, 5.0, 10.0) == pytest.approx(0.43429, abs=1e-5)
    with pytest.raises(ValueError, match="exceed"):
        turbulence_intensity(0.3, 0.2)


def test_exposure_factor_of_figure_4_2():
    # Independent check on the same standard: the exposure factor
    # c_e(z) = (1 + 7 Iv) c_r^2 (Eq 4.8 with k_I = c_0 = 1), c_r = 0.19 (z0/0.05)^0.07 ln(z/z0),
    # read off EN 1991-1-4 Figure 4.2 at z = 10 m: about 2.35 for category II.
    z0, zmin = EUROCODE_TERRAIN["II"]
    iv = turbulence_intensity(z0, 10.0, zmin)
    cr = 0.19 * (z0 / 0.05) ** 0.07 * math.log(10.0 / z0)
    assert (1 + 7 * iv) * cr**2 == pytest.approx(2.35, abs=0.02)


def test_tb273_categories_map_monotonically():
    assert set(TB273_TO_EUROCODE) == set(TERRAIN_CATEGORIES)
    iu = [turbulence_from_terrain(c, 15.0, "en-1991-1-4").intensity for c in (1, 2, 3, 4)]
    assert iu == sorted(iu) and len(set(iu)) == 4  # rougher terrain, more turbulence
    assert 0.1 < iu[0] and iu[-1] < 0.3  # the range of flat open land to suburbs
    assert turbulence_from_terrain(3, 30.0, "en-1991-1-4").intensity < \
        turbulence_from_terrain(3, 10.0, "en-1991-1-4").intensity
    est = turbulence_from_terrain(3, 15.0, "en-1991-1-4")
    assert est.eurocode_category == "II" and est.intensity == pytest.approx(1 / math.log(300))
    assert "TB 273 terrain category 3" in est.describe() and "Eq 4.7" in est.describe()


@pytest.mark.parametrize("cat,height,text", [(0, 10.0, "1-4"), (5, 10.0, "1-4"),
                                             (True, 10.0, "1-4"), (2, -1.0, "positive"),
                                             (2, float("nan"), "positive")])
def test_bad_inputs(cat, height, text):
    with pytest.raises(ValueError, match=text):
        turbulence_from_terrain(cat, height, "en-1991-1-4")


def test_what_the_estimates_say_and_the_boundaries_of_their_inputs():
    """The words every output prints with Iu; a roughness length or height at the edge of
    what Eq 4.7 accepts (z0 = 0, z = z0) is refused with its field; heights below z_min use
    z_min (EN 1991-1-4 4.4(1))."""
    t = turbulence_from_terrain(None)
    assert (t.intensity, t.tb273_category, t.model, t.assumed_category) == (0.11, 1, "tb273",
                                                                            True)
    assert t.describe() == (
        "Iu = 0.110, CIGRE TB 273's typical turbulence intensity for TB 273 terrain category 1 "
        "(not given: 1, the most severe, assumed) (sbopt's assignment of TB 273's listed "
        "values 0.11 / 0.18 / 0.25 / 0.35 to categories 1-4)")
    assert turbulence_from_terrain(2).describe().startswith(
        "Iu = 0.180, CIGRE TB 273's typical turbulence intensity for TB 273 terrain category 2 "
        "(sbopt's")
    e = turbulence_from_terrain(4, 0.5, "en-1991-1-4")  # below z_min = 5 m of category III
    assert (e.model, e.eurocode_category, e.roughness_length_m, e.height_m,
            e.assumed_category) == ("en-1991-1-4", "III", 0.3, 0.5, False)
    assert e.intensity == pytest.approx(1 / math.log(5.0 / 0.3), rel=1e-12)
    assert e.describe() == (
        f"Iu = {1 / math.log(5 / 0.3):.3f} from TB 273 terrain category 4 (sbopt maps it to EN "
        "1991-1-4 category III, z0 = 0.3 m) at 0.5 m above ground, EN 1991-1-4 Eq 4.7 with "
        "k_I = c_0 = 1")
    assert turbulence_from_terrain(None, 15.0, "en-1991-1-4").assumed_category is True
    with pytest.raises(ValueError, match=r"^roughness length must be a positive length in m, "
                                         r"got 0.0$"):
        turbulence_intensity(0.0, 10.0)
    with pytest.raises(ValueError, match=r"^height above ground must exceed the roughness "
                                         r"length 0.5 m, got 0.5 m$"):
        turbulence_intensity(0.5, 0.5)
    with pytest.raises(ValueError, match=r"^height above ground must be finite, in m, got inf$"):
        turbulence_intensity(0.05, float("inf"))
    with pytest.raises(ValueError, match=r"^height above ground must be a positive length in "
                                         r"m, got 0.0$"):
        turbulence_from_terrain(2, 0.0, "en-1991-1-4")
    with pytest.raises(ValueError, match=r"^height above ground must be a positive length in "
                                         r"m, got None$"):
        turbulence_from_terrain(2, None, "en-1991-1-4")
    with pytest.raises(ValueError, match=r"^turbulence model must be one of tb273, "
                                         r"en-1991-1-4, got 'en'$"):
        turbulence_from_terrain(2, 10.0, "en")
    with pytest.raises(ValueError, match=r"^the tb273 turbulence model takes no height \(TB "
                                         r"273's values are typical of each terrain\); a height "
                                         r"applies to the en-1991-1-4 model$"):
        turbulence_from_terrain(2, 10.0)
