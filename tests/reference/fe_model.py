"""Independent finite-element reference model of a span with dampers (tests only).

Written from the textbook, not from sbopt's exact solution: cubic Hermite beam elements with
bending stiffness, the consistent geometric stiffness of the tension and the consistent mass;
messenger arms as untensioned Hermite elements rigidly linked to the clamp
(``u(0) = W``, ``u'(0) = s theta``); counterweights as tip mass and rotary inertia; the clamp
mass and the ``h^2 Md + Jc`` rotary inertia on the clamp rotation; a lumped damper as a spring,
dashpot and suspended mass; supports pinned, clamped or with a rotational spring to ground. Damping as in sbopt: conductor ``T, EI`` times ``(1 + i eta)``,
messenger ``EmIm (1 + i eta_m)``, lumped viscous ``c``.
It only reads the data classes of sbopt (inputs), never its solvers.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from sbopt.physics.span_model.dampers import DoubleBeamDamper, LumpedDamper


def _kb(ei, l):
    return ei / l**3 * np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l * l, -6 * l, 2 * l * l],
                                 [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l * l, -6 * l, 4 * l * l]])


def _kg(t, l):
    return t / (30 * l) * np.array([[36, 3 * l, -36, 3 * l], [3 * l, 4 * l * l, -3 * l, -l * l],
                                    [-36, -3 * l, 36, -3 * l], [3 * l, -l * l, -3 * l, 4 * l * l]])


def _me(m, l):
    return m * l / 420 * np.array([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                                   [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])


class FEModel:
    """Assembled FE matrices of a span.

    element_length_m: largest conductor element length, m. arm_elements: elements per arm.
    extra_nodes_m: conductor positions that must be nodes (force and output points).
    """

    def __init__(self, span, element_length_m, arm_elements=8, extra_nodes_m=(),
                 conductor_loss_factor=0.0, slip_zone=None):
        """slip_zone: (length m, bending stiffness N m^2): within that length of each support
        the conductor bends with that stiffness (a suspension clamp whose strands slip),
        elements there at most a tenth of the zone long."""
        self.span = span
        c = span.conductor
        key = [0.0, span.length_m] + [d.position_m for d in span.dampers] + list(extra_nodes_m)
        if slip_zone is not None:
            key += [slip_zone[0], span.length_m - slip_zone[0]]
        key = np.unique(np.asarray(key))
        xs = [key[0]]
        for a, b in zip(key[:-1], key[1:]):
            size = element_length_m
            if slip_zone is not None and (b <= slip_zone[0] + 1e-12
                                          or a >= span.length_m - slip_zone[0] - 1e-12):
                size = min(size, 0.1 * slip_zone[0], 0.004)
            n = max(1, int(np.ceil((b - a) / size)))
            xs.extend(np.linspace(a, b, n + 1)[1:])
        self.x = np.asarray(xs)
        nn = self.x.size
        self.ndof = 2 * nn
        rows_k, rows_ki, rows_m, rows_c = [], [], [], []  # (i, j, value) triplets
        rows_mc = []  # the conductor's own consistent mass (for a uniform inertia shift)

        def add(store, idx, sign, mat):
            for a in range(len(idx)):
                for b in range(len(idx)):
                    store.append((idx[a], idx[b], sign[a] * sign[b] * mat[a, b]))

        eta = conductor_loss_factor
        for e in range(nn - 1):
            l = self.x[e + 1] - self.x[e]
            idx = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3]
            one = [1, 1, 1, 1]
            mid = 0.5 * (self.x[e] + self.x[e + 1])
            ei = c.bending_stiffness_n_m2
            if slip_zone is not None and (mid < slip_zone[0]
                                          or mid > span.length_m - slip_zone[0]):
                ei = slip_zone[1]
            ke = _kb(ei, l) + _kg(span.tension_n, l)
            add(rows_k, idx, one, ke)
            add(rows_ki, idx, one, eta * ke)
            add(rows_m, idx, one, _me(c.mass_per_length_kg_m, l))
            add(rows_mc, idx, one, _me(1.0, l))
        self.tips = []
        for d in span.dampers:
            node = int(np.argmin(np.abs(self.x - d.position_m)))
            w_i, t_i = 2 * node, 2 * node + 1
            if isinstance(d, LumpedDamper):
                z = self.ndof
                self.ndof += 1
                add(rows_k, [w_i, z], [1, 1], d.stiffness_n_per_m * np.array([[1, -1], [-1, 1]]))
                add(rows_c, [w_i, z], [1, 1], d.damping_n_s_per_m * np.array([[1, -1], [-1, 1]]))
                add(rows_m, [w_i, z], [1, 1], np.diag([d.clamp_mass_kg, d.suspended_mass_kg]))
                self.tips.append({"suspended_mass": z})
                continue
            assert isinstance(d, DoubleBeamDamper)
            sgn_in = 1 if d.position_m <= 0.5 * span.length_m else -1
            md = (d.inboard.mass_kg + d.outboard.mass_kg
                  + d.inboard.messenger_mass_per_length_kg_m * d.inboard.messenger_length_m
                  + d.outboard.messenger_mass_per_length_kg_m * d.outboard.messenger_length_m)
            add(rows_m, [w_i, t_i], [1, 1],
                np.diag([d.clamp_mass_kg, d.clamp_height_m**2 * md + d.clamp_rotary_inertia_kg_m2]))
            tips = {}
            for name, arm, s in (("inboard", d.inboard, sgn_in), ("outboard", d.outboard, -sgn_in)):
                le = arm.messenger_length_m / arm_elements
                prev, prev_sign = [w_i, t_i], [1, s]
                for _ in range(arm_elements):
                    new = [self.ndof, self.ndof + 1]
                    self.ndof += 2
                    idx, sign = prev + new, prev_sign + [1, 1]
                    ke = _kb(arm.messenger_bending_stiffness_n_m2, le)
                    add(rows_k, idx, sign, ke)
                    add(rows_ki, idx, sign, d.messenger_loss_factor * ke)
                    add(rows_m, idx, sign, _me(arm.messenger_mass_per_length_kg_m, le))
                    prev, prev_sign = new, [1, 1]
                add(rows_m, prev, [1, 1], np.diag([arm.mass_kg, arm.rotary_inertia_kg_m2]))
                tips[name] = prev
            self.tips.append(tips)

        def mat(rows):
            if not rows:
                return sp.csr_matrix((self.ndof, self.ndof))
            i, j, v = zip(*rows)
            return sp.csr_matrix((v, (i, j)), shape=(self.ndof, self.ndof))

        k_rot = float(getattr(span, "support_rotational_stiffness_n_m_per_rad", 0.0))
        fixed = [0, 2 * (nn - 1)]  # supports: w = 0
        if np.isinf(k_rot):
            fixed += [1, 2 * nn - 1]  # clamped: theta = 0 too
        elif k_rot > 0:  # a rotational spring to ground at each support
            rows_k += [(1, 1, k_rot), (2 * nn - 1, 2 * nn - 1, k_rot)]
        self.free = np.setdiff1d(np.arange(self.ndof), fixed)
        pick = lambda a: a.tocsr()[self.free][:, self.free].tocsc()  # noqa: E731
        self.K, self.Ki = pick(mat(rows_k)), pick(mat(rows_ki))
        self.M, self.C = pick(mat(rows_m)), pick(mat(rows_c))
        self.Mc = pick(mat(rows_mc))  # int w^2 dx as a quadratic form (unit mass per length)

    def node_dof(self, x_m, which=0):
        node = int(np.argmin(np.abs(self.x - x_m)))
        assert abs(self.x[node] - x_m) < 1e-9, "not a node"
        return int(np.flatnonzero(self.free == 2 * node + which)[0])

    def natural_frequencies_hz(self, max_frequency_hz):
        """All FE natural frequencies below max_frequency_hz (upper bounds of the exact ones)."""
        wmax2 = (2 * np.pi * max_frequency_hz) ** 2
        if self.K.shape[0] <= 1500:
            lam = sla.eigh(self.K.toarray(), self.M.toarray(), eigvals_only=True,
                           subset_by_value=(0.0, wmax2))
        else:
            kk, mm = self.K, self.M
            lam = np.empty(0)
            n = 40
            while True:
                vals = spla.eigsh(kk, k=n, M=mm, sigma=0.0, which="LM",
                                  return_eigenvectors=False)
                if vals.max() > wmax2:
                    lam = np.sort(vals[vals <= wmax2])
                    break
                n = int(n * 1.6)
        return np.sqrt(np.sort(lam)) / (2 * np.pi)

    def response(self, frequency_hz, forces):
        """Nodal solution ``(F, ndof_free)`` for point forces [(x_m, amplitude_n), ...]."""
        f = np.zeros(self.K.shape[0], dtype=complex)
        for x, a in forces:
            f[self.node_dof(x)] += a
        kk, mm, cc = self.K + 1j * self.Ki, self.M, self.C
        out = []
        for fr in np.atleast_1d(frequency_hz):
            w = 2 * np.pi * fr
            out.append(spla.spsolve((kk - w * w * mm + 1j * w * cc).tocsc(), f))
        return np.asarray(out)
