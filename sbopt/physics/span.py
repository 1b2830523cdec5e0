"""A suspension span: a tensioned conductor carrying Stockbridge dampers between two supports.

The span is assembled by the exact dynamic stiffness method: nodes at the two suspension points,
at every damper clamp and at every point-force position; exact tensioned-beam segments between
them (:mod:`sbopt.physics.beam`); each damper's condensed clamp stiffness added at its node
(:mod:`sbopt.physics.dampers`). Each node carries ``(w, theta)``; the supports decouple ``w``
(a unit diagonal, so it adds no eigenvalue below zero) and either leave ``theta`` free (pinned),
restrain it by a rotational spring k (N m/rad, added to its diagonal) or decouple it too
(clamped, k = inf).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from sbopt.physics.batch import assemble
from sbopt.physics.beam import clamped_clamped_count, wavenumbers
from sbopt.physics.conductor import Conductor
from sbopt.physics.dampers import Damper, turned_round
from sbopt.physics.damping import ConstantDamping, DampingLaw

__all__ = ["Span", "Layout", "support_label", "support_stiffness", "SUPPORTS", "layout", "global_stiffness", "damper_blocks", "eigenvalue_count"]


@dataclass(frozen=True)
class Span:
    """A span with its dampers.

    conductor: :class:`Conductor`. length_m: distance between the suspension points, m.
    tension_n: horizontal conductor tension, N. dampers: tuple of damper models.
    conductor_damping: damping law of the conductor (used by forced response only).
    support_rotational_stiffness_n_m_per_rad: rotational restraint of the conductor at both
    supports, N m/rad: 0 pinned (reproduces the thesis's tables), ``math.inf`` clamped (the
    thesis's test span was locked in clamps), anything between an elastic support.
    terrain_category: CIGRE TB 273 terrain category 1-4 of the span's site (None: not given).
    """

    conductor: Conductor
    length_m: float
    tension_n: float
    dampers: tuple[Damper, ...] = ()
    conductor_damping: DampingLaw = field(default_factory=ConstantDamping)
    support_rotational_stiffness_n_m_per_rad: float = 0.0
    terrain_category: int | None = None

    @property
    def supports(self) -> str:
        """"pinned", "clamped" or "elastic"."""
        return support_kind(self.support_rotational_stiffness_n_m_per_rad)

    def inboard_sign(self, damper: Damper) -> int:
        """+1 when the damper's inboard arm (towards mid-span) points towards +x."""
        return 1 if damper.position_m <= 0.5 * self.length_m else -1

    def with_dampers(self, dampers) -> "Span":
        return dataclasses.replace(self, dampers=tuple(dampers))


SUPPORTS = ("pinned", "clamped", "elastic")


def support_kind(stiffness_n_m_per_rad: float) -> str:
    """"pinned" (0), "clamped" (inf) or "elastic" for a rotational support stiffness."""
    k = float(stiffness_n_m_per_rad)
    return "pinned" if k == 0.0 else ("clamped" if math.isinf(k) else "elastic")


def support_stiffness(value) -> float:
    """Rotational support stiffness (N m/rad) of "pinned" (0), "clamped" (inf) or a number."""
    if isinstance(value, str):
        if value not in ("pinned", "clamped"):
            raise ValueError(f"supports must be 'pinned', 'clamped' or a rotational stiffness in "
                             f"N m/rad, got {value!r}")
        return 0.0 if value == "pinned" else math.inf
    k = float(value)
    if not k >= 0.0:
        raise ValueError(f"a rotational support stiffness must be >= 0 N m/rad, got {value!r}")
    return k


def support_label(stiffness_n_m_per_rad: float) -> str:
    """Words for outputs: "pinned", "clamped" or "elastic, k = ... N m/rad"."""
    kind = support_kind(stiffness_n_m_per_rad)
    return kind if kind != "elastic" else f"elastic, k = {stiffness_n_m_per_rad:g} N m/rad"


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
