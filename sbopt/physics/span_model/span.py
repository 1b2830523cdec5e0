"""A suspension span: a tensioned conductor carrying Stockbridge dampers between two supports.

The span is assembled by the exact dynamic stiffness method: nodes at the two suspension points,
at every damper clamp and at every point-force position; exact tensioned-beam segments between
them (:mod:`sbopt.physics.span_model.beam`); each damper's condensed clamp stiffness added at its
node (:mod:`sbopt.physics.span_model.dampers`). Each node carries ``(w, theta)``; the supports
decouple ``w`` (a unit diagonal, so it adds no eigenvalue below zero) and either leave ``theta``
free (pinned), restrain it by a rotational spring k (N m/rad, added to its diagonal) or decouple it
too (clamped, k = inf).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from sbopt.physics.span_model.batch import assemble
from sbopt.physics.span_model.beam import clamped_clamped_count, wavenumbers
from sbopt.physics.span_model.conductor import Conductor
from sbopt.physics.span_model.dampers import Damper, turned_round
from sbopt.physics.span_model.damping import ConstantDamping, DampingLaw

__all__ = ["Span", "Layout", "support_label", "support_stiffness", "SUPPORTS", "layout",
           "global_stiffness", "damper_blocks", "eigenvalue_count",
           "suspension_clamp_stiffness", "with_supports"]


@dataclass(frozen=True)
class Span:
    """A span with its dampers.

    conductor: :class:`Conductor`. length_m: distance between the suspension points, m.
    tension_n: horizontal conductor tension, N. dampers: tuple of damper models.
    conductor_damping: damping law of the conductor (used by forced response only).
    support_rotational_stiffness_n_m_per_rad: rotational restraint of the conductor at both
    supports, N m/rad: 0 pinned (reproduces the thesis's tables), ``math.inf`` clamped (full
    stick: the span's EI right into the clamp, a bound), anything between an elastic support.
    suspension_clamp: True for a suspension clamp whose strands slip: the restraint is then
    :func:`suspension_clamp_stiffness` of the conductor at this tension (set here, and again
    whenever the tension is replaced).
    terrain_category: CIGRE TB 273 terrain category 1-4 of the span's site (None: not given).
    """

    conductor: Conductor
    length_m: float
    tension_n: float
    dampers: tuple[Damper, ...] = ()
    conductor_damping: DampingLaw = field(default_factory=ConstantDamping)
    support_rotational_stiffness_n_m_per_rad: float = 0.0
    terrain_category: int | None = None
    suspension_clamp: bool = False

    def __post_init__(self):
        if self.suspension_clamp:
            object.__setattr__(self, "support_rotational_stiffness_n_m_per_rad",
                               suspension_clamp_stiffness(self.conductor, self.tension_n))

    @property
    def supports(self) -> str:
        """"pinned", "clamped", "elastic" or "suspension-clamp"."""
        if self.suspension_clamp:
            return "suspension-clamp"
        return support_kind(self.support_rotational_stiffness_n_m_per_rad)

    def inboard_sign(self, damper: Damper) -> int:
        """+1 when the damper's inboard arm (towards mid-span) points towards +x."""
        return 1 if damper.position_m <= 0.5 * self.length_m else -1

    def with_dampers(self, dampers) -> "Span":
        return dataclasses.replace(self, dampers=tuple(dampers))


SUPPORTS = ("pinned", "clamped", "elastic", "suspension-clamp")
"""The support models a span file names (span.supports)."""


def suspension_clamp_stiffness(conductor: Conductor, tension_n: float) -> float:
    """Rotational restraint (N m/rad) of a suspension clamp whose strands slip:
    ``k = sqrt(T EI_min) / (1 - sqrt(EI_min / EI))``.

    Near a support the field of a tensioned beam is ``w = a sin(alpha s) - b cos(alpha s) +
    b exp(-beta s)`` (``beta^2 - alpha^2 = T/EI``); a rotational spring k at the end,
    ``EI w''(0) = k w'(0)``, puts the far field's node ``delta = b / (a alpha) = k / (EI
    (alpha^2 + beta^2) + k beta)`` inside the span. At the mouth of a suspension clamp the
    strands slip and the conductor bends with EI_min (the strain model's premise), so the far
    field sees a clamp of EI_min, whose node sits ``sqrt(EI_min / T)`` in (0.04 m for Drake at
    27.84 kN, against ``sqrt(EI / T)`` = 0.24 m for a full-stick clamp with the span's EI).
    Equal node shifts in the low-frequency limit (``alpha -> 0``, ``beta^2 -> T/EI``) give k.
    A finite-element model with a slipped zone of EI_min (5-20 cm) at a clamped end is
    reproduced to better than 0.1 % in frequency (``tests/physics/span_model/test_supports.py``).
    Needs the conductor's EI_min (its stranding).
    """
    ei_min = conductor.min_bending_stiffness_n_m2
    if ei_min is None:
        raise ValueError('supports = "suspension-clamp" needs the conductor\'s EI_min: give its '
                         "stranding (conductor.layers) or min_bending_stiffness")
    ei = conductor.bending_stiffness_n_m2
    ratio = math.sqrt(min(ei_min / ei, 0.999999))
    return math.sqrt(float(tension_n) * ei_min) / (1.0 - ratio)


def support_kind(stiffness_n_m_per_rad: float) -> str:
    """"pinned" (0), "clamped" (inf) or "elastic" for a rotational support stiffness."""
    k = float(stiffness_n_m_per_rad)
    return "pinned" if k == 0.0 else ("clamped" if math.isinf(k) else "elastic")


def support_stiffness(value, span: "Span | None" = None) -> float:
    """Rotational support stiffness (N m/rad) of "pinned" (0), "clamped" (inf),
    "suspension-clamp" (of span's conductor and tension) or a number."""
    if isinstance(value, str):
        if value == "suspension-clamp":
            if span is None:
                raise ValueError('"suspension-clamp" needs the span (its conductor and tension)')
            return suspension_clamp_stiffness(span.conductor, span.tension_n)
        if value not in ("pinned", "clamped"):
            raise ValueError(f"supports must be 'pinned', 'clamped', 'suspension-clamp' or a "
                             f"rotational stiffness in N m/rad, got {value!r}")
        return 0.0 if value == "pinned" else math.inf
    k = float(value)
    if not k >= 0.0:
        raise ValueError(f"a rotational support stiffness must be >= 0 N m/rad, got {value!r}")
    return k


def support_label(stiffness_n_m_per_rad) -> str:
    """Words for outputs: "pinned", "clamped (full stick ...)", "elastic, k = ... N m/rad" or
    "suspension clamp (...)"; takes a Span or a rotational stiffness (N m/rad)."""
    if isinstance(stiffness_n_m_per_rad, Span):
        span = stiffness_n_m_per_rad
        k = span.support_rotational_stiffness_n_m_per_rad
        if span.suspension_clamp:
            return (f"suspension clamp, strands slipping (k = sqrt(T EI_min) / (1 - "
                    f"sqrt(EI_min/EI)) = {k:.4g} N m/rad)")
        stiffness_n_m_per_rad = k
    kind = support_kind(stiffness_n_m_per_rad)
    if kind == "clamped":
        return "clamped (full stick: the span's EI into the clamp, a bound)"
    return kind if kind != "elastic" else f"elastic, k = {stiffness_n_m_per_rad:g} N m/rad"


def with_supports(span: "Span", value) -> "Span":
    """The span with supports "pinned", "clamped", "suspension-clamp" or a rotational
    stiffness (N m/rad)."""
    if value == "suspension-clamp":
        return dataclasses.replace(span, suspension_clamp=True)
    return dataclasses.replace(span, suspension_clamp=False,
                               support_rotational_stiffness_n_m_per_rad=support_stiffness(value))


@dataclass(frozen=True)
class Layout:
    """Node positions (m, ascending, first 0 and last L) and where the dampers sit."""

    positions_m: np.ndarray
    damper_nodes: tuple[int, ...]

    @property
    def n_dofs(self) -> int:
        return 2 * len(self.positions_m)

    @property
    def segment_lengths_m(self) -> np.ndarray:
        return np.diff(self.positions_m)

    def node_of(self, x_m: float) -> int:
        idx = int(np.argmin(np.abs(self.positions_m - x_m)))
        if abs(self.positions_m[idx] - x_m) > 1e-8:
            raise ValueError(f"no node at x = {x_m} m")
        return idx


def layout(span: Span, extra_positions_m=()) -> Layout:
    """Nodes at the supports, the damper clamps and the given extra positions (m)."""
    length = float(span.length_m)
    inner = [float(d.position_m) for d in span.dampers] + [float(x) for x in extra_positions_m]
    if any(not 0.0 < x < length for x in inner):
        raise ValueError(f"node outside the span (0, {length:g}) m")
    pos = [0.0]
    for x in sorted(inner) + [length]:
        if x - pos[-1] > 1e-9:  # points closer than 1 nm share a node
            pos.append(x)
        elif x == length:
            pos[-1] = length
    pos = np.asarray(pos)
    nodes = tuple(int(np.argmin(np.abs(pos - d.position_m))) for d in span.dampers)
    return Layout(pos, nodes)


def damper_blocks(span: Span, omega, undamped=False):
    """``omega.shape + (n_dampers, 2, 2)`` condensed clamp stiffnesses of the span's dampers."""
    omega = np.asarray(omega, dtype=float)
    blocks, done = [], []  # done: (the damper at position 0, its inboard sign, its block)
    for d in span.dampers:
        sign, model = span.inboard_sign(d), dataclasses.replace(d, position_m=0.0)
        same = [(s, k) for m, s, k in done if m == model]
        if same and same[0][0] == sign:
            k = same[0][1]
        elif same:  # the same damper turned round: its mirror image
            k = turned_round(same[0][1])
        else:
            k = d.clamp_stiffness(omega, sign, undamped=undamped)
        done.append((model, sign, k))
        blocks.append(k)
    if not blocks:
        return np.zeros(omega.shape + (0, 2, 2), dtype=complex)
    return np.stack(blocks, axis=-3)


def global_stiffness(span: Span, lay: Layout, omega, loss_factor=0.0, undamped=False):
    """Global dynamic stiffness ``omega.shape + (n, n)`` complex; omega in rad/s.

    loss_factor: conductor loss factor eta = 2 zeta, scalar or shaped like omega.
    undamped: drop all damping (conductor and dampers), for free vibration.
    """
    omega = np.asarray(omega, dtype=float)
    if undamped:
        loss_factor = 0.0
    flat = omega.reshape(1, -1)
    eta = np.broadcast_to(np.asarray(loss_factor, dtype=float), omega.shape).reshape(1, -1)
    k, _, _ = assemble(span.conductor, span.tension_n, lay.positions_m[None, :],
                       np.asarray(lay.damper_nodes, dtype=np.int64)[None, :],
                       damper_blocks(span, flat, undamped), flat, eta,
                       span.support_rotational_stiffness_n_m_per_rad)
    return k[0].reshape(omega.shape + k.shape[-2:])


def eigenvalue_count(span: Span, lay: Layout, omega):
    """Wittrick-Williams count: natural frequencies of the undamped span below omega (rad/s).

    ``J = sum(J0 of segments clamped at their nodes) + sum(internal counts of the dampers with
    their clamps held) + s{K(omega)}``, ``s`` the number of negative eigenvalues of the global
    dynamic stiffness. Exact for any band and any spacing of roots.
    """
    omega = np.asarray(omega, dtype=float)
    c = span.conductor
    alpha, beta = wavenumbers(omega, span.tension_n, c.bending_stiffness_n_m2,
                              c.mass_per_length_kg_m)
    j = np.zeros(omega.shape, dtype=np.int64)
    for length in lay.segment_lengths_m:
        j += clamped_clamped_count(length, alpha, beta)
    for damper in span.dampers:
        j += damper.internal_count(omega, span.inboard_sign(damper))
    k = global_stiffness(span, lay, omega, undamped=True).real
    j += np.count_nonzero(np.linalg.eigvalsh(k) < 0.0, axis=-1)
    return j
