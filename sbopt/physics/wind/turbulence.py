"""Turbulence intensity of the wind at a conductor, from the terrain.

Turbulence lowers the power the wind feeds into aeolian vibration (the CIGRE curve's reduction
factor ``1/sqrt(1 + (Iu/0.09)^2)``, :func:`sbopt.physics.wind.wind_power.turbulence_reduction`). A
line engineer knows the terrain, rarely the turbulence intensity, so sbopt estimates Iu from it
by one of two models (:data:`TURBULENCE_MODELS`):

- ``tb273`` (the default): the typical turbulence intensities CIGRE TB 273 lists beside its
  terrain categories, as a secondary source quotes them (at 10 m, strong winds): 0.11 open sea
  or water, 0.18 open country, 0.25 suburb or open forest, 0.35 town centre. sbopt assigns
  them to TB 273's categories 1-4 in that order (:data:`TB273_TURBULENCE`; the assignment is
  sbopt's reading of the list, which gives four values for four categories). With them the
  energy balance reproduces TB 273's own undamped limits (H/w 1000 / 1125 / 1225 / 1425 m)
  within a few per cent on bare spans (``scripts/calibrate_field_damping.py`` prints the
  table): TB 273 set its steps from the turbulence of the terrain. The values are taken at
  the conductor's height unchanged (the source gives no height dependence).
- ``en-1991-1-4``: EN 1991-1-4:2005 Eq (4.7), the turbulence intensity of a neutral boundary
  layer over flat terrain, ``Iu(z) = k_I / (c_0 ln(z / z_0))`` for ``z_min <= z``
  (``Iu(z_min)`` below), with ``k_I = c_0 = 1`` and the roughness length ``z_0`` and minimum
  height ``z_min`` of its Table 4.1: category 0 (sea, coastal area exposed to the open sea)
  0.003 m / 1 m, I (lakes, negligible vegetation, no obstacles) 0.01 / 1, II (low vegetation,
  isolated obstacles at least 20 obstacle heights apart) 0.05 / 2, III (regular cover of
  vegetation or buildings, villages, suburbs, forest) 0.3 / 5, IV (at least 15 % built over,
  buildings above 15 m) 1.0 / 10; the TB 273 categories mapped onto those by their
  descriptions (sbopt's judgement: TB 273 gives no roughness length): 1 -> 0, 2 -> I, 3 -> II,
  4 -> III. It needs the conductor's height, and at 15 m it gives 0.117 / 0.137 / 0.175 /
  0.256: steps too small to reproduce TB 273's limits (category 4 comes out about 11 % low).
  Eq (4.7) is written for strong winds; at the 1-7 m/s of aeolian vibration thermal stability
  also matters (stable nights are less turbulent).

Turbulence and the self-damping constant act as one factor on a bare span's balance (the wind
power is multiplied by the reduction, the dissipation by k): the field self-damping default is
calibrated with the ``tb273`` intensity of category 1 (:mod:`sbopt.physics.wind.self_damping`), so
the two belong together. Give ``turbulence_intensity`` as a number where a site measurement
exists.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["EUROCODE_TERRAIN", "TB273_TO_EUROCODE", "TB273_TURBULENCE", "TURBULENCE_MODELS",
           "TurbulenceEstimate", "turbulence_intensity", "turbulence_from_terrain"]

TB273_TURBULENCE = {1: 0.11, 2: 0.18, 3: 0.25, 4: 0.35}
"""CIGRE TB 273 terrain category -> typical turbulence intensity (dimensionless): the four
values TB 273 lists (open sea or water, open country, suburb or open forest, town centre, at
10 m in strong winds, as a secondary source quotes them), assigned to categories 1-4 in that
order by sbopt."""

TURBULENCE_MODELS = ("tb273", "en-1991-1-4")
"""How "terrain" turbulence is estimated (see the module docstring); the first is the default."""

EUROCODE_TERRAIN = {"0": (0.003, 1.0), "I": (0.01, 1.0), "II": (0.05, 2.0), "III": (0.3, 5.0),
                    "IV": (1.0, 10.0)}
"""EN 1991-1-4:2005 Table 4.1: category -> (roughness length z_0 m, minimum height z_min m)."""

TB273_TO_EUROCODE = {1: "0", 2: "I", 3: "II", 4: "III"}
"""CIGRE TB 273 terrain category -> EN 1991-1-4 terrain category (sbopt's mapping, see above)."""


def turbulence_intensity(roughness_length_m: float, height_m: float,
                         min_height_m: float = 0.0) -> float:
    """EN 1991-1-4 Eq (4.7) with k_I = c_0 = 1: ``1 / ln(max(z, z_min) / z_0)`` (dimensionless);
    z_0 the roughness length (m), z the height above ground (m), z_min the minimum height (m)."""
    z0, z = float(roughness_length_m), max(float(height_m), float(min_height_m))
    if not np.isfinite(height_m):
        raise ValueError(f"height above ground must be finite, in m, got {height_m!r}")
    if not (np.isfinite(z0) and z0 > 0):
        raise ValueError(f"roughness length must be a positive length in m, got {z0!r}")
    if not (np.isfinite(z) and z > z0):
        raise ValueError(f"height above ground must exceed the roughness length {z0:g} m, "
                         f"got {height_m!r} m")
    return float(1.0 / np.log(z / z0))


@dataclass(frozen=True)
class TurbulenceEstimate:
    """Iu (dimensionless) estimated from a TB 273 terrain category: by the model "tb273"
    (TB 273's typical value) or "en-1991-1-4" (at height_m, with the EN 1991-1-4 category and
    roughness length in m it used). assumed_category: the category was not given and 1 (the
    most severe) was assumed."""

    intensity: float
    tb273_category: int
    model: str = "tb273"
    eurocode_category: str | None = None
    roughness_length_m: float | None = None
    height_m: float | None = None
    assumed_category: bool = False

    def describe(self) -> str:
        cat = (f"TB 273 terrain category {self.tb273_category}"
               + (" (not given: 1, the most severe, assumed)" if self.assumed_category else ""))
        if self.model == "tb273":
            return (f"Iu = {self.intensity:.3f}, CIGRE TB 273's typical turbulence intensity "
                    f"for {cat} (sbopt's assignment of TB 273's listed values 0.11 / 0.18 / "
                    "0.25 / 0.35 to categories 1-4)")
        return (f"Iu = {self.intensity:.3f} from {cat} (sbopt maps it to EN 1991-1-4 category "
                f"{self.eurocode_category}, z0 = {self.roughness_length_m:g} m) at "
                f"{self.height_m:g} m above ground, EN 1991-1-4 Eq 4.7 with k_I = c_0 = 1")


def turbulence_from_terrain(tb273_category: int | None, height_m: float | None = None,
                            model: str = "tb273") -> TurbulenceEstimate:
    """Iu for a CIGRE TB 273 terrain category (1-4; None: 1, the most severe, assumed) by a
    model of :data:`TURBULENCE_MODELS`; "en-1991-1-4" needs the conductor's height above
    ground (m: the mean height of the span, the attachment height less about 2/3 of the sag),
    "tb273" takes none."""
    if model not in TURBULENCE_MODELS:
        raise ValueError(f"turbulence model must be one of {', '.join(TURBULENCE_MODELS)}, got "
                         f"{model!r}")
    assumed = tb273_category is None
    cat = 1 if assumed else tb273_category
    if isinstance(cat, bool) or cat not in TB273_TO_EUROCODE:
        raise ValueError(f"terrain category must be 1-4 (CIGRE TB 273), got {tb273_category!r}")
    if model == "tb273":
        if height_m is not None:
            raise ValueError("the tb273 turbulence model takes no height (TB 273's values are "
                             "typical of each terrain); a height applies to the en-1991-1-4 "
                             "model")
        return TurbulenceEstimate(TB273_TURBULENCE[cat], int(cat), "tb273",
                                  assumed_category=assumed)
    if height_m is None or not (np.isfinite(height_m) and height_m > 0):
        raise ValueError(f"height above ground must be a positive length in m, got {height_m!r}")
    ec = TB273_TO_EUROCODE[cat]
    z0, zmin = EUROCODE_TERRAIN[ec]
    iu = turbulence_intensity(z0, height_m, zmin)
    return TurbulenceEstimate(iu, int(cat), "en-1991-1-4", ec, z0, float(height_m), assumed)
