"""An independent implementation of the NONLINEAR time-domain model, in
numpy/scipy, written from docs/model.md alone (no code shared with core/):
rotord's response time histories (build/rotor run) must be the solution of
the equations docs/model.md writes down.

What is implemented here (docs/model.md section in brackets):
  * Rayleigh beam elements integrated from the Hermite cubics by a 4-point
    Gauss rule (s2), the gyroscopic matrix G = rho I_p int(Ntx' Nty - Nty' Ntx)
    checked against the matrix printed in s2, rigid disks (m, I_d, I_p);
    DOF order [x, y, thx, thy] per node, then (x, y) per outer ring (s1).
  * Rayleigh damping C = alpha M + beta K over the shaft DOF, from the two
    lowest distinct natural frequencies with each ball bearing replaced by
    k_iso = trace/2 of its static tangent (s3), plus the ring dampers c_b.
  * Hertzian ball bearings with clearance delta0 and the rotating cage
    w_c = W r_i / (R_o + r_i), force -F_b on the node and +F_b on the ring;
    rings of mass m_b on k_b, c_b to ground (s4).
  * Rub at the disks: F_n = k_o (r - delta), friction -mu F_n against the
    surface velocity, stator at the disk's static position (s5).
  * Static equilibrium by Newton (balls at their t = 0 angles, s6).
  * Gravity on disks and rings; maneuver loads as the general moving-frame
    law (K_B, C_B, the -m a - m z_k (...) loads, the disks' -I_p w_s w_y -
    I_d a_x and +I_p w_s w_x - I_d a_y moments; z_k from the mid-point of
    the outer bearings), pitch/yaw/roll/custom (s7).
  * Unbalance m e W^2 (cos(Wt + phi), sin(Wt + phi)) switched on at t = 0 (s8).
  * The run starts at t = 0 from the static equilibrium at zero velocity
    (s9); integrated here by scipy's DOP853 (rtol 1e-10, atol 1e-15 m)
    instead of rotord's Newmark.
  * The operating point of the linear analyses (s6, linearisation
    "loaded"): the static equilibrium under gravity and the maneuver's
    steady loads at speed, and the roots of the system linearised there.
  * Several shafts (s12), for one test: DOF shaft after shaft in name
    order, each at its signed speed ratio (gyroscopics, unbalance, cage,
    friction sign, maneuver moments), linear bearings with cross-coupled k
    and c (out of beta K, k_iso = trace/2 in s3), Hertz inter-shaft
    bearings with the cage (w_A r_i + w_B R_o)/(r_i + R_o).

The comparison: the x, y of disk1, disk2, bearing1, bearing2 and both rings
(more nodes for two shafts)
at every step of the first revolutions, against rotord at steps_per_rev
N and 2N; the error measure is max |diff| over all samples divided by the
largest displacement from the static position. Newmark (average
acceleration) is second order, so when the two models are the same
equations, err(N) / err(2N) is close to 4 and err(2N) is small; a wrong
term gives an error that does not shrink with the step (ratio about 1).
Each test checks both, so a tolerance cannot hide a modelling difference.

MUTATION CHECKS. ROTOR_NL_MUTATE=<name> puts that error into THIS
implementation (rotord is untouched); the tests named must then fail, and
did when this file was written, every time with a difference that does not
shrink with the step (ratio 1.00). Relative difference at 2048 steps/rev:
  gyro       sign of Omega G                   all 8 dynamic tests; (a) 8.3e-2, (b) 3.7e-1
  cage       cage at shaft speed, not w_c      all 8; (a) 2.8e-3, (b) 2.3e-3
  cagesign   cage turning backward             all 8; (a) 3.0e-3
  clearance  delta0 = 0 in the dynamics        all 8; (a) 7.3e-2, clearance test 5.6e-1
  damping    beta K dropped                    all 8; (a) 1.0e-2
  unbphase   cos/sin of the unbalance swapped  all 8; (a) 1.17
  friction   friction sign                     every rub test: (b) 8.4e-2, roll 7.2e-2, yaw 6.5e-2,
                                               counter-rotating 3.9e-1, two shafts 3.1e-2
  moment     maneuver disk moments' sign       (b) 3.7e-1, yaw 2.9e-1, custom 9.7e-1,
                                               counter-rotating 5.0e-1, two shafts 9.7e-2
                                               (roll has none: passes, as it should)
  mforce     the -m a load's sign              (b) 7.3e-1, roll 1.3, yaw 1.0, custom 1.4, counter 1.2
  coriolis   sign of C_B                       roll 1.8e-3, custom 9.9e-2
  KB         sign of K_B                       custom 2.4e-3
  zload      z_k lever-arm loads dropped       custom 4.1e-1
  Idalpha    -I_d alpha moments dropped        custom 4.6e-2
  stator     stator "rest" read as the axis    (b) 8.4e-1, roll, yaw
  intercage  inter-shaft cage rule swapped     two shafts 2.3e-3
  kxy        linear bearing's kxy/kyx swapped  two shafts (already its static state differs)
The unmutated differences are 1.4e-6 .. 2.0e-5 at 2048 steps/rev, falling
fourfold per halving of the step (ratios 3.95 .. 4.04).
(e), the linearisation about the operating point under four maneuvers (no
time integration: rotord's operating point and Campbell roots against the
loaded static solve and eigenvalues here, 9e-15 and 7e-13 unmutated),
fails under KB (roots 5.8e-4), moment (positions 0.21), mforce (0.56),
zload (0.09), coriolis (roots 3.0e-2), Idalpha (positions 7.5e-3), gyro
(roots 3.0e-2) and damping (roots 2.7e-2).

Needs numpy and scipy: the e2e runner's python3 may not have them, so this
re-runs itself under Debian's /usr/bin/python3, or says SKIP loudly."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fake"))
from harness import check, need_modules, rotor_json as rotor, run as run_tests  # noqa: E402

need_modules(__file__, "numpy", "scipy.integrate")
import numpy as np  # noqa: E402
import scipy.integrate  # noqa: E402

import json  # noqa: E402
import time  # noqa: E402

MUTATE = os.environ.get("ROTOR_NL_MUTATE", "")
NODES = ["disk1", "disk2", "bearing1", "bearing2", "ring1", "ring2"]




# ---------------------------------------------------------------- elements

GAUSS_X, GAUSS_W = np.polynomial.legendre.leggauss(4)


def hermite(xi, l):
    """N, N', N'' (derivatives in z) of the four Hermite cubics at xi = z/l."""
    N = np.array([1 - 3 * xi ** 2 + 2 * xi ** 3, l * (xi - 2 * xi ** 2 + xi ** 3),
                  3 * xi ** 2 - 2 * xi ** 3, l * (-xi ** 2 + xi ** 3)])
    dN = np.array([-6 * xi + 6 * xi ** 2, l * (1 - 4 * xi + 3 * xi ** 2),
                   6 * xi - 6 * xi ** 2, l * (-2 * xi + 3 * xi ** 2)]) / l
    d2N = np.array([-6 + 12 * xi, l * (-4 + 6 * xi), 6 - 12 * xi, l * (-2 + 6 * xi)]) / l ** 2
    return N, dN, d2N


def rows(N):
    """The x and y interpolation rows over [xa ya thxa thya xb yb thxb thyb]:
    x = N1 xa + N2 thya + N3 xb + N4 thyb, y = N1 ya - N2 thxa + N3 yb - N4 thxb."""
    nx = np.array([N[0], 0, 0, N[1], N[2], 0, 0, N[3]])
    ny = np.array([0, N[0], -N[1], 0, 0, N[2], -N[3], 0])
    return nx, ny


def element(E, rho, R, r, l):
    """(M, K, G) of one Rayleigh element, by 4-point Gauss, G without Omega."""
    A = np.pi * (R * R - r * r)
    I = np.pi * (R ** 4 - r ** 4) / 4
    Ip = 2 * I
    M, K, G = (np.zeros((8, 8)) for _ in range(3))
    for gx, gw in zip(GAUSS_X, GAUSS_W):
        xi = (gx + 1) / 2
        w = gw * l / 2
        N, dN, d2N = hermite(xi, l)
        nx, ny = rows(N)
        dx, dy = rows(dN)
        ddx, ddy = rows(d2N)
        thy, thx = dx, -dy                  # thy = dx/dz, thx = -dy/dz
        M += w * (rho * A * (np.outer(nx, nx) + np.outer(ny, ny))
                  + rho * I * (np.outer(thx, thx) + np.outer(thy, thy)))
        K += w * E * I * (np.outer(ddx, ddx) + np.outer(ddy, ddy))
        G += w * rho * Ip * (np.outer(thx, thy) - np.outer(thy, thx))
    return M, K, G


def printed_G(rho, R, r, l):
    """docs/model.md s2's written-out element G (its factor rho pi (R^4-r^4)/(60 l))."""
    L2 = l * l
    P = np.array([[0, 36, -3 * l, 0, 0, -36, -3 * l, 0],
                  [-36, 0, 0, -3 * l, 36, 0, 0, -3 * l],
                  [3 * l, 0, 0, 4 * L2, -3 * l, 0, 0, -L2],
                  [0, 3 * l, -4 * L2, 0, 0, -3 * l, L2, 0],
                  [0, -36, 3 * l, 0, 0, 36, 3 * l, 0],
                  [36, 0, 0, 3 * l, -36, 0, 0, 3 * l],
                  [3 * l, 0, 0, -L2, -3 * l, 0, 0, 4 * L2],
                  [0, 3 * l, L2, 0, 0, -3 * l, -4 * L2, 0]])
    return rho * np.pi * (R ** 4 - r ** 4) / (60 * l) * P


# ---------------------------------------------------------------- the model

def maneuver_frame(attitude, G, g, v=200.0, sense=1, custom=None):
    """(omega, alpha, a) of the frame (docs/model.md s7's table)."""
    w = G * g / v
    if attitude == "pitch":
        om, a = np.array([-sense * w, 0, 0]), None
    elif attitude == "yaw":
        om, a = np.array([0, sense * w, 0]), None
    elif attitude == "roll":
        om = np.array([0, 0, sense * w])
        a = np.array([-2 * om[2] * v, 0, 0])            # the paper's eq. 25
    elif attitude == "custom":
        return (np.array(custom["omega"], float), np.array(custom["alpha"], float),
                np.array(custom["accel"], float))
    else:
        return np.zeros(3), np.zeros(3), np.zeros(3)
    if a is None:
        a = np.cross(om, [0, 0, v])                     # a = omega x V
    return om, np.zeros(3), a


class Rotor:
    def __init__(self, model, speed, rub=(), attitude="none", G=0.0, v=200.0, sense=1,
                 custom=None):
        self.model, self.W = model, float(speed)
        shafts = model["shafts"] if "shafts" in model else {"shaft": model["shaft"]}
        self.snames = sorted(shafts)
        self.base, self.zs, self.sratio, n = {}, {}, {}, 0
        for sn in self.snames:
            sh = shafts[sn]
            z0 = sh.get("z0", 0.0)
            self.base[sn] = n
            self.zs[sn] = np.concatenate([[z0], z0 + np.cumsum([e["L"] for e in sh["elements"]])])
            self.sratio[sn] = sh.get("speed_ratio", 1.0)
            n += 4 * (len(sh["elements"]) + 1)
        self.ns = n                                   # shaft DOF
        self.bnames = sorted(model["bearings"])
        bear = model["bearings"]
        only = self.snames[0]

        def at(sn, node):                             # DOF offset, z and ratio of a shaft node
            sn = sn or only
            return self.base[sn] + 4 * (node - 1), self.zs[sn][node - 1], self.sratio[sn]

        self.ringed = [b for b in self.bnames if bear[b].get("type", "ball") == "ball"
                       and "between" not in bear[b]]
        n = self.n = self.ns + 2 * len(self.ringed)
        M, K, Gm = (np.zeros((n, n)) for _ in range(3))
        for sn in self.snames:
            sh = shafts[sn]
            for e, el in enumerate(sh["elements"]):
                Me, Ke, Ge = element(el.get("E", sh["E"]), el.get("rho", sh["rho"]), el["R"],
                                     el.get("r", 0.0), el["L"])
                idx = np.arange(self.base[sn] + 4 * e, self.base[sn] + 4 * e + 8)
                M[np.ix_(idx, idx)] += Me
                K[np.ix_(idx, idx)] += Ke
                Gm[np.ix_(idx, idx)] += self.sratio[sn] * Ge
        self.dnames = sorted(model["disks"])
        self.disk, self.dz, self.dws = {}, {}, {}
        for d in self.dnames:
            dk = model["disks"][d]
            o, z, r = at(dk.get("shaft"), dk["node"])
            self.disk[d], self.dz[d], self.dws[d] = o, z, r * self.W
            M[o, o] += dk["m"]
            M[o + 1, o + 1] += dk["m"]
            M[o + 2, o + 2] += dk["Id"]
            M[o + 3, o + 3] += dk["Id"]
            Gm[o + 2, o + 3] += r * dk["Ip"]
            Gm[o + 3, o + 2] -= r * dk["Ip"]
        # bearings: ball ones are connections (a, b) = (inner race, ring or
        # outer race); linear ones go into K_lin and C_lin (not into beta K)
        self.bnode, self.bring, self.bkey, wc, bp = [], [], [], [], []
        self.ballname = {}
        Kr, Cr, Klin, Kiso = (np.zeros((n, n)) for _ in range(4))
        zground = []
        for b in self.bnames:
            bb = bear[b]
            if "between" in bb:
                (oa, za, ra), (ob, zb, rb) = [at(e["shaft"], e["node"]) for e in bb["between"]]
            else:
                oa, za, ra = at(bb.get("shaft"), bb["node"])
                zground.append(za)
            if bb.get("type", "ball") == "linear":
                k = np.array([[bb["kxx"], bb.get("kxy", 0.0)], [bb.get("kyx", 0.0), bb["kyy"]]])
                if MUTATE == "kxy":
                    k = k.T
                c = np.array([[bb["cxx"], bb.get("cxy", 0.0)], [bb.get("cyx", 0.0), bb["cyy"]]])
                ends = [oa] if "between" not in bb else [oa, ob]
                sg = [1.0] if "between" not in bb else [1.0, -1.0]
                for e1, s1 in zip(ends, sg):
                    for e2, s2 in zip(ends, sg):
                        Klin[e1:e1 + 2, e2:e2 + 2] += s1 * s2 * k
                        Kiso[e1:e1 + 2, e2:e2 + 2] += s1 * s2 * 0.5 * np.trace(k) * np.eye(2)
                        Cr[e1:e1 + 2, e2:e2 + 2] += s1 * s2 * c
                self.ballname[b] = oa
                continue
            bp.append(bb)
            self.bnode.append(oa)
            self.ballname[b] = oa
            if "between" in bb:
                self.bring.append(ob)
                if MUTATE == "intercage":                 # the swapped rule
                    ra, rb = rb, ra
                wc.append(self.W * (ra * bb["r_i"] + rb * bb["R_o"]) / (bb["r_i"] + bb["R_o"]))
                self.bkey.append(None)
            else:
                ro = self.ns + 2 * self.ringed.index(b)
                self.bring.append(ro)
                wc.append(ra * self.W * bb["r_i"] / (bb["R_o"] + bb["r_i"]))
                self.bkey.append(b)
                for k in (0, 1):
                    M[ro + k, ro + k] += bb["ring"]["m"]
                    Kr[ro + k, ro + k] += bb["ring"]["k"]
                    Cr[ro + k, ro + k] += bb["ring"]["c"]
        self.M, self.Kshaft, self.Kr, self.Cr, self.Gm = M, K, Kr + Klin, Cr, Gm
        self.Kring, self.Kiso_lin = Kr, Kiso
        if MUTATE == "gyro":
            self.Gm = -Gm
        self.Nb = np.array([b["Nb"] for b in bp], int)
        self.Kb = np.array([b["Kb"] for b in bp])
        self.d0 = np.array([b["delta0"] for b in bp])
        self.wc = np.array(wc)
        # gravity (disks and rings, y), model g
        g = model["g"]
        self.g = g
        fg = np.zeros(n)
        for d in self.dnames:
            fg[self.disk[d] + 1] -= model["disks"][d]["m"] * g
        for b in self.ringed:
            fg[self.ns + 2 * self.ringed.index(b) + 1] -= bear[b]["ring"]["m"] * g
        if model.get("shaft_gravity"):
            # the consistent load -g M_T e_y of the shafts (translational mass only)
            ey = np.zeros(n)
            ey[1:self.ns:4] = 1.0
            Mt = np.zeros((n, n))
            for sn in self.snames:
                sh = shafts[sn]
                for e, el in enumerate(sh["elements"]):
                    idx = np.arange(self.base[sn] + 4 * e, self.base[sn] + 4 * e + 8)
                    Mt[np.ix_(idx, idx)] += self._mt(el.get("rho", sh["rho"]), el["R"], el.get("r", 0.0),
                                                     el["L"])
            fg -= g * Mt @ ey
        self.fg = fg
        self.static()
        self.rayleigh()
        # rub
        self.rub = []
        for d in sorted(rub):
            rb = model["disks"][d]["rub"]
            st = rb.get("stator", "rest")
            o = self.disk[d]
            if st == "rest" and MUTATE != "stator":
                c = self.x0[[o, o + 1]].copy()
            elif st in ("rest", "axis"):
                c = np.zeros(2)
            else:
                c = np.array([st["x"], st["y"]])
            sigma = np.sign(self.dws[d])
            if MUTATE == "friction":
                sigma = -sigma
            self.rub.append((o, c, rb["k_o"], rb["delta"], rb.get("mu", 0.0) * sigma))
        # maneuver
        om, al, a = maneuver_frame(attitude, G, g, v, sense, custom)
        self.om, self.al, self.a = om, al, a
        KB, CB, fm = np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
        zmid = 0.5 * (min(zground) + max(zground))
        lumped = [(self.disk[d], model["disks"][d]["m"], self.dz[d] - zmid) for d in self.dnames]
        for b in self.ringed:
            lumped.append((self.ns + 2 * self.ringed.index(b), bear[b]["ring"]["m"],
                           at(bear[b].get("shaft"), bear[b]["node"])[1] - zmid))
        wx, wy, wz = om
        ax, ay, az = al
        for o, m, zk in lumped:
            i = [o, o + 1]
            KB[np.ix_(i, i)] += m * np.array([[-(wy ** 2 + wz ** 2), wx * wy - az],
                                              [wx * wy + az, -(wx ** 2 + wz ** 2)]])
            CB[np.ix_(i, i)] += np.array([[0, -2 * m * wz], [2 * m * wz, 0]])
            sa = -1.0 if MUTATE == "mforce" else 1.0
            lever = 0.0 if MUTATE == "zload" else 1.0
            # -m a_x - m z_k (wx wz + alpha_y), -m a_y - m z_k (wy wz - alpha_x)
            fm[o] += -sa * m * a[0] - lever * m * zk * (wx * wz + ay)
            fm[o + 1] += -sa * m * a[1] - lever * m * zk * (wy * wz - ax)
        for d in self.dnames:
            dk = model["disks"][d]
            o = self.disk[d]
            ws = self.dws[d]
            s = -1.0 if MUTATE == "moment" else 1.0
            ida = 0.0 if MUTATE == "Idalpha" else 1.0
            fm[o + 2] += s * (-dk["Ip"] * ws * wy) - ida * dk["Id"] * al[0]
            fm[o + 3] += s * (+dk["Ip"] * ws * wx) - ida * dk["Id"] * al[1]
        if MUTATE == "coriolis":
            CB = -CB
        if MUTATE == "KB":
            KB = -KB
        self.KB, self.CB, self.fm = KB, CB, fm
        # unbalance, each disk at its own shaft's signed speed
        self.unb = [(self.disk[d], model["disks"][d]["m"] * model["disks"][d].get("e", 0.0),
                     model["disks"][d].get("phase", 0.0), self.dws[d]) for d in self.dnames]

    @staticmethod
    def _mt(rho, R, r, l):
        A = np.pi * (R * R - r * r)
        Mt = np.zeros((8, 8))
        for gx, gw in zip(GAUSS_X, GAUSS_W):
            xi = (gx + 1) / 2
            N, _, _ = hermite(xi, l)
            nx, ny = rows(N)
            Mt += gw * l / 2 * rho * A * (np.outer(nx, nx) + np.outer(ny, ny))
        return Mt

    # ---- ball bearings
    def balls(self, i, dx, dy, cage, d0=None):
        """F_b (force on the ring, -F_b on the node) and its 2x2 tangent."""
        th = cage + 2 * np.pi * np.arange(self.Nb[i]) / self.Nb[i]
        c, s = np.cos(th), np.sin(th)
        d = dx * c + dy * s - (self.d0[i] if d0 is None else d0)
        dp = np.where(d > 0, d, 0.0)
        f = self.Kb[i] * dp ** 1.5
        k = 1.5 * self.Kb[i] * np.sqrt(dp)
        return (np.array([f @ c, f @ s]),
                np.array([[k @ (c * c), k @ (c * s)], [k @ (c * s), k @ (s * s)]]))

    def conn_static(self, q):
        f = np.zeros(self.n)
        J = np.zeros((self.n, self.n))
        for i in range(len(self.bnode)):
            o, ro = self.bnode[i], self.bring[i]
            Fb, T = self.balls(i, q[o] - q[ro], q[o + 1] - q[ro + 1], 0.0)
            f[[o, o + 1]] -= Fb
            f[[ro, ro + 1]] += Fb
            idx = [o, o + 1, ro, ro + 1]
            J[np.ix_(idx, idx)] -= np.block([[T, -T], [-T, T]])
        return f, J

    def static(self):
        """K x + f_b(x) = f_g: Newton from the solution with 1e7 N/m springs."""
        K = self.Kshaft + self.Kr
        Ks = K.copy()
        for i in range(len(self.bnode)):
            o, ro = self.bnode[i], self.bring[i]
            for k in (0, 1):
                idx = [o + k, ro + k]
                Ks[np.ix_(idx, idx)] += 1e7 * np.array([[1, -1], [-1, 1]])
        x = np.linalg.solve(Ks, self.fg)
        W = -self.fg.sum()
        for it in range(100):
            fc, J = self.conn_static(x)
            res = K @ x - fc - self.fg
            if np.max(np.abs(res)) < 1e-11 * W:
                break
            dx = np.linalg.solve(K - J, -res)
            t = 1.0
            for _ in range(40):
                fc2, _ = self.conn_static(x + t * dx)
                if np.max(np.abs(K @ (x + t * dx) - fc2 - self.fg)) < np.max(np.abs(res)):
                    break
                t /= 2
            x = x + t * dx
        else:
            raise AssertionError("static Newton did not converge")
        self.x0 = x

    def rayleigh(self):
        """alpha, beta from the two lowest distinct frequencies, each bearing's
        tangent at rest replaced by k_iso = trace/2 (docs/model.md s3)."""
        K = self.Kshaft + self.Kring + self.Kiso_lin
        for i in range(len(self.bnode)):
            o, ro = self.bnode[i], self.bring[i]
            _, T = self.balls(i, self.x0[o] - self.x0[ro], self.x0[o + 1] - self.x0[ro + 1], 0.0)
            kiso = 0.5 * np.trace(T)
            for k in (0, 1):
                idx = [o + k, ro + k]
                K[np.ix_(idx, idx)] += kiso * np.array([[1, -1], [-1, 1]])
        L = np.linalg.cholesky(self.M)
        Li = np.linalg.inv(L)
        w = np.sqrt(np.clip(np.linalg.eigvalsh(Li @ K @ Li.T), 0, None))
        dist = []
        for x in w:
            if x < 1e-3:
                continue
            if not dist or abs(x - dist[-1]) > 1e-6 * x:
                dist.append(x)
        self.freqs = np.array(dist)
        z1 = z2 = None
        dmp = self.model.get("damping", {})
        if "alpha" in dmp:
            al, be = dmp["alpha"], dmp["beta"]
        else:
            z1, z2 = dmp.get("zeta1", 0.02), dmp.get("zeta2", 0.02)
            w1, w2 = dist[0], dist[1]
            al = 2 * w1 * w2 * (z1 * w2 - z2 * w1) / (w2 ** 2 - w1 ** 2)
            be = 2 * (z2 * w2 - z1 * w1) / (w2 ** 2 - w1 ** 2)
        self.alpha, self.beta = al, be
        ns = self.ns
        C = np.zeros((self.n, self.n))
        C[:ns, :ns] = al * self.M[:ns, :ns] + (0.0 if MUTATE == "damping" else be) * self.Kshaft[:ns, :ns]
        self.C = C + self.Cr

    # ---- the equations of motion
    def prepare(self):
        self.Minv = np.linalg.inv(self.M)
        self.A_K = self.Minv @ (self.Kshaft + self.Kr + self.KB)
        self.A_C = self.Minv @ (self.C + self.W * self.Gm + self.CB)
        cage = self.wc.copy()
        if MUTATE == "cage":
            cage = self.wc * (self.model["bearings"]["bearing1"]["R_o"] +
                              self.model["bearings"]["bearing1"]["r_i"]) / self.model["bearings"]["bearing1"]["r_i"]
        if MUTATE == "cagesign":
            cage = -cage
        self.cage = cage
        self.dyn_d0 = np.zeros_like(self.d0) if MUTATE == "clearance" else self.d0
        self.fconst = self.fg + self.fm
        self.A_lin = np.hstack([self.A_K, self.A_C])
        self.ball0 = [2 * np.pi * np.arange(nb) / nb for nb in self.Nb]

    def rhs(self, t, y):
        n = self.n
        f = self.fconst.copy()                      # gravity and maneuver loads
        for o, me, ph, ws in self.unb:              # unbalance, eq. 28
            if me:
                F = me * ws * ws
                c, s = np.cos(ws * t + ph), np.sin(ws * t + ph)
                if MUTATE == "unbphase":
                    c, s = s, c
                f[o] += F * c
                f[o + 1] += F * s
        for i, (o, ro) in enumerate(zip(self.bnode, self.bring)):   # balls, s4
            th = self.cage[i] * t + self.ball0[i]
            c, s = np.cos(th), np.sin(th)
            d = (y[o] - y[ro]) * c + (y[o + 1] - y[ro + 1]) * s - self.dyn_d0[i]
            d = d[d > 0], c[d > 0], s[d > 0]
            fj = self.Kb[i] * d[0] * np.sqrt(d[0])
            Fx, Fy = fj @ d[1], fj @ d[2]
            f[o] -= Fx
            f[o + 1] -= Fy
            f[ro] += Fx
            f[ro + 1] += Fy
        for o, c, ko, dl, smu in self.rub:          # rub, s5
            ex, ey = y[o] - c[0], y[o + 1] - c[1]
            r = np.hypot(ex, ey)
            if r > dl:
                Fn = ko * (r - dl)
                f[o] -= (Fn / r) * (ex - smu * ey)
                f[o + 1] -= (Fn / r) * (smu * ex + ey)
        out = np.empty(2 * n)
        out[:n] = y[n:]
        out[n:] = self.Minv @ f - self.A_lin @ y
        return out

    def integrate(self, t_eval):
        """DOP853 from the static equilibrium at rest, sampled at t_eval."""
        self.prepare()
        y0 = np.concatenate([self.x0, np.zeros(self.n)])
        atol = np.concatenate([np.full(self.n, 1e-15), np.full(self.n, 1e-15 * self.W)])
        sol = scipy.integrate.solve_ivp(self.rhs, (0.0, t_eval[-1]), y0, method="DOP853",
                                        t_eval=t_eval, rtol=1e-10, atol=atol)
        check(sol.success, sol.message)
        self.nfev = sol.nfev
        return sol.y[:self.n]

    def contacts(self, t, Y):
        """What the nonlinear terms did on the samples: each rub's contact
        fraction, each bearing's fewest and most balls in contact."""
        rubs = [float(np.mean(np.hypot(Y[o] - c[0], Y[o + 1] - c[1]) > dl))
                for o, c, ko, dl, smu in self.rub]
        balls = []
        for i, (o, ro) in enumerate(zip(self.bnode, self.bring)):
            th = np.outer(self.cage[i] * t, np.ones(self.Nb[i])) + self.ball0[i]
            d = (Y[o] - Y[ro])[:, None] * np.cos(th) + (Y[o + 1] - Y[ro + 1])[:, None] * np.sin(th) \
                - self.d0[i]
            k = np.sum(d > 0, axis=1)
            balls.append((int(k.min()), int(k.max())))
        return rubs, balls

    def node_xy(self, name):
        """(x index, y index) of a result node name (docs/api.md "Node names")."""
        if name in self.disk:
            o = self.disk[name]
        elif name.endswith(".ring") or name.startswith("ring"):
            b = name[:-5] if name.endswith(".ring") else "bearing" + name[4:]
            o = self.ns + 2 * self.ringed.index(b)
        elif "node" in name:
            sn, _, nd = name.rpartition(".")
            o = self.base[sn or self.snames[0]] + 4 * (int(nd[4:]) - 1)
        else:
            o = self.ballname[name]
        return o, o + 1


# ---------------------------------------------------------------- comparison

def merge(a, b):
    """JSON Merge Patch (RFC 7386), as the request's `model` is applied."""
    if not isinstance(b, dict):
        return b
    out = dict(a) if isinstance(a, dict) else {}
    for k, v in b.items():
        if v is None:
            out.pop(k, None)
        else:
            out[k] = merge(out.get(k), v)
    return out


def rotord_run(req, spr, revs, nodes=NODES):
    r = dict(req, analysis="response",
             solver=dict(steps_per_rev=spr, transient_revs=0, record_revs=max(8, revs)),
             output={"nodes": nodes, "max_points": 1000000})
    doc = rotor("run", "-", stdin=json.dumps(r).encode())
    n = revs * spr
    out = {o["node"]: (np.array(o["t"][:n]), np.array(o["x"][:n]), np.array(o["y"][:n]))
           for o in doc["orbit"]}
    return doc, out


def independent(req):
    if req.get("preset") == "none":
        model = req["model"]
    else:
        model = merge(rotor("preset", req.get("preset", "paper")), req.get("model", {}))
    man = req.get("maneuver", {})
    return Rotor(model, req["speed"], rub=[d for d, on in req.get("rub", {}).items() if on],
                 attitude=req.get("attitude", "none"), G=req.get("G", 0.0), v=man.get("v", 200.0),
                 sense=man.get("sense", 1), custom=man.get("custom"))


def compare(req, revs, sprs=(1024, 2048), label="", nodes=NODES):
    """rotord at each steps_per_rev against the independent solution over the
    first `revs` revolutions. The error measure: max |x, y difference| over
    all samples of disk1, disk2, bearing1, bearing2, ring1, ring2, over the
    largest displacement of any of them from its static position."""
    t0 = time.time()
    rot = independent(req)
    runs = [rotord_run(req, s, revs, nodes) for s in sprs]
    doc = runs[-1][0]
    # rotord's static state and Rayleigh coefficients are the ones built here
    st = doc["model"]["static"]
    for key in st:
        ix, iy = rot.node_xy(key)
        check(abs(st[key]["x"] - rot.x0[ix]) < 1e-13 and abs(st[key]["y"] - rot.x0[iy]) < 1e-13,
              ("static", key, st[key], rot.x0[ix], rot.x0[iy]))
    ra = doc["model"]["rayleigh"]
    check(abs(ra["alpha"] / rot.alpha - 1) < 1e-9 and abs(ra["beta"] / rot.beta - 1) < 1e-9,
          ("rayleigh", ra, rot.alpha, rot.beta))
    t_fine = runs[-1][1]["disk1"][0]
    dt = 2 * np.pi / (req["speed"] * sprs[-1])
    check(t_fine[0] == 0.0 and abs(t_fine[1] - dt) < 1e-12 * dt, ("sample times", t_fine[:2], dt))
    Y = rot.integrate(t_fine)
    # the run starts from the static equilibrium, at rest
    for name in nodes:
        ix, iy = rot.node_xy(name)
        _, x, y = runs[-1][1][name]
        check(abs(x[0] - rot.x0[ix]) < 1e-13 and abs(y[0] - rot.x0[iy]) < 1e-13, ("t = 0", name))
    errs = []
    for (d, out), spr in zip(runs, sprs):
        k = sprs[-1] // spr
        worst, scale = 0.0, 0.0
        for name in nodes:
            ix, iy = rot.node_xy(name)
            t, x, y = out[name]
            check(np.allclose(t, t_fine[::k], rtol=1e-12, atol=0), ("times", name, spr))
            mx, my = Y[ix, ::k], Y[iy, ::k]
            scale = max(scale, np.max(np.abs(mx - rot.x0[ix])), np.max(np.abs(my - rot.x0[iy])))
            worst = max(worst, np.max(np.abs(x - mx)), np.max(np.abs(y - my)))
        errs.append(worst / scale)
    rubs, balls = rot.contacts(t_fine, Y)
    print("%s: %d revs at %g rad/s, largest motion %.1f um; rub contact %s, balls in contact %s; "
          "rotord vs independent at steps_per_rev %s: %s, successive ratios %s (%.1f s, %d evaluations)"
          % (label, revs, req["speed"], 1e6 * scale, [round(r, 3) for r in rubs], balls, list(sprs),
             ", ".join("%.2e" % e for e in errs),
             ", ".join("%.2f" % (errs[i] / errs[i + 1]) for i in range(len(errs) - 1)),
             time.time() - t0, rot.nfev))
    return errs, rot, rubs, balls


def second_order(errs, tol):
    """rotord's difference is Newmark's error: it falls fourfold per halving
    of the step (second order) and is below tol at the finest step. A term
    that differs gives a difference that does not shrink (ratio ~1)."""
    for i in range(len(errs) - 1):
        check(3.5 < errs[i] / errs[i + 1] < 4.5,
              ("not second order in the step: the two models differ", errs))
    check(errs[-1] < tol, ("error at the finest step", errs[-1], tol))


# ---------------------------------------------------------------- tests

def test_elements_static_damping():
    """G as printed in s2; the static equilibrium and alpha, beta of s3, s6."""
    for l in (0.18, 0.08):
        _, _, G = element(207e9, 7850.0, 0.025, 0.0, l)
        P = printed_G(7850.0, 0.025, 0.0, l)
        check(np.max(np.abs(G - P)) < 1e-12 * np.max(np.abs(P)), "G differs from s2's")
    rot = independent({"speed": 1500.0})
    doc = rotor("run", "-", stdin=json.dumps({"analysis": "campbell", "sweep": {"values": [0]}}).encode())
    nf = np.array(doc["model"]["natural_frequencies"][:8])
    rel = np.max(np.abs(nf - rot.freqs[:8]) / nf)
    print("natural frequencies (k_iso bearings) %s rad/s, rotord's to %.1e; alpha %.6g, beta %.6g; "
          "disk1 at rest (%.4g, %.6g) m" % (np.round(rot.freqs[:6], 2), rel, rot.alpha, rot.beta,
                                           rot.x0[4], rot.x0[5]))
    check(rel < 1e-9, rel)


def test_a_ball_bearings_1500():
    """(a) Hertz balls, clearance and cage, rings, gyroscopics, Rayleigh
    damping, gravity, unbalance: no rub, no maneuver."""
    errs, rot, rubs, balls = compare({"speed": 1500.0}, 3, label="(a) ball bearings")
    check(all(lo < hi for lo, hi in balls), ("balls never enter or leave contact", balls))
    second_order(errs, 1e-5)


def test_b_paper_pitch_rub_2400():
    """(b) the paper's case: pitch G = 5, rub on both disks, 2400 rad/s; also
    at the default 256 and 512 steps per revolution."""
    req = {"speed": 2400.0, "attitude": "pitch", "G": 5.0, "rub": {"disk1": True, "disk2": True}}
    errs, rot, rubs, balls = compare(req, 3, sprs=(256, 512, 1024, 2048), label="(b) pitch G=5 rub")
    check(all(0.05 < r < 0.95 for r in rubs), ("rub contact should open and close", rubs))
    second_order(errs, 1.5e-5)


def test_c_roll_rub():
    """(c) roll G = 5 with rub (the paper's eq. 25 load, Coriolis C_B, K_B)."""
    req = {"speed": 2400.0, "attitude": "roll", "G": 5.0, "rub": {"disk1": True, "disk2": True}}
    errs, rot, rubs, balls = compare(req, 2, label="(c) roll G=5 rub")
    check(all(r > 0.05 for r in rubs), ("no rub contact", rubs))
    second_order(errs, 1.5e-5)


def test_c_yaw_rub():
    """(c) yaw G = 5 with rub (F_x = -m G g, disk moments -I_p w_s w_y)."""
    req = {"speed": 2400.0, "attitude": "yaw", "G": 5.0, "rub": {"disk1": True, "disk2": True}}
    errs, rot, rubs, balls = compare(req, 2, label="(c) yaw G=5 rub")
    check(all(r > 0.05 for r in rubs), ("no rub contact", rubs))
    second_order(errs, 1.5e-5)


def test_d_custom_maneuver():
    """(d) the general moving-frame law: every omega, alpha and a component,
    so K_B's off-diagonal and alpha_z terms, C_B, the z_k lever-arm loads
    (disks at z = -/+0.08 m, rings at -/+0.26 m) and the -I_d alpha moments
    all act; values far above a real aircraft's so that each term shows."""
    req = {"speed": 1500.0, "attitude": "custom",
           "maneuver": {"custom": {"omega": [2.0, -1.5, 15.0], "alpha": [500.0, -400.0, 300.0],
                                   "accel": [3.0, -20.0, 0.0]}}}
    errs, rot, rubs, balls = compare(req, 2, label="(d) custom maneuver")
    second_order(errs, 3e-5)


def test_d_clearance_opens():
    """(d) a 30 um clearance: the balls all leave contact at times; with the
    shaft's own weight (shaft_gravity) and a phased unbalance on disk2."""
    req = {"speed": 1500.0, "model": {"shaft_gravity": True, "disks": {"disk2": {"phase": 1.0}},
                                      "bearings": {"bearing1": {"delta0": 3e-5},
                                                   "bearing2": {"delta0": 3e-5}}}}
    errs, rot, rubs, balls = compare(req, 2, label="(d) clearance 30 um")
    check(min(lo for lo, hi in balls) == 0, ("the clearance never opened", balls))
    second_order(errs, 1.5e-5)


def test_d_counter_rotating_friction_stators():
    """(d) the shaft turning backward (speed_ratio -1: signed cage,
    unbalance, gyroscopics, friction sign s12), mu = 0.1, stators at the
    axis (disk1) and at a given point (disk2), a push-over (pitch sense -1)
    at G = 10 with v = 150 m/s."""
    req = {"speed": 2000.0, "attitude": "pitch", "G": 10.0, "maneuver": {"sense": -1, "v": 150.0},
           "rub": {"disk1": True, "disk2": True},
           "model": {"shaft": {"speed_ratio": -1.0},
                     "disks": {"disk1": {"rub": {"mu": 0.1, "stator": "axis"}},
                               "disk2": {"rub": {"mu": 0.1, "stator": {"x": 1e-5, "y": -2e-5}}}}}}
    errs, rot, rubs, balls = compare(req, 2, label="(d) counter-rotating, mu 0.1, stators")
    check(all(r > 0.05 for r in rubs), ("no rub contact", rubs))
    second_order(errs, 1.5e-5)


def two_shaft_model(ratio):
    """The paper rotor as shaft `lp` plus a tube `hp` (z0 = 0.1 m, two
    elements) at `ratio`, on a cross-coupled linear bearing to ground at its
    node 1 and a Hertz inter-shaft bearing from lp node 3 (inner race) to
    hp node 3 (outer race); a rubbing disk3 on hp; the shafts' own weight."""
    p = rotor("preset", "paper")
    hp = {"E": 2.07e11, "rho": 7850.0, "z0": 0.10, "speed_ratio": ratio,
          "elements": [{"L": 0.08, "R": 0.045, "r": 0.035}, {"L": 0.08, "R": 0.045, "r": 0.035}]}
    disks = {k: dict(v, shaft="lp") for k, v in p["disks"].items()}
    disks["disk3"] = {"shaft": "hp", "node": 2, "m": 5.0, "Id": 0.01, "Ip": 0.02, "e": 2e-5, "phase": 0.5,
                      "rub": {"delta": 2e-5, "k_o": 3e7, "mu": 0.05, "stator": "rest"}}
    bear = {k: dict(v, shaft="lp") for k, v in p["bearings"].items()}
    bear["bearing3"] = {"type": "linear", "shaft": "hp", "node": 1, "kxx": 2e7, "kyy": 3e7,
                        "kxy": 1e6, "kyx": -1e6, "cxx": 300.0, "cyy": 400.0, "cxy": 20.0, "cyx": -10.0}
    bear["inter"] = {"type": "ball", "between": [{"shaft": "lp", "node": 3}, {"shaft": "hp", "node": 3}],
                     "Nb": 10, "Kb": 5e9, "delta0": 1e-6, "r_i": 0.03, "R_o": 0.05}
    return {"shafts": {"lp": dict(p["shaft"]), "hp": hp}, "disks": disks, "bearings": bear,
            "damping": {"zeta1": 0.02, "zeta2": 0.02}, "g": 10.0, "shaft_gravity": True}


def test_d_two_shafts_inter_shaft_ball_bearing():
    """(d) s12: a counter-rotating second shaft (ratio -1.3) joined by a Hertz
    inter-shaft bearing (cage (w_A r_i + w_B R_o)/(r_i + R_o), -F_b on the
    inner race, +F_b on the outer), a cross-coupled linear bearing to ground
    (out of beta K, into k_iso), rub friction and yaw moments at the disk's
    own spin, the DOF order of several shafts."""
    req = {"speed": 1500.0, "preset": "none", "model": two_shaft_model(-1.3), "rub": {"disk3": True},
           "attitude": "yaw", "G": 5.0}
    nodes = ["disk1", "disk2", "disk3", "bearing1", "inter", "bearing3", "hp.node3", "ring1", "ring2"]
    errs, rot, rubs, balls = compare(req, 2, label="(d) two shafts, inter-shaft balls", nodes=nodes)
    check(rubs[0] > 0.05 and balls[2][0] < balls[2][1], ("rub / inter-shaft balls idle", rubs, balls))
    second_order(errs, 3e-5)


def loaded_linearisation(rot):
    """The operating point (docs/model.md s6, linearisation "loaded"):
    (K + K_B) x + f_b(x) = f_g + f_a at the run speed by Newton from the rest
    state, then the roots of M q'' + (C + W G + C_B) q' + (K + K_B + the
    balls' tangent there) q = 0 with Im > 0, ascending."""
    K = rot.Kshaft + rot.Kr + rot.KB
    f = rot.fg + rot.fm
    x = rot.x0.copy()
    for it in range(100):
        fc, J = rot.conn_static(x)
        res = K @ x - fc - f
        if np.max(np.abs(res)) < 1e-11 * (-rot.fg.sum()):
            break
        x = x + np.linalg.solve(K - J, -res)
    else:
        raise AssertionError("loaded static Newton did not converge")
    _, J = rot.conn_static(x)
    n = rot.n
    Minv = np.linalg.inv(rot.M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ (K - J)
    A[n:, n:] = -Minv @ (rot.C + rot.W * rot.Gm + rot.CB)
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    lam = lam[-lam.real / np.abs(lam) <= 0.5]
    return x, lam[np.argsort(lam.imag)]


def test_e_loaded_linearisation():
    """(e) The Campbell diagram's operating point under a maneuver (pitch,
    yaw, roll, custom; G = 5 at 2000 rad/s): rotord's operating point
    (positions of every node, bearing loads) and its lowest eight roots
    (frequency, damping ratio) against the independent loaded static
    solve and eigenvalues (the tangents, K_B, C_B, the moments at the
    disks' spin)."""
    custom = {"omega": [2.0, -1.5, 15.0], "alpha": [500.0, -400.0, 300.0], "accel": [3.0, -20.0, 0.0]}
    worst_x = worst_f = worst_l = 0.0
    for att in ("pitch", "yaw", "roll", "custom"):
        req = {"speed": 2000.0, "attitude": att, "G": 5.0}
        if att == "custom":
            req["maneuver"] = {"custom": custom}
        rot = independent(req)
        x, lam = loaded_linearisation(rot)
        doc = rotor("run", "-", stdin=json.dumps(dict(req, analysis="campbell",
                                                      linearisation="loaded",
                                                      sweep={"values": [2000.0]})).encode())
        op = doc["campbell"]["operating_points"][0]
        scale = max(np.max(np.abs(x - rot.x0)), 1e-12)
        for key, v in op["static"].items():
            ix, iy = rot.node_xy(key)
            worst_x = max(worst_x, abs(v["x"] - x[ix]) / scale, abs(v["y"] - x[iy]) / scale)
        # the load on the shaft at the inner race: the balls' -F_b at the node
        fc, _ = rot.conn_static(x)
        W = -rot.fg.sum()
        for b, v in op["bearing_loads"].items():
            o = rot.ballname[b]
            worst_f = max(worst_f, abs(v["x"] - fc[o]) / W, abs(v["y"] - fc[o + 1]) / W)
        modes = doc["campbell"]["modes"]
        f = np.array([m["freq"][0] for m in modes[:8]])
        z = np.array([m["zeta"][0] for m in modes[:8]])
        check(np.all(np.diff(f) >= 0), f)
        want_f, want_z = lam.imag[:8], -lam.real[:8] / np.abs(lam[:8])
        worst_l = max(worst_l, np.max(np.abs(f - want_f) / want_f),
                      np.max(np.abs(z - want_z)))
    print("(e) loaded linearisation, G = 5 at 2000 rad/s (pitch, yaw, roll, custom): positions "
          "%.1e of the offset from rest, bearing loads %.1e of the weight, the eight lowest "
          "roots %.1e" % (worst_x, worst_f, worst_l))
    check(worst_x < 1e-8 and worst_f < 1e-9 and worst_l < 1e-8, (worst_x, worst_f, worst_l))


TESTS = (test_elements_static_damping, test_a_ball_bearings_1500, test_b_paper_pitch_rub_2400,
         test_c_roll_rub, test_c_yaw_rub, test_d_custom_maneuver, test_d_clearance_opens,
         test_d_counter_rotating_friction_stators, test_d_two_shafts_inter_shaft_ball_bearing,
         test_e_loaded_linearisation)


def main():
    if MUTATE:
        print("ROTOR_NL_MUTATE=%s: the independent model is deliberately wrong" % MUTATE)
    return run_tests(TESTS, only=sys.argv[1:])


if __name__ == "__main__":
    sys.exit(main())
