"""A randomised independent check of rotord's LINEAR finite-element model.

Written from the documentation only (docs/model.md s1-s3, s6-s8, s10, s12;
docs/api.md; no code of core/, api/, server/ or mpi/ was read), after the
approach of tests/e2e/test_independent.py.  A fixed seed generates
N_MODELS random but physically sensible linear rotors in rotord's model
JSON:

  * 1 or 2 shafts (names whose sorted order is not the creation order), the
    second at a speed ratio such as 1.3, -0.8, 1.5, -1.2 (one pair at the
    same ratio, one single shaft at ratio -1 and one at 1.7), 3-8 elements
    per shaft with random L, R and hollow r, some elements with their own
    E and rho, Rayleigh or Timoshenko beams (`beam: "timoshenko"`, random nu);
  * disks at random nodes (including a bearing's node and an end node) with
    random m, Id, Ip, unbalance e (some zero) and phase;
  * linear bearings to ground with kxx, kyy, kxy, kyx, cxx, cyy, cxy, cyx,
    and on two shafts a linear inter-shaft bearing (`between`); one model
    whose second shaft is held by one ground bearing and the inter-shaft one;
  * damping as {alpha, beta}, {alpha: 0, beta: 0} or {zeta1, zeta2}; g 0 or
    not, shaft_gravity on or off.

Independent numpy implementation (class Lin): rotord's DOF order
[x, y, θx, θy] per node, shafts in name order (docs/model.md s1).  Element
matrices per plane, x plane (x, θy), y plane (y, ψ = −θx):
  Rayleigh: the textbook consistent M_T, rotary inertia M_R and K;
  Timoshenko (docs/model.md s2, Nelson 1980 / Friswell et al. 2010 s5.4):
  the closed-form matrices in φ = 12EI/(κGAl²), κ Cowper's of a tube,
  checked against my own Gauss quadrature of Nelson's shape functions.
  G = ρI_p ∫(θxᵀθy − θyᵀθx) written in plane coordinates (checked against
  the matrix printed in docs/model.md s2), disks diag(m, m, Id, Id) and
  G[θx,θy] = +Ip, G = Σ r_s G_s; bearings K[x,y] = kxy etc. (to ground, or on
  the relative motion for `between`); C = αM + βK_shaft+disks + bearing C
  (s3), α, β from ζ1, ζ2 at the two lowest distinct frequencies with every
  bearing made isotropic trace/2 (s3).

Compared with build/rotor for every model:
  (a) Campbell at 0 and one random speed: damped eigenvalues (frequency,
      ζ, log decrement, and the whirl index of well-separated modes);
  (b) unbalance_response at three speeds: the x, y phasors of every output
      node on every excitation line, major, minor and the whirl index;
  (c) frequency_response to a unit force at a random node's x or y, three
      frequencies, at rest and spinning;
  (d) the static deflection under gravity (model.static) and the bearing
      loads (model.bearing_loads); the model summary's natural frequencies
      and Rayleigh α, β;
  (e) added later, on this file's model: the Campbell stability thresholds
      of one fixed gyroscopic rotor on cross-coupled bearings (where a
      branch's ζ changes sign), found here by tracking and bisection.

Measured (seed 20240611, 16 models): unbalance and frequency-response
phasors to 1e-11 of the largest at each speed, static deflections 2e-12,
bearing loads 5e-13 of the weight, Rayleigh α, β 3e-11, Campbell roots and
ζ 1e-10 (8.8e-9 whirl index) except model 3's lowest roots (1.8e-8, its
conditioning, see COND_FACTOR).

What the docs leave open, and what rotord does (found by this file):
  * a Campbell result lists the lowest 12 roots (ζ ≤ max_zeta) per speed,
    whatever the model's size; docs/api.md does not say so;
  * the unbalance response's whirl_index is in the positive sense (x
    towards y), like Campbell's "forward", also on a counter-rotating line,
    where docs/api.md's "+1: a circle turning as the shaft" reads the other
    way (test_unbalance_whirl_index_sense); line labels use |ratio| ("0.8x"
    for -0.8);
  * with "preset": "none" `damping` is required (400), though docs/model.md
    s3 gives defaults and docs/api.md's table does not mark it required.

Mutation checks (test_mutations_are_caught): each mutation of MY
implementation must make some comparison fail, so every check can fail:
  kxy_transpose      K bearing cross terms transposed       -> a, b, d
  cxy_transpose      C bearing cross terms transposed       -> a, b
  gyro_sign          G flipped                              -> a, b, c
  disk_node_off      every disk one node off                -> a, b, c, d
  drop_beta          β = 0                                  -> a, b
  beta_with_bearings βK includes the bearings               -> a, b
  phase_sign         unbalance phase −φ                     -> b
  fy_sign            F_y = +i m e w² (whirl reversed)       -> b
  unsigned_w         |w| instead of the signed r Ω          -> b (ratio < 0)
  ratio_ignored      every shaft's G at ratio 1             -> a, b
  inter_sign         inter-shaft bearing off-diagonal +k    -> b, d (not a:
                     the eigenvalues are invariant under flipping one shaft)
  no_rotary_inertia  M_R dropped                            -> a, b, c
  rayleigh_for_timo  Timoshenko shafts as Rayleigh          -> a, d
  kappa_solid        Cowper's κ of a solid section          -> a
  element_E_ignored  per-element E replaced by the shaft's  -> a, d
  shaft_g_lumped     shaft weight without moment terms      -> d
  kiso_kxx           k_iso = kxx instead of trace/2         -> natural freqs, α, β
  zeta_swap          ζ1 and ζ2 exchanged in α, β            -> α, β, a
  nu_ignored         a shaft's own nu replaced by 0.3       -> a
  kxx_ppm            every kxx 1e-6 larger (the tolerances  -> a, b, c, d
                     are tight enough to see one ppm)
  frf_conj           receptance of the conjugate convention -> c
  frf_input_swap     unit force on the other direction      -> c

Needs numpy: re-runs itself under Debian's /usr/bin/python3, or says SKIP
loudly."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import check, need_modules, rotor_json as rotor, run as run_tests  # noqa: E402

need_modules(__file__, "numpy")
import numpy as np  # noqa: E402

import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from concurrent.futures import ThreadPoolExecutor  # noqa: E402

SEED = 20240611
N_MODELS = 16
VERBOSE = os.environ.get("VERBOSE", "") not in ("", "0")

# Tolerances: rotord and this file solve the same linear algebra with
# different but backward-stable factorisations, so they agree to rounding
# amplified by the conditioning.  Measured worst cases are printed by each
# test (and are ~1e-11 and below); 1e-8 leaves room.
TOL_EIG = 1e-8       # |Δ freq| / |λ| of a Campbell root, |Δζ|, |Δ log_dec| / max(1, |log_dec|)
# ... or, for a root ω far below the system's highest ω_max, COND_FACTOR eps
# (ω_max/ω)²: perturbing the stiffness entries of model 3 (whose outer shaft
# hangs on one ground bearing and the inter-shaft one, first frequency
# 16 rad/s, (ω_max/ω)² = 6.8e8) by one ulp moves its first frequency by up to
# 1.5e-8, so neither side can be closer than that
COND_FACTOR = 8
TOL_WHIRL = 1e-6     # whirl index of modes separated by > 1e-3 from others
TOL_PHASOR = 1e-8    # |ΔX| / max |X| over the nodes of one speed/frequency
TOL_STATIC = 1e-8    # |Δu| / max |u|;  bearing loads / total weight
TOL_NAT = 1e-8       # summary natural frequencies, relative
TOL_RAYLEIGH = 1e-8  # α, β relative


def run(req):
    return rotor("run", "-", stdin=json.dumps(req).encode())


# --------------------------------------------------------------------------
# the model generator

def generate(seed=SEED, n=N_MODELS):
    rs = np.random.RandomState(seed)
    models = []
    ratio2 = [1.3, -0.8, 1.5, -1.2, 2.0, -0.5, 1.0, 0.7]
    names2 = [("lp", "hp"), ("inner", "outer"), ("s2", "s1"), ("zeta", "alpha")]
    for i in range(n):
        two = i % 2 == 1
        names = list(names2[(i // 2) % len(names2)]) if two else [["shaft", "rotor", "b"][i % 3]]
        shafts = {}
        for k, name in enumerate(names):
            ne = rs.randint(3, 9)
            els = []
            Rb = rs.uniform(0.012, 0.03) if k == 0 else rs.uniform(0.035, 0.05)
            for e in range(ne):
                R = Rb * rs.uniform(0.8, 1.25)
                el = {"L": float(rs.uniform(0.03, 0.2)), "R": float(R)}
                u = rs.rand()
                if u < 0.5:
                    el["r"] = float(R * rs.uniform(0.3, 0.8))
                if rs.rand() < 0.25:
                    el["E"] = float(rs.uniform(0.7e11, 2.2e11))
                if rs.rand() < 0.25:
                    el["rho"] = float(rs.uniform(2700, 8900))
                els.append(el)
            sh = {"E": float(rs.uniform(1.9e11, 2.15e11)), "rho": float(rs.uniform(7600, 8200)),
                  "z0": float(rs.uniform(0, 0.3)) if k else 0.0, "elements": els}
            if k == 1:
                sh["speed_ratio"] = ratio2[(i // 2) % len(ratio2)]
            elif i == 2:
                sh["speed_ratio"] = -1.0
            elif i == 4:
                sh["speed_ratio"] = 1.7
            if (i % 3 == 0 and k == 0) or (i % 4 == 1 and k == 1) or i == 5:
                sh["beam"] = "timoshenko"
                if rs.rand() < 0.5:
                    sh["nu"] = float(rs.uniform(0.2, 0.4))
            shafts[name] = sh

        def coeffs(inter=False):
            kxx, kyy = (float(10 ** rs.uniform(6.3, 8.3)) for _ in range(2))
            # cross terms below 0.3 of the geometric mean keep the symmetric
            # parts positive definite (no static divergence); skew parts may
            # still destabilise a forward whirl at speed, which is physical
            km = np.sqrt(kxx * kyy)
            cxx, cyy = (float(rs.uniform(0, 1500)) for _ in range(2))
            b = {"type": "linear", "kxx": kxx, "kyy": kyy, "cxx": cxx, "cyy": cyy}
            if rs.rand() < 0.75:
                b["kxy"] = float(rs.uniform(-0.3, 0.3) * km)
                b["kyx"] = float(rs.uniform(-0.3, 0.3) * km)
            if rs.rand() < 0.6:
                b["cxy"] = float(rs.uniform(-0.3, 0.3) * np.sqrt(cxx * cyy))
                b["cyx"] = float(rs.uniform(-0.3, 0.3) * np.sqrt(cxx * cyy))
            return b

        bearings, disks = {}, {}
        bnodes = {}
        for k, name in enumerate(names):
            nn = len(shafts[name]["elements"]) + 1
            nb = 2 + (rs.rand() < 0.3)
            if two and k == 1 and i == 3:
                nb = 1          # held by one ground bearing and the inter-shaft one
            nodes = sorted(rs.choice(np.arange(1, nn + 1), nb, replace=False).tolist())
            bnodes[name] = nodes
            for j, nd in enumerate(nodes):
                b = coeffs()
                if two:
                    b["shaft"] = name
                b["node"] = int(nd)
                bearings["brg_%s%d" % (name[:2], j)] = b
        if two:
            a, b_ = names
            na, nb_ = (len(shafts[s]["elements"]) + 1 for s in names)
            if i == 3:      # the inter node must be a second station of shaft b
                nodes_b = [x for x in range(1, nb_ + 1) if x not in bnodes[b_]]
            else:
                nodes_b = list(range(1, nb_ + 1))
            ib = coeffs(True)
            order = [{"shaft": a, "node": int(rs.randint(1, na + 1))},
                     {"shaft": b_, "node": int(rs.choice(nodes_b))}]
            if rs.rand() < 0.4:
                order = order[::-1]     # the outer shaft's node as the inner race
            ib["between"] = order
            bearings["inter"] = ib
        for k, name in enumerate(names):
            nn = len(shafts[name]["elements"]) + 1
            cand = []
            if rs.rand() < 0.6:
                cand.append(int(rs.choice(bnodes[name])))          # at a bearing's node
            if rs.rand() < 0.6:
                cand.append(int(rs.choice([1, nn])))               # at an end node
            cand += [int(x) for x in rs.permutation(np.arange(1, nn + 1))[:2]]
            nd_list = []
            for x in cand:
                if x not in nd_list:
                    nd_list.append(x)
            nd_list = nd_list[:1 + rs.randint(0, 3)]
            for j, nd in enumerate(nd_list):
                m = float(rs.uniform(0.5, 20))
                Id = float(m * rs.uniform(0.0005, 0.01))
                d = {"node": nd, "m": m, "Id": Id, "Ip": float(Id * rs.uniform(1.1, 2.0))}
                if two:
                    d["shaft"] = name
                u = rs.rand()
                if u < 0.8 or (j == 0 and k == 0):
                    d["e"] = float(rs.uniform(1e-6, 1e-4))
                    d["phase"] = float(rs.uniform(-np.pi, np.pi))
                disks["dk_%s%d" % (name[:2], j)] = d
        form = i % 3
        if form == 0:
            damping = {"alpha": float(rs.uniform(0, 20)), "beta": float(rs.uniform(0, 3e-5))}
        elif form == 1:
            # ζ2/ζ1 = (ω2/ω1)^u, |u| < 0.7, keeps α and β positive (set below)
            damping = {"zeta1": float(rs.uniform(0.002, 0.05)), "zeta2": float(rs.uniform(-0.7, 0.7))}
        else:
            damping = {"alpha": 0.0, "beta": 0.0} if i % 2 else {"alpha": float(rs.uniform(0, 5)),
                                                                  "beta": 0.0}
        model = {"disks": disks, "bearings": bearings, "damping": damping,
                 "g": [0.0, 9.81, 10.0][i % 3] if i % 4 != 2 else 9.8,
                 "shaft_gravity": bool(rs.rand() < 0.5)}
        if i == 10:
            # docs/model.md s3's default; with "preset": "none" rotord requires
            # the member (400 "required"), which docs/api.md's table does not say
            model["damping"] = {"zeta1": 0.02, "zeta2": 0.02}
        if two:
            model["shafts"] = shafts
        else:
            model["shaft"] = shafts[names[0]]
        if "zeta2" in damping and i != 10:
            w1, w2 = Lin(dict(model, damping={"alpha": 0.0, "beta": 0.0})).natural_distinct()[:2]
            damping["zeta2"] = float(damping["zeta1"] * (w2 / w1) ** damping["zeta2"])
        models.append(model)
    return models


# --------------------------------------------------------------------------
# the independent implementation

def kappa_tube(nu, m):
    m2 = m * m
    return 6 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)


def plane_matrices(E, rho, R, r, l, phi):
    """Closed-form (MT, MRpattern, K) of one plane, DOF (w_a, ψ_a, w_b, ψ_b):
    Timoshenko (Nelson; Friswell et al. 2010 s5.4) for φ > 0, Rayleigh at φ = 0.
    MR = ρI MRpattern; the element's G (plane form) = ρI_p MRpattern."""
    A = np.pi * (R * R - r * r)
    I = np.pi * (R ** 4 - r ** 4) / 4
    p = phi
    m1, m2 = 312 + 588 * p + 280 * p * p, (44 + 77 * p + 35 * p * p) * l
    m3, m4 = 108 + 252 * p + 140 * p * p, -(26 + 63 * p + 35 * p * p) * l
    m5, m6 = (8 + 14 * p + 7 * p * p) * l * l, -(6 + 14 * p + 7 * p * p) * l * l
    MT = rho * A * l / (840 * (1 + p) ** 2) * np.array(
        [[m1, m2, m3, m4], [m2, m5, -m4, m6], [m3, -m4, m1, -m2], [m4, m6, -m2, m5]])
    m7, m8 = 36.0, (3 - 15 * p) * l
    m9, m10 = (4 + 5 * p + 10 * p * p) * l * l, (-1 - 5 * p + 5 * p * p) * l * l
    MRp = 1 / (30 * l * (1 + p) ** 2) * np.array(
        [[m7, m8, -m7, m8], [m8, m9, -m8, m10], [-m7, -m8, m7, -m8], [m8, m10, -m8, m9]])
    K = E * I / (l ** 3 * (1 + p)) * np.array(
        [[12, 6 * l, -12, 6 * l], [6 * l, (4 + p) * l * l, -6 * l, (2 - p) * l * l],
         [-12, -6 * l, 12, -6 * l], [6 * l, (2 - p) * l * l, -6 * l, (4 + p) * l * l]])
    return MT, MRp, K


def plane_matrices_quadrature(E, rho, R, r, l, phi, kGA):
    """The same from Nelson's interdependent shape functions by Gauss
    quadrature (a self-check of the closed forms above)."""
    A = np.pi * (R * R - r * r)
    I = np.pi * (R ** 4 - r ** 4) / 4
    xg, wg = np.polynomial.legendre.leggauss(8)
    MT, MR, K = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros((4, 4))
    p = phi
    for xi_, w_ in zip(xg, wg):
        s = 0.5 * (xi_ + 1)
        dz = 0.5 * l * w_
        N = np.array([1 - 3 * s * s + 2 * s ** 3 + p * (1 - s),
                      l * (s - 2 * s * s + s ** 3 + p * (s - s * s) / 2),
                      3 * s * s - 2 * s ** 3 + p * s,
                      l * (-s * s + s ** 3 + p * (-s + s * s) / 2)]) / (1 + p)
        dN = np.array([-6 * s + 6 * s * s - p,
                       l * (1 - 4 * s + 3 * s * s + p * (1 - 2 * s) / 2),
                       6 * s - 6 * s * s + p,
                       l * (-2 * s + 3 * s * s + p * (-1 + 2 * s) / 2)]) / ((1 + p) * l)
        P = np.array([6 * (-s + s * s) / l, 1 - 4 * s + 3 * s * s + p * (1 - s),
                      6 * (s - s * s) / l, -2 * s + 3 * s * s + p * s]) / (1 + p)
        dP = np.array([6 * (-1 + 2 * s) / l, (-4 + 6 * s - p),
                       6 * (1 - 2 * s) / l, (-2 + 6 * s + p)]) / ((1 + p) * l)
        MT += rho * A * np.outer(N, N) * dz
        MR += np.outer(P, P) * dz
        g = dN - P
        K += (E * I * np.outer(dP, dP) + (kGA * np.outer(g, g) if p > 0 else 0)) * dz
    return MT, MR, K


IX = [0, 3, 4, 7]                    # x plane: xa, θya, xb, θyb
IY = [1, 2, 5, 6]                    # y plane: ya, θxa, yb, θxb  (ψ = −θx)
SY = np.array([1.0, -1.0, 1.0, -1.0])


def to8(P):
    """A plane matrix placed in both planes of an 8x8 in rotord's order."""
    L = np.zeros((8, 8))
    L[np.ix_(IX, IX)] += P
    L[np.ix_(IY, IY)] += SY[:, None] * P * SY[None, :]
    return L


def gyro8(Ge):
    """u'Gv = ρIp∫(θx(u)θy(v) − θy(u)θx(v)), θy = ψx, θx = −ψy."""
    L = np.zeros((8, 8))
    L[np.ix_(IX, IY)] += Ge * SY[None, :]
    L[np.ix_(IY, IX)] -= SY[:, None] * Ge
    return L


class Lin:
    """The linear rotor of a model document, in rotord's DOF order."""

    def __init__(self, model, mut=()):
        self.mut = mut = set(mut)
        self.model = model
        shafts = model["shafts"] if "shafts" in model else {"shaft": model["shaft"]}
        self.shafts = shafts
        self.names = sorted(shafts)
        self.base, self.nodes, n = {}, {}, 0
        for s in self.names:
            self.base[s] = n
            self.nodes[s] = len(shafts[s]["elements"]) + 1
            n += 4 * self.nodes[s]
        self.n = n
        self.ratio = {s: (1.0 if "ratio_ignored" in mut else float(shafts[s].get("speed_ratio", 1.0)))
                      for s in self.names}
        self.sign_ratio = {s: float(shafts[s].get("speed_ratio", 1.0)) for s in self.names}
        self.gsign = -1.0 if "gyro_sign" in mut else 1.0
        M, K, G = (np.zeros((n, n)) for _ in range(3))
        fg = np.zeros(n)
        g = float(model.get("g", 0.0))
        for s in self.names:
            sh = shafts[s]
            timo = sh.get("beam", "rayleigh") == "timoshenko" and "rayleigh_for_timo" not in mut
            nu = 0.3 if "nu_ignored" in mut else float(sh.get("nu", 0.3))
            for e, el in enumerate(sh["elements"]):
                E = sh["E"] if "element_E_ignored" in mut else el.get("E", sh["E"])
                rho = el.get("rho", sh["rho"])
                R, r, l = el["R"], el.get("r", 0.0), el["L"]
                phi = 0.0
                if timo:
                    A = np.pi * (R * R - r * r)
                    I = np.pi * (R ** 4 - r ** 4) / 4
                    kap = kappa_tube(nu, 0.0 if "kappa_solid" in mut else r / R)
                    phi = 12 * E * I / (kap * E / (2 * (1 + nu)) * A * l * l)
                MT, MRp, Ke = plane_matrices(E, rho, R, r, l, phi)
                I = np.pi * (R ** 4 - r ** 4) / 4
                Me = MT + (0 if "no_rotary_inertia" in mut else rho * I * MRp)
                Ge = rho * 2 * I * MRp          # ρ I_p, I_p = 2I
                idx = list(range(self.base[s] + 4 * e, self.base[s] + 4 * e + 8))
                M[np.ix_(idx, idx)] += to8(Me)
                K[np.ix_(idx, idx)] += to8(Ke)
                G[np.ix_(idx, idx)] += self.gsign * self.ratio[s] * gyro8(Ge)
                if model.get("shaft_gravity", False) and g:
                    MT8 = to8(MT)
                    uy = np.zeros(8)
                    uy[[1, 5]] = 1.0
                    fe = -g * MT8 @ uy
                    if "shaft_g_lumped" in mut:
                        fe[[2, 6]] = 0.0
                    fg[idx] += fe
        self.disk_dof = {}
        for name, d in model.get("disks", {}).items():
            s = d.get("shaft", self.names[0])
            nd = d["node"]
            if "disk_node_off" in mut:
                nd = nd + 1 if nd < self.nodes[s] else nd - 1
            o = self.base[s] + 4 * (nd - 1)
            self.disk_dof[name] = o
            M[o, o] += d["m"]
            M[o + 1, o + 1] += d["m"]
            M[o + 2, o + 2] += d["Id"]
            M[o + 3, o + 3] += d["Id"]
            G[o + 2, o + 3] += self.gsign * self.ratio[s] * d["Ip"]
            G[o + 3, o + 2] -= self.gsign * self.ratio[s] * d["Ip"]
            fg[o + 1] -= d["m"] * g
        self.Msd, self.Ksd = M.copy(), K.copy()
        Kb, Cb, Kiso = (np.zeros((n, n)) for _ in range(3))
        self.bearing_ends = {}
        for name, b in model["bearings"].items():
            check(b.get("type") == "linear", "linear bearings only")
            if "between" in b:
                ends = [self.base[e["shaft"]] + 4 * (e["node"] - 1) for e in b["between"]]
            else:
                ends = [self.base[b.get("shaft", self.names[0])] + 4 * (b["node"] - 1)]
            self.bearing_ends[name] = ends
            kxx = b["kxx"] * (1 + 1e-6 if "kxx_ppm" in mut else 1.0)
            k2 = np.array([[kxx, b.get("kxy", 0.0)], [b.get("kyx", 0.0), b["kyy"]]])
            c2 = np.array([[b["cxx"], b.get("cxy", 0.0)], [b.get("cyx", 0.0), b["cyy"]]])
            if "kxy_transpose" in mut:
                k2 = k2.T
            if "cxy_transpose" in mut:
                c2 = c2.T
            kiso = (b["kxx"] if "kiso_kxx" in mut else 0.5 * (b["kxx"] + b["kyy"])) * np.eye(2)
            for Mx, blk in ((Kb, k2), (Cb, c2), (Kiso, kiso)):
                self._add_bearing(Mx, ends, blk)
        self.Kb, self.Cb = Kb, Cb
        self.M, self.K, self.G, self.fg = M, K + Kb, G, fg
        self.Kiso = K + Kiso
        # the largest undamped frequency: a root ω is known to about
        # eps (ω_max/ω)² relative from matrices rounded entry by entry
        Li = np.linalg.inv(np.linalg.cholesky(M))
        self.wmax = np.sqrt(np.max(np.linalg.eigvalsh(Li @ (0.5 * (self.K + self.K.T)) @ Li.T)))
        self.alpha, self.beta = self.rayleigh()
        beta = 0.0 if "drop_beta" in mut else self.beta
        Kbeta = self.K if "beta_with_bearings" in mut else self.Ksd
        self.C = self.alpha * self.Msd + beta * Kbeta + Cb

    def _add_bearing(self, Mx, ends, blk):
        a = ends[0]
        Mx[a:a + 2, a:a + 2] += blk
        if len(ends) == 2:
            b = ends[1]
            sgn = 1.0 if "inter_sign" in self.mut else -1.0
            Mx[b:b + 2, b:b + 2] += blk
            Mx[a:a + 2, b:b + 2] += sgn * blk
            Mx[b:b + 2, a:a + 2] += sgn * blk

    def natural_distinct(self):
        """docs/model.md s3: undamped at rest, bearings isotropic trace/2,
        x/y twins within 1e-6 relative once, rigid roots < 1e-3 skipped."""
        L = np.linalg.cholesky(self.M)
        Li = np.linalg.inv(L)
        w2 = np.linalg.eigvalsh(Li @ self.Kiso @ Li.T)
        w = np.sqrt(np.clip(w2, 0, None))
        out = []
        for x in w:
            if x < 1e-3:
                continue
            if out and abs(x - out[-1]) <= 1e-6 * x:
                continue
            out.append(x)
        return np.array(out)

    def rayleigh(self):
        d = self.model.get("damping", {"zeta1": 0.02, "zeta2": 0.02})
        if "alpha" in d:
            return float(d["alpha"]), float(d["beta"])
        z1, z2 = d["zeta1"], d["zeta2"]
        if "zeta_swap" in self.mut:
            z1, z2 = z2, z1
        w1, w2 = self.natural_distinct()[:2]
        alpha = 2 * w1 * w2 * (z1 * w2 - z2 * w1) / (w2 * w2 - w1 * w1)
        beta = 2 * (z2 * w2 - z1 * w1) / (w2 * w2 - w1 * w1)
        return alpha, beta

    def D(self, speed):
        return self.C + speed * self.G

    def campbell(self, speed):
        """(λ, eigenvectors' displacement parts) of the roots with Im λ > 0."""
        n = self.n
        Minv = np.linalg.inv(self.M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ self.K, -Minv @ self.D(speed)]])
        lam, V = np.linalg.eig(A)
        keep = lam.imag > 1e-9 * np.abs(lam)
        return lam[keep], V[:n, keep]

    def dyn(self, w, speed):
        return self.K - w * w * self.M + 1j * w * self.D(speed)

    def unbalance(self, speed):
        """{ratio: phasor vector} per distinct signed ratio with an unbalanced disk."""
        lines = {}
        for name, d in self.model.get("disks", {}).items():
            s = d.get("shaft", self.names[0])
            me = d["m"] * d.get("e", 0.0)
            if me <= 0:
                continue
            r = self.sign_ratio[s]
            w = r * speed
            wf = abs(w) if "unsigned_w" in self.mut else w
            ph = d.get("phase", 0.0) * (-1 if "phase_sign" in self.mut else 1)
            F = lines.setdefault(r, np.zeros(self.n, complex))
            o = self.disk_dof[name]
            F[o] += me * wf * wf * np.exp(1j * ph)
            F[o + 1] += (1j if "fy_sign" in self.mut else -1j) * me * wf * wf * np.exp(1j * ph)
        out = {}
        for r, F in lines.items():
            w = r * speed
            wf = abs(w) if "unsigned_w" in self.mut else w
            out[r] = np.linalg.solve(self.dyn(wf, speed), F)
        return out

    def receptance(self, dof, w, speed):
        if "frf_input_swap" in self.mut:
            dof = dof + 1 if dof % 4 == 0 else dof - 1
        e = np.zeros(self.n, complex)
        e[dof] = 1.0
        H = np.linalg.solve(self.dyn(w, speed), e)
        return np.conj(H) if "frf_conj" in self.mut else H

    def static(self):
        return np.linalg.solve(self.K, self.fg)

    def node_dof(self, name):
        """docs/api.md node names -> the x DOF."""
        m = self.model
        if name in m.get("disks", {}):
            return self.disk_dof[name]
        if name in m["bearings"]:
            return self.bearing_ends[name][0]
        if "." in name:
            s, nd = name.split(".")
            return self.base[s] + 4 * (int(nd[4:]) - 1)
        return self.base[self.names[0]] + 4 * (int(name[4:]) - 1)

    def bearing_load(self, name, u):
        b = self.model["bearings"][name]
        ends = self.bearing_ends[name]
        z = u[ends[0]:ends[0] + 2].copy()
        if len(ends) == 2:
            z -= u[ends[1]:ends[1] + 2]
        k2 = np.array([[b["kxx"], b.get("kxy", 0.0)], [b.get("kyx", 0.0), b["kyy"]]])
        if "kxy_transpose" in self.mut:
            k2 = k2.T
        return -k2 @ z


def zeta_of(lam):
    return -lam.real / np.abs(lam)


def whirl_of(lin, v):
    """docs/model.md s10: Σ Im(X conj Y) / Σ(|X|²+|Y|²)/2 over the translational pairs."""
    X, Y = v[0::4], v[1::4]
    return np.sum(np.imag(X * np.conj(Y))) / (np.sum(np.abs(X) ** 2 + np.abs(Y) ** 2) / 2)


def ellipse(X, Y, w, shaft_sense=False):
    """(major, minor, whirl index) of x = Re(X e^{iwt}), y = Re(Y e^{iwt}).
    z = x + iy = (X + iY)/2 e^{iwt} + conj(X − iY)/2 e^{−iwt}: the first part
    turns with the signed w, i.e. with the shaft.  The whirl index is taken in
    the positive sense (x towards y), Campbell's "forward" (docs/model.md
    s10, s12): for w < 0 that is the second part.  docs/api.md says "+1: a
    circle turning as the shaft", which for a counter-rotating shaft
    (w < 0) reads the other way (shaft_sense=True); rotord does the former
    (see test_unbalance_whirl_index_sense)."""
    rw, rc = abs(X + 1j * Y) / 2, abs(X - 1j * Y) / 2
    rp, rm = (rw, rc) if (w > 0 or shaft_sense) else (rc, rw)
    return rp + rm, abs(rp - rm), (rp * rp - rm * rm) / (rp * rp + rm * rm)


# --------------------------------------------------------------------------
# the cases: requests and rotord's answers, computed once

CASES = None


def build_cases():
    rs = np.random.RandomState(SEED + 1)
    cases = []
    for i, model in enumerate(generate()):
        lin = Lin(model)
        names = lin.names
        nodes = list(model["disks"]) + list(model["bearings"])
        for _ in range(3):
            s = names[rs.randint(len(names))]
            nd = rs.randint(1, lin.nodes[s] + 1)
            nodes.append("%s.node%d" % (s, nd) if len(names) > 1 else "node%d" % nd)
        seen = []
        for x in nodes:
            if x not in seen:
                seen.append(x)
        nodes = seen[:16]
        speed = float(rs.uniform(300, 3000))
        uspeeds = sorted(float(x) for x in rs.uniform(100, 3000, 3))
        freqs = sorted(float(x) for x in rs.uniform(50, 4000, 3))
        inp = str(rs.choice(nodes)) + "." + str(rs.choice(["x", "y"]))
        fspeed = float(rs.uniform(500, 3000))
        c = {"i": i, "model": model, "nodes": nodes, "speed": speed, "uspeeds": uspeeds,
             "freqs": freqs, "input": inp, "fspeed": fspeed}
        base = {"preset": "none", "model": model}
        c["req"] = {
            "campbell": dict(base, analysis="campbell", sweep={"values": [0.0, speed]}),
            "unbalance": dict(base, analysis="unbalance_response", sweep={"values": uspeeds},
                              output={"nodes": nodes}),
            "frf0": dict(base, analysis="frequency_response", speed=0.0, output={"nodes": nodes},
                         sweep={"param": "frequency", "values": freqs, "input": inp}),
            "frf": dict(base, analysis="frequency_response", speed=fspeed, output={"nodes": nodes},
                        sweep={"param": "frequency", "values": freqs, "input": inp}),
        }
        cases.append(c)
    jobs = [(c, k) for c in cases for k in c["req"]]
    with ThreadPoolExecutor(max_workers=2) as ex:
        docs = list(ex.map(lambda ck: run(ck[0]["req"][ck[1]]), jobs))
    for (c, k), d in zip(jobs, docs):
        c.setdefault("doc", {})[k] = d
    return cases


def cases():
    global CASES
    if CASES is None:
        CASES = build_cases()
    return CASES


def describe(c):
    m = c["model"]
    sh = m["shafts"] if "shafts" in m else {"shaft": m["shaft"]}
    parts = ["%s:%del r=%g %s" % (s, len(v["elements"]), v.get("speed_ratio", 1),
                                  v.get("beam", "rayl")[:4]) for s, v in sorted(sh.items())]
    return "model %d [%s; %d disks, %d bearings%s; %s; g=%g%s]" % (
        c["i"], ", ".join(parts), len(m["disks"]), len(m["bearings"]),
        " +inter" if "inter" in m["bearings"] else "", "/".join(sorted(m.get("damping", ["default"]))),
        m["g"], " shaft_g" if m["shaft_gravity"] else "")


# --------------------------------------------------------------------------
# comparisons: each returns a dict of worst errors and a list of failures

def cmp_campbell(c, lin):
    doc = c["doc"]["campbell"]["campbell"]
    err = {"eig": 0.0, "zeta": 0.0, "log_dec": 0.0, "whirl": 0.0, "count": 0}
    bad = []
    for j, speed in enumerate([0.0, c["speed"]]):
        lam, V = lin.campbell(speed)
        zeta = -lam.real / np.abs(lam)
        mine = [(lam[k], zeta[k], V[:, k]) for k in np.argsort(lam.imag)]
        theirs = [(m["freq"][j], m["zeta"][j], m["log_dec"][j], m["whirl_index"][j])
                  for m in doc["modes"] if m["freq"][j] is not None]
        # rotord lists the lowest roots (12 of them, undocumented) with
        # ζ ≤ max_zeta: each of its roots must be one of mine, and each of mine
        # with ζ < 0.45 below its highest must be listed
        lams = np.array([m[0] for m in mine])
        top = max(t[0] for t in theirs)
        want = [m for m in mine if m[1] < 0.45 and m[0].imag < top * (1 - 1e-6)]
        got = [t for t in theirs if t[0] < top * (1 - 1e-6)]
        if len(want) != len(got):
            bad.append("speed %g: %d roots with zeta < 0.45 below %.6g here, %d in rotord" % (
                speed, len(want), top, len(got)))
            err["count"] += 1
        for f, z, ld, wi in theirs:
            tol = max(TOL_EIG, COND_FACTOR * 2.2e-16 * (lin.wmax / max(f, 1e-300)) ** 2)
            dist = np.abs(lams.imag - f) / np.abs(lams) + np.abs(zeta_of(lams) - z)
            k = int(np.argmin(dist))
            e = abs(lams[k].imag - f) / abs(lams[k])
            err["eig"] = max(err["eig"], e)
            zm = mine[k][1]
            err["zeta"] = max(err["zeta"], abs(zm - z))
            if ld is None:      # docs/api.md: null for |ζ| ≥ 1
                ldm, ld = (0.0, 0.0) if abs(zm) > 1 - 1e-9 else (1.0, 0.0)
            else:
                ldm = 2 * np.pi * zm / np.sqrt(1 - zm * zm)
            err["log_dec"] = max(err["log_dec"], abs(ldm - ld) / max(1.0, abs(ld)))
            err["eig/tol"] = max(err.get("eig/tol", 0.0), e / tol, abs(zm - z) / tol)
            if e > tol or abs(zm - z) > tol or abs(ldm - ld) > tol * max(1.0, abs(ld)):
                bad.append("speed %g: root %.9g (zeta %.3g) off by %.2e rel, zeta %.2e" % (
                    speed, f, z, e, abs(zm - z)))
            others = np.delete(lams, k)
            if len(others) and np.min(np.abs(others - lams[k])) > 1e-3 * abs(lams[k]):
                wm = whirl_of(lin, mine[k][2])
                err["whirl"] = max(err["whirl"], abs(wm - wi))
                if abs(wm - wi) > TOL_WHIRL:
                    bad.append("speed %g: root %.9g whirl index %.6g here, %.6g rotord" % (
                        speed, f, wm, wi))
    return err, bad


def cmp_unbalance(c, lin):
    doc = c["doc"]["unbalance"]["unbalance_response"]
    err = {"phasor": 0.0, "ellipse": 0.0, "whirl": 0.0, "lines": 0}
    bad = []
    speeds = doc["speeds"]
    ratios_doc = sorted(l["ratio"] for l in doc["lines"])
    mine_all = [lin.unbalance(s) for s in speeds]
    ratios_mine = sorted(mine_all[0])
    if len(ratios_doc) != len(ratios_mine) or \
            np.max(np.abs(np.array(ratios_doc) - np.array(ratios_mine))) > 1e-12:
        bad.append("lines %s here, %s rotord" % (ratios_mine, ratios_doc))
        err["lines"] += 1
        return err, bad
    # one line per distinct signed ratio of the unbalanced shafts, in the
    # shafts' name order, each naming its shafts (docs/api.md)
    order, owners = [], {}
    for s in lin.names:
        if any(d.get("shaft", lin.names[0]) == s and d["m"] * d.get("e", 0.0) > 0
               for d in lin.model["disks"].values()):
            r = lin.sign_ratio[s]
            if r not in order:
                order.append(r)
            owners.setdefault(r, []).append(s)
    got = [(l["ratio"], l["shafts"]) for l in doc["lines"]]
    if got != [(r, owners[r]) for r in order]:
        bad.append("lines %s rotord, %s here" % (got, [(r, owners[r]) for r in order]))
        err["lines"] += 1
    for line in doc["lines"]:
        r = min(ratios_mine, key=lambda x: abs(x - line["ratio"]))
        for j, s in enumerate(speeds):
            X = mine_all[j][r]
            scale = 0.0
            rows = []
            for nd in line["nodes"]:
                o = lin.node_dof(nd["node"])
                Xm, Ym = X[o], X[o + 1]
                Xt = nd["x_amp"][j] * np.exp(1j * nd["x_phase"][j])
                Yt = nd["y_amp"][j] * np.exp(1j * nd["y_phase"][j])
                scale = max(scale, abs(Xm), abs(Ym))
                rows.append((nd, Xm, Ym, Xt, Yt))
            for nd, Xm, Ym, Xt, Yt in rows:
                e = max(abs(Xm - Xt), abs(Ym - Yt)) / scale
                err["phasor"] = max(err["phasor"], e)
                maj, mnr, wi = ellipse(Xm, Ym, r * s, "whirl_shaft_sense" in lin.mut)
                ee = max(abs(maj - nd["major"][j]), abs(mnr - nd["minor"][j])) / scale
                err["ellipse"] = max(err["ellipse"], ee)
                ew = abs(wi - nd["whirl_index"][j]) if maj > 1e-6 * scale else 0.0
                err["whirl"] = max(err["whirl"], ew)
                if e > TOL_PHASOR or ee > TOL_PHASOR or ew > TOL_WHIRL:
                    bad.append("line %s (ratio %g) speed %g node %s: phasor %.2e ellipse %.2e whirl %.2e "
                               "(x %s vs %s)" % (line["label"], line["ratio"], s, nd["node"], e, ee, ew,
                                                 np.round(Xm, 12), np.round(Xt, 12)))
    return err, bad


def cmp_frf(c, lin, key):
    doc = c["doc"][key]["frequency_response"]
    speed = doc["speed"]
    name, comp = c["input"].rsplit(".", 1)
    dof = lin.node_dof(name) + (1 if comp == "y" else 0)
    err = {"phasor": 0.0}
    bad = []
    for j, w in enumerate(doc["frequencies"]):
        H = lin.receptance(dof, w, speed)
        scale = max(max(abs(H[lin.node_dof(nd["node"])]), abs(H[lin.node_dof(nd["node"]) + 1]))
                    for nd in doc["nodes"])
        for nd in doc["nodes"]:
            o = lin.node_dof(nd["node"])
            Xt = nd["x_amp"][j] * np.exp(1j * nd["x_phase"][j])
            Yt = nd["y_amp"][j] * np.exp(1j * nd["y_phase"][j])
            e = max(abs(H[o] - Xt), abs(H[o + 1] - Yt)) / scale
            err["phasor"] = max(err["phasor"], e)
            if e > TOL_PHASOR:
                bad.append("%s speed %g freq %g node %s: %.2e" % (key, speed, w, nd["node"], e))
    return err, bad


def cmp_static(c, lin):
    mod = c["doc"]["campbell"]["model"]
    u = lin.static()
    err = {"static": 0.0, "loads": 0.0}
    bad = []
    st = mod["static"]
    scale = max(1e-300, max(max(abs(u[lin.node_dof(k)]), abs(u[lin.node_dof(k) + 1])) for k in st))
    for k, v in st.items():
        o = lin.node_dof(k)
        e = max(abs(u[o] - v["x"]), abs(u[o + 1] - v["y"])) / scale
        err["static"] = max(err["static"], e)
        if e > TOL_STATIC:
            bad.append("static %s: (%.9g, %.9g) here, (%.9g, %.9g) rotord, %.2e" % (
                k, u[o], u[o + 1], v["x"], v["y"], e))
    W = max(1e-300, -np.sum(lin.fg[1::4]))
    for k, v in mod["bearing_loads"].items():
        f = lin.bearing_load(k, u)
        e = max(abs(f[0] - v["x"]), abs(f[1] - v["y"])) / W
        err["loads"] = max(err["loads"], e)
        if e > TOL_STATIC:
            bad.append("bearing load %s: %s here, (%.9g, %.9g) rotord, %.2e of the weight" % (
                k, f, v["x"], v["y"], e))
    if c["model"]["g"] == 0 and scale > 1e-300:
        bad.append("g = 0 but a static deflection")
    return err, bad


def cmp_summary(c, lin):
    mod = c["doc"]["campbell"]["model"]
    err = {"nat": 0.0, "nat/tol": 0.0, "alpha": 0.0, "beta": 0.0}
    bad = []
    if mod["dof"] != lin.n:
        bad.append("dof %d here, %d rotord" % (lin.n, mod["dof"]))
    mine = lin.natural_distinct()
    th = np.array(mod["natural_frequencies"])
    if len(th) != len(mine):
        bad.append("%d distinct natural frequencies here, %d rotord" % (len(mine), len(th)))
    k = min(len(mine), len(th))
    tol = np.maximum(TOL_NAT, COND_FACTOR * 2.2e-16 * (lin.wmax / th[:k]) ** 2)
    e = np.max(np.abs(mine[:k] - th[:k]) / th[:k])
    err["nat"] = e
    err["nat/tol"] = np.max(np.abs(mine[:k] - th[:k]) / th[:k] / tol)
    if err["nat/tol"] > 1:
        bad.append("natural frequencies %s here, %s rotord (%.2e)" % (mine[:k], th[:k], e))
    for sname, sh in lin.shafts.items():
        z = sh.get("z0", 0.0) + np.concatenate([[0.0], np.cumsum([e["L"] for e in sh["elements"]])])
        got = mod["shafts"][sname]
        if got["nodes"] != lin.nodes[sname] or got["dof"] != lin.base[sname] or \
                np.max(np.abs(np.array(got["z"]) - z)) > 1e-12 or \
                got["speed_ratio"] != sh.get("speed_ratio", 1.0):
            bad.append("shaft %s: %s rotord; nodes %d dof %d z %s here" % (
                sname, got, lin.nodes[sname], lin.base[sname], z))
    a, b = mod["rayleigh"]["alpha"], mod["rayleigh"]["beta"]
    ea = abs(a - lin.alpha) / max(abs(a), 1e-300) if a or lin.alpha else 0.0
    eb = abs(b - lin.beta) / max(abs(b), 1e-300) if b or lin.beta else 0.0
    err["alpha"], err["beta"] = ea, eb
    tolr = max(TOL_RAYLEIGH, 4 * COND_FACTOR * 2.2e-16 * (lin.wmax / th[0]) ** 2)
    if ea > tolr or eb > tolr:
        bad.append("alpha, beta %.12g %.12g here, %.12g %.12g rotord" % (lin.alpha, lin.beta, a, b))
    return err, bad


CHECKS = {
    "campbell": cmp_campbell,
    "unbalance": cmp_unbalance,
    "frf_rest": lambda c, lin: cmp_frf(c, lin, "frf0"),
    "frf_spin": lambda c, lin: cmp_frf(c, lin, "frf"),
    "static": cmp_static,
    "summary": cmp_summary,
}


def run_check(name, mut=()):
    worst, bad = {}, []
    for c in cases():
        lin = Lin(c["model"], mut)
        err, b = CHECKS[name](c, lin)
        for k, v in err.items():
            worst[k] = max(worst.get(k, 0), v)
        bad += ["%s: %s" % (describe(c), x) for x in b]
    return worst, bad


def report(name):
    worst, bad = run_check(name)
    print("%s over %d models: worst %s" % (name, len(cases()), ", ".join(
        "%s %.1e" % kv for kv in sorted(worst.items()))))
    check(not bad, "\n".join(bad[:20]))


# --------------------------------------------------------------------------
# tests

def test_own_element_matrices():
    """My element matrices against docs/model.md s2's printed G and against
    my own quadrature of Nelson's shape functions (a self-check)."""
    l, R, r, E, rho = 0.13, 0.03, 0.012, 2.05e11, 7800.0
    _, MRp, _ = plane_matrices(E, rho, R, r, l, 0.0)
    Ip = np.pi * (R ** 4 - r ** 4) / 2
    G8 = gyro8(rho * Ip * MRp) / (rho * np.pi * (R ** 4 - r ** 4) / (60 * l))
    L2 = l * l
    printed = np.array([
        [0, 36, -3 * l, 0, 0, -36, -3 * l, 0], [-36, 0, 0, -3 * l, 36, 0, 0, -3 * l],
        [3 * l, 0, 0, 4 * L2, -3 * l, 0, 0, -L2], [0, 3 * l, -4 * L2, 0, 0, -3 * l, L2, 0],
        [0, -36, 3 * l, 0, 0, 36, 3 * l, 0], [36, 0, 0, 3 * l, -36, 0, 0, 3 * l],
        [3 * l, 0, 0, -L2, -3 * l, 0, 0, 4 * L2], [0, 3 * l, L2, 0, 0, -3 * l, -4 * L2, 0]])
    e = np.max(np.abs(G8 - printed)) / np.max(np.abs(printed))
    print("G against docs/model.md s2's printed matrix: %.1e" % e)
    check(e < 1e-12, e)
    worst = 0.0
    for nu, m in ((0.3, 0.4), (0.25, 0.0), (0.35, 0.8)):
        A = np.pi * (R * R - (m * R) ** 2)
        I = np.pi * (R ** 4 - (m * R) ** 4) / 4
        for l in (0.02, 0.1, 0.3):
            kGA = kappa_tube(nu, m) * E / (2 * (1 + nu)) * A
            phi = 12 * E * I / (kGA * l * l)
            a = plane_matrices(E, rho, R, m * R, l, phi)
            b = plane_matrices_quadrature(E, rho, R, m * R, l, phi, kGA)
            for x, y in zip(a, b):
                worst = max(worst, np.max(np.abs(x - y)) / np.max(np.abs(x)))
    a0 = plane_matrices(E, rho, R, r, 0.1, 0.0)
    b0 = plane_matrices_quadrature(E, rho, R, r, 0.1, 0.0, 0.0)
    for x, y in zip(a0, b0):
        worst = max(worst, np.max(np.abs(x - y)) / np.max(np.abs(x)))
    print("Timoshenko/Rayleigh closed forms against quadrature: %.1e" % worst)
    check(worst < 1e-12, worst)
    check(abs(kappa_tube(0.3, 0.0) - 6 * 1.3 / 8.8) < 1e-15)


def test_campbell_damped_roots():
    report("campbell")


def test_unbalance_response():
    report("unbalance")


def test_unbalance_whirl_index_sense():
    """docs/api.md's unbalance whirl_index "+1: a circle turning as the
    shaft" is ambiguous for a counter-rotating shaft.  rotord measures it in
    the positive sense (as Campbell's whirl indicator, docs/model.md s10);
    the literal "as that shaft" reading disagrees on every line of ratio < 0."""
    neg = [c for c in cases() if any(l["ratio"] < 0 for l in
                                     c["doc"]["unbalance"]["unbalance_response"]["lines"])]
    check(neg, "no model with a counter-rotating unbalanced shaft")
    worst, bad = run_check("unbalance", ("whirl_shaft_sense",))
    print("%d models with a counter-rotating unbalanced line; the shaft-sense reading: %d "
          "mismatches (whirl up to %.2f); the positive-sense one: see test_unbalance_response"
          % (len(neg), len(bad), worst["whirl"]))
    check(bad and all("(ratio -" in b for b in bad), bad[:3])


def test_frequency_response_at_rest():
    report("frf_rest")


def test_frequency_response_spinning():
    report("frf_spin")


def test_static_deflection_and_bearing_loads():
    report("static")


def test_model_summary():
    report("summary")


def test_generator_covers_the_features():
    ms = [c["model"] for c in cases()]
    allsh = [s for m in ms for s in (m["shafts"].values() if "shafts" in m else [m["shaft"]])]
    two = [m for m in ms if "shafts" in m]
    feats = {
        "two shafts": len(two),
        "negative ratio": sum(1 for s in allsh if s.get("speed_ratio", 1) < 0),
        "timoshenko": sum(1 for s in allsh if s.get("beam") == "timoshenko"),
        "hollow element": sum(1 for s in allsh for e in s["elements"] if e.get("r", 0) > 0),
        "element E": sum(1 for s in allsh for e in s["elements"] if "E" in e),
        "inter-shaft": sum(1 for m in two if "inter" in m["bearings"]),
        "kxy": sum(1 for m in ms for b in m["bearings"].values() if b.get("kxy", 0)),
        "cxy": sum(1 for m in ms for b in m["bearings"].values() if b.get("cxy", 0)),
        "zeta damping": sum(1 for m in ms if "zeta1" in m.get("damping", {})),
        "gravity": sum(1 for m in ms if m["g"] > 0),
        "shaft gravity": sum(1 for m in ms if m["g"] > 0 and m["shaft_gravity"]),
        "disk at bearing node": 0, "disk at end node": 0, "unbalanced lines > 1": 0,
    }
    for c in cases():
        m = c["model"]
        lin = Lin(m)
        for d in m["disks"].values():
            s = d.get("shaft", lin.names[0])
            if any(b.get("node") == d["node"] and b.get("shaft", s) == s
                   for b in m["bearings"].values()):
                feats["disk at bearing node"] += 1
            if d["node"] in (1, lin.nodes[s]):
                feats["disk at end node"] += 1
        if len(c["doc"]["unbalance"]["unbalance_response"]["lines"]) > 1:
            feats["unbalanced lines > 1"] += 1
    print("features: %s" % feats)
    check(all(v > 0 for v in feats.values()), feats)


MUTATIONS = {
    "kxy_transpose": ("campbell", "unbalance", "static"),
    "cxy_transpose": ("campbell", "unbalance"),
    "gyro_sign": ("campbell", "unbalance", "frf_spin"),
    "disk_node_off": ("campbell", "unbalance", "frf_rest", "static"),
    "drop_beta": ("campbell", "unbalance"),
    "beta_with_bearings": ("campbell", "unbalance"),
    "phase_sign": ("unbalance",),
    "fy_sign": ("unbalance",),
    "unsigned_w": ("unbalance",),
    "ratio_ignored": ("campbell", "unbalance"),
    # flipping every DOF of one shaft maps the mutated inter-shaft coupling to
    # the right one and leaves M, K, G, C of each shaft alone: the Campbell
    # roots cannot see it, the responses and the static deflection do
    "inter_sign": ("unbalance", "static"),
    "no_rotary_inertia": ("campbell", "unbalance", "frf_rest"),
    "rayleigh_for_timo": ("campbell", "static"),
    "kappa_solid": ("campbell",),
    "element_E_ignored": ("campbell", "static"),
    "shaft_g_lumped": ("static",),
    "kiso_kxx": ("summary",),
    "zeta_swap": ("summary", "campbell"),
    "nu_ignored": ("campbell",),
    "kxx_ppm": ("campbell", "unbalance", "frf_rest", "static"),
    "frf_conj": ("frf_rest", "frf_spin"),
    "frf_input_swap": ("frf_rest", "frf_spin"),
}


THRESHOLD_MODEL = {"shaft": {"E": 2.1e11, "rho": 7800, "elements": [{"L": 0.1, "R": 0.02}] * 6},
                   "disks": {"d1": {"node": 3, "m": 5, "Id": 0.02, "Ip": 0.04},
                             "d2": {"node": 7, "m": 10, "Id": 0.05, "Ip": 0.1}},
                   "bearings": {b: {"type": "linear", "node": n, "kxx": 5e6, "kyy": 6e6,
                                    "kxy": 1.3e5, "kyx": -1.3e5, "cxx": 300, "cyy": 300}
                                for b, n in (("b1", 1), ("b2", 5))},
                   "damping": {"alpha": 0, "beta": 0}, "g": 0}


def test_stability_thresholds():
    """campbell.stability_thresholds (docs/model.md s10; added after this
    file's first version, on its model above): an overhung gyroscopic rotor
    on anisotropic bearings with constant cross-coupled stiffness.  Its
    forward mode near 350 rad/s loses its damping once the speed separates
    the whirls and regains it as the gyroscopic effect stiffens it: here,
    each branch tracked by its nearest root along a 10 rad/s grid, every
    sign change of its zeta refined by bisection to 1e-13, against
    rotord's thresholds from a 100 rad/s sweep: the same count, onsets and
    speeds."""
    doc = rotor("run", "-", stdin=json.dumps(
        {"analysis": "campbell", "preset": "none", "model": THRESHOLD_MODEL,
         "sweep": {"from": 0, "to": 3000, "step": 100}}).encode())["campbell"]
    theirs = doc["stability_thresholds"]
    lin = Lin(THRESHOLD_MODEL)

    def roots(speed):
        lam, _ = lin.campbell(speed)
        return lam[np.argsort(lam.imag)][:8]

    grid = np.linspace(0, 3000, 301)
    branches = [[x] for x in roots(0.0)]
    for sp in grid[1:]:
        lam = roots(sp)
        for b in branches:
            b.append(lam[int(np.argmin(np.abs(lam - b[-1])))])
    mine = []
    for b in branches:
        z = zeta_of(np.array(b))
        for i in np.nonzero(np.sign(z[:-1]) * np.sign(z[1:]) < 0)[0]:
            lo, hi, ref = grid[i], grid[i + 1], b[i]
            zlo = z[i]
            while hi - lo > 1e-13 * hi:
                mid = 0.5 * (lo + hi)
                lam = roots(mid)
                lm = lam[int(np.argmin(np.abs(lam - ref)))]
                if np.sign(zeta_of(lm)) == np.sign(zlo):
                    lo, ref = mid, lm
                else:
                    hi = mid
            mine.append((0.5 * (lo + hi), zlo > 0, ref.imag))
    mine.sort()
    print("measured: thresholds rotord %s; here %s; largest difference %.1e" % (
        [("%.9f" % t["speed"], t["onset"]) for t in theirs],
        [("%.9f" % m[0], m[1]) for m in mine],
        max([abs(t["speed"] / m[0] - 1) for t, m in zip(theirs, mine)] or [math.inf])))
    check(len(mine) == 2 and len(theirs) == len(mine), (theirs, mine))
    for t, (sp, onset, f) in zip(theirs, mine):
        check(t["onset"] == onset and t["whirl"] == "forward" and t["refined"], (t, onset))
        check(abs(t["speed"] - sp) <= 1e-8 * sp and abs(t["freq"] - f) <= 1e-8 * f,
              ("threshold", t, sp, f))


def test_mutations_are_caught():
    """Every mutation of my implementation fails every check it targets."""
    missed = []
    for mut, targets in MUTATIONS.items():
        line = []
        for t in targets:
            worst, bad = run_check(t, (mut,))
            line.append("%s %d fails (worst %s)" % (t, len(bad), ", ".join(
                "%s %.1e" % kv for kv in sorted(worst.items()) if kv[1])))
            if not bad:
                missed.append((mut, t))
        print("mutation %-18s %s" % (mut, "; ".join(line)))
    check(not missed, "mutations not caught: %s" % missed)


def main():
    t0 = time.time()
    try:
        cases()
    except Exception:
        traceback.print_exc(file=sys.stdout)
        print("FAIL build_cases")
        print("0 passed, 1 failed")
        return 1
    print("%d random models, %d rotord runs in %.1f s" % (
        len(CASES), sum(len(c["req"]) for c in CASES), time.time() - t0))
    return run_tests([test_own_element_matrices, test_generator_covers_the_features,
                      test_campbell_damped_roots, test_unbalance_response,
                      test_unbalance_whirl_index_sense, test_frequency_response_at_rest,
                      test_frequency_response_spinning, test_static_deflection_and_bearing_loads,
                      test_model_summary, test_stability_thresholds,
                      test_mutations_are_caught], only=sys.argv[1:])


if __name__ == "__main__":
    sys.exit(main())
