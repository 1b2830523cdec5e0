"""Wind power input curves of the energy balance method, each a named, cited data entry.

Every curve gives the reduced power ``P / (L f^3 D^4)`` in W m^-1 Hz^-3 m^-4 as a function of the
antinode amplitude ratio ``A / D`` (zero-to-peak), so the power a loop of length L receives is
``P = L f^3 D^4 * reduced(A / D)``. Sources are quoted as secondary transcriptions give them
(secondary transcriptions are labelled; verify against the originals before relying on them).

Tabulated curves are interpolated piecewise-linearly in ``log(reduced)`` against ``log(A/D)``
(locally a power law, which is how these curves behave); below the first point the first
segment's power law is extended (flagged: ``below data``).

Every curve states its valid range of A/D (:attr:`WindPowerCurve.valid_range`): a tabulated
curve's data; a fit up to where it stops being data (the CIGRE cubic at its peak r = 0.68,
the IEC 61897 polynomial at its peak Y_pp/D = 0.53); at most about 1 D (zero-to-peak, the
lock-in limit). The
energy balance never extrapolates above it: where the wind still beats the losses at the end of
the range the amplitude is reported at that limit and flagged (``at curve limit``). Beyond the
last point the tabulated value falls as ``(A_last / A)^2`` only so that the function is defined.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["WindPowerCurve", "TabulatedCurve", "PolynomialCurve", "IECCurve", "CURVES",
           "curve", "turbulence_reduction", "TURBULENCE_REFERENCE"]

TURBULENCE_REFERENCE = 0.09
"""Iu at which the CIGRE turbulence reduction has fallen to 1/sqrt(2) (dimensionless)."""


def turbulence_reduction(turbulence_intensity):
    """The CIGRE curve's turbulence reduction factor ``1/sqrt(1 + (Iu/0.09)^2)``
    (dimensionless, 1 in smooth flow); Iu the longitudinal turbulence intensity
    (dimensionless). The one place this formula lives: the curve, the one-way and the coupled
    EBM and every output that states the factor call it."""
    iu = np.asarray(turbulence_intensity, dtype=float)
    return 1.0 / np.sqrt(1.0 + (iu / TURBULENCE_REFERENCE) ** 2)


@dataclass(frozen=True)
class WindPowerCurve:
    """Base: name, citation; ``reduced(a_over_d)`` in W m^-1 Hz^-3 m^-4."""

    name: str
    citation: str

    @property
    def valid_range(self) -> tuple[float, float]:
        """(lowest, highest) A/D (zero-to-peak) the curve's source covers."""
        raise NotImplementedError

    def power_w(self, amplitude_m, frequency_hz, diameter_m, length_m=1.0):
        """Wind power input (W) into length_m of conductor vibrating at amplitude_m (0-peak)."""
        a = np.asarray(amplitude_m, dtype=float)
        f = np.asarray(frequency_hz, dtype=float)
        return length_m * f**3 * diameter_m**4 * self.reduced(a / diameter_m)


@dataclass(frozen=True)
class TabulatedCurve(WindPowerCurve):
    """Points ``(A/D, reduced power)``, interpolated log-log (see the module docstring)."""

    points: tuple[tuple[float, float], ...] = ()

    @property
    def valid_range(self) -> tuple[float, float]:
        return float(self.points[0][0]), min(float(self.points[-1][0]), 1.0)

    def reduced(self, a_over_d):
        x = np.log(np.maximum(np.asarray(a_over_d, dtype=float), 1e-12))
        px = np.log([p[0] for p in self.points])
        py = np.log([p[1] for p in self.points])
        y = np.interp(x, px, py)
        slope0 = (py[1] - py[0]) / (px[1] - px[0])
        y = np.where(x < px[0], py[0] + slope0 * (x - px[0]), y)
        y = np.where(x > px[-1], py[-1] - 2.0 * (x - px[-1]), y)
        return np.exp(y)


@dataclass(frozen=True)
class PolynomialCurve(WindPowerCurve):
    """``sum c_i r^i`` (r = A/D) times a turbulence reduction factor; clipped at 0 beyond the
    polynomial's fall; valid_to: largest A/D of the source fit."""

    coefficients: tuple[float, ...] = ()
    turbulence_intensity: float = 0.0
    valid_to: float = 1.0
    valid_from: float = 0.0

    @property
    def valid_range(self) -> tuple[float, float]:
        return self.valid_from, self.valid_to

    def reduced(self, a_over_d):
        r = np.asarray(a_over_d, dtype=float)
        y = np.polyval(self.coefficients[::-1], r)
        return np.maximum(y, 0.0) * turbulence_reduction(self.turbulence_intensity)


@dataclass(frozen=True)
class IECCurve(WindPowerCurve):
    """IEC 61897:1998 Annex C: ``P = L D^4 f^3 10^z``, ``z = sum a_n X^n``,
    ``X = log10(Y_pp / D)`` with Y_pp = 2 A (peak-to-peak)."""

    coefficients: tuple[float, ...] = ()
    valid_from: float = 0.005
    valid_to: float = 0.5

    @property
    def valid_range(self) -> tuple[float, float]:
        return self.valid_from, self.valid_to

    def reduced(self, a_over_d):
        x = np.log10(np.maximum(2.0 * np.asarray(a_over_d, dtype=float), 1e-12))
        return 10.0 ** np.polyval(self.coefficients[::-1], x)


_EPRI = ("EPRI Transmission Line Reference Book, Wind-Induced Conductor Motion (2009), "
         "Tables A2.1-1/2 (secondary transcription); A taken as zero-to-peak")

CURVES: dict[str, WindPowerCurve] = {
    "cigre": PolynomialCurve(
        "cigre", "CIGRE curve as given by Foti & Martinelli (2018), r = y0/D zero-to-peak, "
        "turbulence reduction 1/sqrt(1 + (Iu/0.09)^2) (secondary; sign convention to verify); "
        "valid to its peak at r = 0.68: beyond it the cubic falls (2.28 at r = 1), an artefact "
        "of the fit, not a measurement",
        (0.2256, 0.1627, 101.62, -99.73), 0.0, 0.68),
    "cigre-zero-intercept": PolynomialCurve(
        "cigre-zero-intercept", "the cigre polynomial above without its constant term "
        "(0.2256), so that no power is fed at zero amplitude: an sbopt variant, not a "
        "published curve; use it to see how much the constant term drives small amplitudes; "
        "valid to r = 0.68 as the cigre curve",
        (0.0, 0.1627, 101.62, -99.73), 0.0, 0.68),
    "iec-61897": IECCurve(
        "iec-61897", "IEC 61897:1998 Annex C (secondary transcription); valid range taken as "
        "Y_pp/D 0.01-0.53: the polynomial peaks at Y_pp/D = 0.53 and collapses beyond it "
        "(0.32 at 1.0), and its lower end is not in our source (assumed)",
        (-0.491949, -11.8029, -43.5532, -78.5876, -86.1199, -58.1808, -23.6082, -5.26705,
         -0.495885), 0.005, 0.265),
    "diana-falco-1971": TabulatedCurve("diana-falco-1971", "Diana & Falco 1971; " + _EPRI, (
        (.03, .23), (.06, .70), (.10, 1.8), (.20, 5.0), (.30, 9.0), (.40, 14), (.50, 18),
        (.60, 20), (.70, 21), (.80, 20))),
    "rawlins-1983": TabulatedCurve("rawlins-1983", "Rawlins 1983; " + _EPRI, (
        (.03, .18), (.06, .60), (.10, 1.6), (.20, 4.0), (.30, 6.5), (.40, 9.0), (.50, 10.1),
        (.60, 10.7), (.70, 10.8))),
    "brika-laneville-1995": TabulatedCurve("brika-laneville-1995",
                                           "Brika & Laneville 1995; " + _EPRI, (
        (.01, .03), (.03, .17), (.06, .49), (.10, 1.1), (.20, 3.2), (.30, 5.5), (.40, 6.0))),
    "carroll-1936": TabulatedCurve("carroll-1936", "Carroll 1936; " + _EPRI, (
        (.03, .11), (.06, .40), (.10, .85))),
    "pon-1989": TabulatedCurve("pon-1989", "Pon 1989; " + _EPRI, (
        (.01, .04), (.03, .20), (.06, .60), (.10, 1.5), (.20, 3.0), (.30, 4.5))),
}


def curve(name: str, turbulence_intensity: float | None = None) -> WindPowerCurve:
    """A curve by name; turbulence_intensity (Iu) applies to the CIGRE curve only."""
    try:
        c = CURVES[name]
    except KeyError:
        raise ValueError(f"unknown wind power curve {name!r}; known: "
                         f"{', '.join(CURVES)}") from None
    if turbulence_intensity is not None:
        if not isinstance(c, PolynomialCurve):
            raise ValueError("a turbulence intensity applies to the CIGRE curve only")
        from dataclasses import replace

        c = replace(c, turbulence_intensity=float(turbulence_intensity))
    return c
