"""Compiled per-strand kernel: super-helix kinematics, energy, exact gradient and L-BFGS.

Super-helices (Bertails et al. 2006): the strand of length L is cut into N elements of length
l = L / N; in element k the Darboux vector Omega_k = (k1, k2, tau) (material components, 1/m)
is constant, so the material frame turns at a constant rate about a fixed axis and the
centreline is an exact helix.  With R_k the frame at the start of element k (R_0 the clamp
frame, columns d1, d2, d3) and ^ the hat map:

    R_{k+1} = R_k Exp(l Omega_k^)                    (Rodrigues)
    x_{k+1} = x_k + R_k h(Omega_k),   h = A(Omega) e3,   A = int_0^l Exp(s Omega^) ds
            A = l I + c1 Omega^ + c2 Omega^2,  c1 = (1 - cos wl) / w^2,  c2 = (wl - sin wl) / w^3

The clamp and inextensibility hold by construction.  Energy (joules):

    E = sum_k l/2 (Omega_k - Omega0_k)^T K (Omega_k - Omega0_k)    K = diag(EI1, EI2, GJ)
        - sum_j m_j g . x_j                                          gravity, lumped at the nodes
        + sum_j kp/2 max(0, H_j(x_j) - phi(x_j))^2                   head hull (signed distance)
        + sum_j sum_sph kp/2 max(0, r - |x_j - c|)^2                 spheres
        + ka/2 max(0, |x_a - c_a| - r_a)^2                           a tie holding node a

with H_j the hull node j meets: h_j = ``hull[j]``, the strand's layer offset ramped up from the
root, or, with a volume envelope, that layer of the envelope at the node's place (``hull_at``;
``hull[0]``, at the clamped root that never meets the hull, holds the unramped layer offset).

The gradient is one O(N) backward sweep (the discrete moment balance): with F_j the force on node
j, Fs the sum of the forces beyond element k and M their moment about x_{k+1},

    dE/dOmega_k = l K (Omega_k - Omega0_k) - dh_k^T R_k^T Fs - A_k R_{k+1}^T M

because a change dOmega moves x_{k+1} by R_k dh dOmega and turns everything beyond it by the
spatial rotation vector R_{k+1} A_k^T dOmega (A^T = l J_r(l Omega), the right Jacobian).

Everything here works on one strand with preallocated arrays; ``solve_batch`` runs strands in
parallel (numba prange).  Units: SI throughout.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit, prange

SERIES_THETA = 0.05  # below this turning angle per element the coefficients use Taylor series
PRECOND_REFRESH = 15  # iterations between preconditioner refreshes when contacts change
#: A penalty whose stiffness along its push exceeds the chain preconditioner's by this factor
#: enters the preconditioner exactly (``contact_precond``); softer ones change its spectrum by
#: less than (1 + this), and cost more than they save.
STIFF_CONTACT = 1.0
#: Width (m) over which a volume envelope's hull blends into the ramped hull (``hull_at``).
HULL_BLEND_M = 1e-3


@njit(cache=True, inline="always")
def _coeffs(om0, om1, om2, l):
    """Return (s1, s2, c1, c2, dc1, dc2): Exp = I + s1 W + s2 W^2, A = l I + c1 W + c2 W^2,
    dc1 = c1'(w) / w, dc2 = c2'(w) / w."""
    w2 = om0 * om0 + om1 * om1 + om2 * om2
    w = math.sqrt(w2)
    th = w * l
    if th < SERIES_THETA:
        t2 = th * th
        t4 = t2 * t2
        l2 = l * l
        s1 = l * (1.0 - t2 / 6.0 + t4 / 120.0)
        s2 = l2 * (0.5 - t2 / 24.0 + t4 / 720.0)
        c2 = l2 * l * (1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0)
        dc1 = l2 * l2 * (-1.0 / 12.0 + t2 / 180.0 - t4 / 6720.0)
        dc2 = l2 * l2 * l * (-1.0 / 60.0 + t2 / 1260.0 - t4 / 60480.0)
        return s1, s2, s2, c2, dc1, dc2
    sn = math.sin(th)
    hs = math.sin(0.5 * th)
    omc = 2.0 * hs * hs  # 1 - cos(th), accurate
    tms = th - sn
    s1 = sn / w
    c1 = omc / w2
    c2 = tms / (w2 * w)
    dc1 = l * sn / (w2 * w) - 2.0 * omc / (w2 * w2)
    dc2 = l * omc / (w2 * w2) - 3.0 * tms / (w2 * w2 * w)
    return s1, c1, c1, c2, dc1, dc2


@njit(cache=True, inline="always")
def _cr_weights(t):
    """Catmull-Rom cubic convolution weights and their derivatives at t in [0, 1)."""
    t2 = t * t
    t3 = t2 * t
    w0 = 0.5 * (-t3 + 2.0 * t2 - t)
    w1 = 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0)
    w2 = 0.5 * (-3.0 * t3 + 4.0 * t2 + t)
    w3 = 0.5 * (t3 - t2)
    d0 = 0.5 * (-3.0 * t2 + 4.0 * t - 1.0)
    d1 = 0.5 * (9.0 * t2 - 10.0 * t)
    d2 = 0.5 * (-9.0 * t2 + 8.0 * t + 1.0)
    d3 = 0.5 * (3.0 * t2 - 2.0 * t)
    return w0, w1, w2, w3, d0, d1, d2, d3


@njit(cache=True)
def _sdf_lookup(sdf, origin, inv_h, p0, p1, p2, reach):
    """Signed distance and gradient by tricubic Catmull-Rom interpolation (C1: the contact
    force is continuous, which L-BFGS and the Hessian check need; trilinear interpolation has
    a gradient that jumps at every cell face).  +inf outside the grid, and a cheap +inf when
    the nearest grid value shows the point is farther than ``reach`` from the surface (the
    distance is 1-Lipschitz)."""
    nx, ny, nz = sdf.shape
    fx = (p0 - origin[0]) * inv_h
    fy = (p1 - origin[1]) * inv_h
    fz = (p2 - origin[2]) * inv_h
    if not (fx >= 1.0 and fy >= 1.0 and fz >= 1.0 and fx < nx - 2 and fy < ny - 2
            and fz < nz - 2):
        return np.inf, 0.0, 0.0, 0.0
    i = int(fx)
    j = int(fy)
    k = int(fz)
    near = sdf[int(fx + 0.5), int(fy + 0.5), int(fz + 0.5)]
    if near > reach + 0.9 / inv_h:
        return np.inf, 0.0, 0.0, 0.0
    wx = _cr_weights(fx - i)
    wy = _cr_weights(fy - j)
    wz = _cr_weights(fz - k)
    # separable: along z, then y, then x (a quarter of the multiplications of 64 full taps)
    val = 0.0
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for a in range(4):
        by = 0.0  # sum_b wy_b sum_c wz_c v
        dby = 0.0  # sum_b wy'_b sum_c wz_c v
        bz = 0.0  # sum_b wy_b sum_c wz'_c v
        for b in range(4):
            cz = 0.0
            dz = 0.0
            for c in range(4):
                v = sdf[i - 1 + a, j - 1 + b, k - 1 + c]
                cz += wz[c] * v
                dz += wz[c + 4] * v
            by += wy[b] * cz
            dby += wy[b + 4] * cz
            bz += wy[b] * dz
        val += wx[a] * by
        gx += wx[a + 4] * by
        gy += wx[a] * dby
        gz += wx[a] * bz
    return val, gx * inv_h, gy * inv_h, gz * inv_h


@njit(cache=True, inline="always")
def _smooth_min(a, b, k):
    """A C1 minimum of a and b, blended over a width k: (value, its derivative along a; along
    b it is 1 minus that).  Never above min(a, b), at most k / 4 below it, equal to it where
    |a - b| >= k."""
    t = 0.5 + 0.5 * (b - a) / k
    if t >= 1.0:
        return a, 1.0
    if t <= 0.0:
        return b, 0.0
    return b + t * (a - b) - k * t * (1.0 - t), t


@njit(cache=True)
def hull_at(origin, h, off, p1, p2):
    """The hull offset (m) a node at side-view (u, v) = (p2, p1) meets, and its derivatives
    along y and z, for a strand of layer offset ``off`` whose hull has ramped up to ``h``
    (<= off) at that node: ``h`` itself without an envelope (``origin`` of 3 numbers); with
    one, the layer follows the volume stroke (Section 3.5.1, after Lee & Ko): the smaller of
    ``h`` and ``base + (off - base) w`` for ``off`` above the base offset, ``w = (T - base) /
    (T_max - base)`` with T the envelope's thickness around the head at the node's side-view
    angle (the ramp near the root is not slowed: it is what keeps the root clear of its hull).

    Both the minimum and the floor of T at the base are smooth (``_smooth_min`` over
    HULL_BLEND_M): the hull is C1 in space, as the distance's interpolation, so the penalty's
    force is continuous (a kink where the envelope takes over from the ramp made equilibria
    the Hessian check could not confirm).  It is never above ``h``: a node at a distance of
    ``h`` or more meets no hull, and callers evaluate it only for the nodes within ``h``.

    ``origin`` is the distance grid's origin (3,), then the envelope packed by
    :meth:`photohair.strand.obstacles.HullEnvelope.packed`: centre (u, v), base and maximum
    offsets (m), the side-view distances (m) from the centre within which T is the table's
    mean and beyond which it is the table's (smoothstep between), that mean, then the
    thickness T (m) at m angles ``-pi + 2 pi k / m`` about the centre (circular Catmull-Rom
    interpolation: C1, as the distance's)."""
    if origin.shape[0] <= 3:
        return h, 0.0, 0.0
    base = origin[5]
    if off <= base:
        return h, 0.0, 0.0
    du = p2 - origin[3]
    dv = p1 - origin[4]
    r = math.sqrt(du * du + dv * dv)
    inner = origin[7]
    outer = origin[8]
    mean = origin[9]
    val = mean  # T and its derivatives along u and v
    tu = 0.0
    tv = 0.0
    if r > inner:
        m = origin.shape[0] - 10
        theta = math.atan2(dv, du)
        step = 2.0 * math.pi / m
        f = (theta + math.pi) / step
        k = int(math.floor(f))
        t = f - k
        w = _cr_weights(t)
        tab = 0.0
        der = 0.0  # d T / d theta
        for a in range(4):
            v = origin[10 + (k - 1 + a) % m]
            tab += w[a] * v
            der += w[a + 4] * v
        der /= step
        b = 1.0  # the table's weight, smoothstep in r over (inner, outer)
        db = 0.0  # d b / d r
        if r < outer:
            x = (r - inner) / (outer - inner)
            b = x * x * (3.0 - 2.0 * x)
            db = 6.0 * x * (1.0 - x) / (outer - inner)
        val = mean + b * (tab - mean)
        # d theta / du = -dv / r^2, d theta / dv = du / r^2; d r / du = du / r, ...
        tu = (b * der * -dv / r + db * (tab - mean) * du) / r
        tv = (b * der * du / r + db * (tab - mean) * dv) / r
    # T floored at the base (its interpolation may dip below the table's values), smoothly
    neg, dfloor = _smooth_min(-val, -base, HULL_BLEND_M)
    span = origin[6] - base
    cap = base + (off - base) * (-neg - base) / span
    hull, dcap = _smooth_min(cap, h, HULL_BLEND_M)
    if dcap == 0.0:
        return h, 0.0, 0.0
    dc = dcap * (off - base) * dfloor / span
    return hull, dc * tv, dc * tu


@njit(cache=True)
def hulls_at(origin, h, off, P, out):
    """``hull_at`` of ramped offsets h (n,) and layer offsets off (n,) at points P (n, 3) into
    out (n, 3): the hull and its derivatives along y and z."""
    for i in range(P.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = hull_at(origin, h[i], off[i], P[i, 1], P[i, 2])


@njit(cache=True)
def deepest_inside(X, sdf, origin, inv_h, out):
    """out[s] = how deep (m) the deepest node (but the root) of chain X[s] (S, n, 3) lies inside
    the head of signed distance ``sdf`` (0 when none is inside)."""
    for s in range(X.shape[0]):
        deep = 0.0
        for j in range(1, X.shape[1]):
            phi = _sdf_lookup(sdf, origin, inv_h, X[s, j, 0], X[s, j, 1], X[s, j, 2], 0.0)[0]
            if -phi > deep:
                deep = -phi
        out[s] = deep


@njit(cache=True)
def strand_energy_grad(om, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin, sdf_inv_h,
                       hull, kpen, spheres, X, R, DH, AM, grad, want_grad, anchor=None,
                       contacts=None):
    """Energy of one strand at Darboux vectors ``om`` (N, 3) with rest Darboux vectors ``om0``
    (N, 3) per element; fills X (N+1, 3), R (N+1, 3, 3)
    and, when ``want_grad``, ``grad`` (N, 3).  ``hull`` (N+1,) is the hull offset per node (m),
    ``spheres`` (ns, 4) rows (cx, cy, cz, radius), ``kpen`` the penalty stiffness (N/m).
    ``anchor`` (6,) is the strand's tie: (node j, cx, cy, cz, radius, stiffness); node j is
    held in the ball by ``stiffness/2 max(0, |x_j - c| - radius)^2``; j = 0 or None: no tie.
    ``contacts`` (N+1, 2 + ns) bool, optional: a frozen contact set (see ``contact_set``):
    each penalty acts where it is set, as the quadratic ``kp/2 pen^2`` of its branch, whatever
    the sign of ``pen`` (the energy of that smooth branch, for Hessian products)."""
    n_el = om.shape[0]
    for a in range(3):
        X[0, a] = x0[a]
        for b in range(3):
            R[0, a, b] = R0[a, b]
    e_el = 0.0
    for k in range(n_el):
        o0 = om[k, 0]
        o1 = om[k, 1]
        o2 = om[k, 2]
        d0 = o0 - om0[k, 0]
        d1 = o1 - om0[k, 1]
        d2 = o2 - om0[k, 2]
        e_el += 0.5 * l * (kdiag[0] * d0 * d0 + kdiag[1] * d1 * d1 + kdiag[2] * d2 * d2)
        s1, s2, c1, c2, dc1, dc2 = _coeffs(o0, o1, o2, l)
        # W = hat(om), W2 = W @ W
        W00 = 0.0
        W01 = -o2
        W02 = o1
        W10 = o2
        W11 = 0.0
        W12 = -o0
        W20 = -o1
        W21 = o0
        W22 = 0.0
        w2 = o0 * o0 + o1 * o1 + o2 * o2
        # W2 = om om^T - w2 I
        Q00 = o0 * o0 - w2
        Q01 = o0 * o1
        Q02 = o0 * o2
        Q11 = o1 * o1 - w2
        Q12 = o1 * o2
        Q22 = o2 * o2 - w2
        # Exp = I + s1 W + s2 W2
        E00 = 1.0 + s2 * Q00
        E01 = s1 * W01 + s2 * Q01
        E02 = s1 * W02 + s2 * Q02
        E10 = s1 * W10 + s2 * Q01
        E11 = 1.0 + s2 * Q11
        E12 = s1 * W12 + s2 * Q12
        E20 = s1 * W20 + s2 * Q02
        E21 = s1 * W21 + s2 * Q12
        E22 = 1.0 + s2 * Q22
        # A = l I + c1 W + c2 W2
        AM[k, 0, 0] = l + c2 * Q00
        AM[k, 0, 1] = c1 * W01 + c2 * Q01
        AM[k, 0, 2] = c1 * W02 + c2 * Q02
        AM[k, 1, 0] = c1 * W10 + c2 * Q01
        AM[k, 1, 1] = l + c2 * Q11
        AM[k, 1, 2] = c1 * W12 + c2 * Q12
        AM[k, 2, 0] = c1 * W20 + c2 * Q02
        AM[k, 2, 1] = c1 * W21 + c2 * Q12
        AM[k, 2, 2] = l + c2 * Q22
        # h = A e3
        h0 = AM[k, 0, 2]
        h1 = AM[k, 1, 2]
        h2 = AM[k, 2, 2]
        # dh/dom = u (dc1 om)^T + c1 (-[e3]x) + wv (dc2 om)^T + c2 ((om.e3) I + om e3^T - 2 e3 om^T)
        # with u = om x e3 = (o1, -o0, 0), wv = om x u = W2 e3 = (Q02, Q12, Q22)
        u0 = o1
        u1 = -o0
        DH[k, 0, 0] = dc1 * u0 * o0 + dc2 * Q02 * o0 + c2 * o2
        DH[k, 0, 1] = dc1 * u0 * o1 + dc2 * Q02 * o1 + c1
        DH[k, 0, 2] = dc1 * u0 * o2 + dc2 * Q02 * o2 + c2 * o0
        DH[k, 1, 0] = dc1 * u1 * o0 + dc2 * Q12 * o0 - c1
        DH[k, 1, 1] = dc1 * u1 * o1 + dc2 * Q12 * o1 + c2 * o2
        DH[k, 1, 2] = dc1 * u1 * o2 + dc2 * Q12 * o2 + c2 * o1
        DH[k, 2, 0] = dc2 * Q22 * o0 - 2.0 * c2 * o0
        DH[k, 2, 1] = dc2 * Q22 * o1 - 2.0 * c2 * o1
        DH[k, 2, 2] = dc2 * Q22 * o2 + c2 * o2 - 2.0 * c2 * o2 + c2 * o2
        for a in range(3):
            ra0 = R[k, a, 0]
            ra1 = R[k, a, 1]
            ra2 = R[k, a, 2]
            X[k + 1, a] = X[k, a] + ra0 * h0 + ra1 * h1 + ra2 * h2
            R[k + 1, a, 0] = ra0 * E00 + ra1 * E10 + ra2 * E20
            R[k + 1, a, 1] = ra0 * E01 + ra1 * E11 + ra2 * E21
            R[k + 1, a, 2] = ra0 * E02 + ra1 * E12 + ra2 * E22
    # external loads on the nodes
    e_ext = 0.0
    F = np.zeros((n_el + 1, 3))
    has_sdf = sdf.shape[0] > 1
    n_sph = spheres.shape[0]
    for j in range(1, n_el + 1):
        p0 = X[j, 0]
        p1 = X[j, 1]
        p2 = X[j, 2]
        m = mass[j]
        e_ext -= m * (gvec[0] * p0 + gvec[1] * p1 + gvec[2] * p2)
        f0 = m * gvec[0]
        f1 = m * gvec[1]
        f2 = m * gvec[2]
        if has_sdf:
            phi, g0, g1, g2 = _sdf_lookup(sdf, sdf_origin, sdf_inv_h, p0, p1, p2, hull[j])
            if contacts is not None:
                on = contacts[j, 0] and math.isfinite(phi)
            else:
                on = phi < hull[j]  # (the envelope's hull is never above the ramped one)
            if on:
                hj, hy, hz = hull_at(sdf_origin, hull[j], hull[0], p1, p2)
                pen = hj - phi
                if pen > 0.0 or contacts is not None:
                    e_ext += 0.5 * kpen * pen * pen
                    f0 += kpen * pen * g0
                    f1 += kpen * pen * (g1 - hy)
                    f2 += kpen * pen * (g2 - hz)
        for q in range(n_sph):
            v0 = p0 - spheres[q, 0]
            v1 = p1 - spheres[q, 1]
            v2 = p2 - spheres[q, 2]
            dist = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
            pen = spheres[q, 3] - dist
            on = pen > 0.0
            if contacts is not None:
                on = contacts[j, 2 + q]
            if on and dist > 0.0:
                e_ext += 0.5 * kpen * pen * pen
                f0 += kpen * pen * v0 / dist
                f1 += kpen * pen * v1 / dist
                f2 += kpen * pen * v2 / dist
        F[j, 0] = f0
        F[j, 1] = f1
        F[j, 2] = f2
    ja = 0 if anchor is None else int(anchor[0])
    if ja > 0:  # the tie: a bilateral pull of node ja back into its ball
        v0 = X[ja, 0] - anchor[1]
        v1 = X[ja, 1] - anchor[2]
        v2 = X[ja, 2] - anchor[3]
        dist = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        pen = dist - anchor[4]
        on = pen > 0.0
        if contacts is not None:
            on = contacts[ja, 1]
        if on and dist > 0.0:
            e_ext += 0.5 * anchor[5] * pen * pen
            F[ja, 0] -= anchor[5] * pen * v0 / dist
            F[ja, 1] -= anchor[5] * pen * v1 / dist
            F[ja, 2] -= anchor[5] * pen * v2 / dist
    if want_grad:
        fs0 = 0.0
        fs1 = 0.0
        fs2 = 0.0
        m0 = 0.0
        m1 = 0.0
        m2 = 0.0
        for k in range(n_el - 1, -1, -1):
            # move the pivot from x_{k+2} to x_{k+1} and add node k+1's force
            if k < n_el - 1:
                r0 = X[k + 2, 0] - X[k + 1, 0]
                r1 = X[k + 2, 1] - X[k + 1, 1]
                r2 = X[k + 2, 2] - X[k + 1, 2]
                m0 += r1 * fs2 - r2 * fs1
                m1 += r2 * fs0 - r0 * fs2
                m2 += r0 * fs1 - r1 * fs0
            fs0 += F[k + 1, 0]
            fs1 += F[k + 1, 1]
            fs2 += F[k + 1, 2]
            # body-frame force (R_k^T Fs) and moment (R_{k+1}^T M)
            bf0 = R[k, 0, 0] * fs0 + R[k, 1, 0] * fs1 + R[k, 2, 0] * fs2
            bf1 = R[k, 0, 1] * fs0 + R[k, 1, 1] * fs1 + R[k, 2, 1] * fs2
            bf2 = R[k, 0, 2] * fs0 + R[k, 1, 2] * fs1 + R[k, 2, 2] * fs2
            bm0 = R[k + 1, 0, 0] * m0 + R[k + 1, 1, 0] * m1 + R[k + 1, 2, 0] * m2
            bm1 = R[k + 1, 0, 1] * m0 + R[k + 1, 1, 1] * m1 + R[k + 1, 2, 1] * m2
            bm2 = R[k + 1, 0, 2] * m0 + R[k + 1, 1, 2] * m1 + R[k + 1, 2, 2] * m2
            for a in range(3):
                ga = l * kdiag[a] * (om[k, a] - om0[k, a])
                ga -= DH[k, 0, a] * bf0 + DH[k, 1, a] * bf1 + DH[k, 2, a] * bf2
                ga -= AM[k, a, 0] * bm0 + AM[k, a, 1] * bm1 + AM[k, a, 2] * bm2
                grad[k, a] = ga
    return e_el + e_ext


@njit(cache=True)
def precond_factor(l, kdiag, tension, cp, den):
    """Factor the chain preconditioner M = l K + l^3 C^T diag(T) C per component.

    C is the cumulative sum over elements (absolute turning angle ~ l * sum of curvatures),
    T the tension (weight beyond each element, N).  In absolute angles M is tridiagonal, so
    M^-1 costs O(N) by the Thomas algorithm: this captures the stiffening of a hanging strand
    by its own weight, which a diagonal preconditioner misses (heavy strands converge in
    ~100x fewer iterations).  Fills ``cp`` and ``den`` (3, N)."""
    n = tension.shape[0]
    l3 = l * l * l
    for a in range(3):
        e = l * kdiag[a]
        for i in range(n):
            e_next = e if i + 1 < n else 0.0
            b = e + e_next + l3 * tension[i]
            sub = -e if i > 0 else 0.0
            sup = -e_next
            dd = b - (sub * cp[a, i - 1] if i > 0 else 0.0)
            den[a, i] = dd
            cp[a, i] = sup / dd


@njit(cache=True)
def precond_apply(kdiag, l, cp, den, v, out):
    """out = M^-1 v (see ``precond_factor``); v, out flat (3 N) in element-major order."""
    n = cp.shape[1]
    r = np.empty(n)
    y = np.empty(n)
    for a in range(3):
        e = l * kdiag[a]
        # rhs in absolute angles: (C^-T v)_i = v_i - v_{i+1}
        for i in range(n):
            r[i] = v[3 * i + a] - (v[3 * (i + 1) + a] if i + 1 < n else 0.0)
        # forward sweep (sub-diagonal -e)
        y[0] = r[0] / den[a, 0]
        for i in range(1, n):
            y[i] = (r[i] + e * y[i - 1]) / den[a, i]
        for i in range(n - 2, -1, -1):
            y[i] -= cp[a, i] * y[i + 1]
        # back to relative curvatures: x = C^-1 y
        out[a] = y[0]
        for i in range(1, n):
            out[3 * i + a] = y[i] - y[i - 1]


@njit(cache=True)
def _unit_push(X, R, DH, AM, j, f0, f1, f2, out):
    """out (N, 3) = J_j^T f: the generalised force of a unit load f on node j (dx_j/dq
    transposed, by the backward sweep of ``strand_energy_grad`` with one force)."""
    n_el = out.shape[0]
    for k in range(n_el):
        for a in range(3):
            out[k, a] = 0.0
    for k in range(min(j, n_el + 1) - 1, -1, -1):
        r0 = X[j, 0] - X[k + 1, 0]
        r1 = X[j, 1] - X[k + 1, 1]
        r2 = X[j, 2] - X[k + 1, 2]
        m0 = r1 * f2 - r2 * f1
        m1 = r2 * f0 - r0 * f2
        m2 = r0 * f1 - r1 * f0
        bf0 = R[k, 0, 0] * f0 + R[k, 1, 0] * f1 + R[k, 2, 0] * f2
        bf1 = R[k, 0, 1] * f0 + R[k, 1, 1] * f1 + R[k, 2, 1] * f2
        bf2 = R[k, 0, 2] * f0 + R[k, 1, 2] * f1 + R[k, 2, 2] * f2
        bm0 = R[k + 1, 0, 0] * m0 + R[k + 1, 1, 0] * m1 + R[k + 1, 2, 0] * m2
        bm1 = R[k + 1, 0, 1] * m0 + R[k + 1, 1, 1] * m1 + R[k + 1, 2, 1] * m2
        bm2 = R[k + 1, 0, 2] * m0 + R[k + 1, 1, 2] * m1 + R[k + 1, 2, 2] * m2
        for a in range(3):
            out[k, a] = (DH[k, 0, a] * bf0 + DH[k, 1, a] * bf1 + DH[k, 2, a] * bf2
                         + AM[k, a, 0] * bm0 + AM[k, a, 1] * bm1 + AM[k, a, 2] * bm2)


@njit(cache=True)
def contact_precond(X, R, DH, AM, sdf, sdf_origin, sdf_inv_h, hull, kpen, spheres, anchor, l,
                    kdiag, cp, den, U, Z, L, keys):
    """The contacts' part of the chain preconditioner, exact: each penalty acting on a node j
    adds its rank-one Hessian ``k u u^T`` (u = J_j^T n, n the penalty's direction), so
    M = M_chain + U^T diag(k) U and, by Woodbury, M^-1 = M_chain^-1 - Z^T S^-1 Z with
    Z = U M_chain^-1 and S = diag(1/k) + Z U^T (c x c, Cholesky L).  A stiff hull penalty
    (the shape model carries the pushes inverse statics counted on at 0.2 mm) is then no
    worse conditioned than a soft one.  Fills the rows of U and Z (unit-push forces scaled by
    sqrt(k)) and L; returns the contact count c, or -1 when the penalties acting are those
    of the last call (``keys``: their nodes and kinds; then U, Z and L are kept: the contacts'
    directions move little between refreshes, and a preconditioner need only be close)."""
    n_el = X.shape[0] - 1
    n = 3 * n_el
    has_sdf = sdf.shape[0] > 1
    ja = int(anchor[0])
    cmax = U.shape[0]
    nt = 2 + spheres.shape[0]
    # the penalties acting now, as keys j * nt + kind, against the last call's
    found = 0
    same = True
    for j in range(1, n_el + 1):
        for t in range(nt):
            on = False
            if t == 0:
                if has_sdf:
                    phi = _sdf_lookup(sdf, sdf_origin, sdf_inv_h, X[j, 0], X[j, 1], X[j, 2],
                                      hull[j])[0]
                    on = phi < hull[j] and \
                        hull_at(sdf_origin, hull[j], hull[0], X[j, 1], X[j, 2])[0] - phi > 0.0
            elif t == 1:
                if j == ja:
                    v0 = X[j, 0] - anchor[1]
                    v1 = X[j, 1] - anchor[2]
                    v2 = X[j, 2] - anchor[3]
                    on = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2) - anchor[4] > 0.0
            else:
                q = t - 2
                v0 = X[j, 0] - spheres[q, 0]
                v1 = X[j, 1] - spheres[q, 1]
                v2 = X[j, 2] - spheres[q, 2]
                on = spheres[q, 3] - math.sqrt(v0 * v0 + v1 * v1 + v2 * v2) > 0.0
            if on and found < cmax:
                key = j * nt + t
                if found >= keys[0] or keys[1 + found] != key:
                    same = False
                keys[1 + found] = key
                found += 1
    if same and found == keys[0]:
        return -1
    keys[0] = found
    u = np.zeros((n_el, 3))
    c = 0
    for j in range(1, n_el + 1):
        for t in range(2 + spheres.shape[0]):
            if c >= cmax:
                break
            kk = 0.0
            f0 = 0.0
            f1 = 0.0
            f2 = 0.0
            if t == 0:
                if not has_sdf:
                    continue
                phi, g0, g1, g2 = _sdf_lookup(sdf, sdf_origin, sdf_inv_h, X[j, 0], X[j, 1],
                                              X[j, 2], hull[j])
                if not phi < hull[j]:
                    continue
                hj, hy, hz = hull_at(sdf_origin, hull[j], hull[0], X[j, 1], X[j, 2])
                if not hj - phi > 0.0:
                    continue
                kk, f0, f1, f2 = kpen, g0, g1 - hy, g2 - hz
            elif t == 1:
                if j != ja:
                    continue
                v0 = X[j, 0] - anchor[1]
                v1 = X[j, 1] - anchor[2]
                v2 = X[j, 2] - anchor[3]
                dist = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                if not (dist - anchor[4] > 0.0 and dist > 0.0):
                    continue
                kk, f0, f1, f2 = anchor[5], v0 / dist, v1 / dist, v2 / dist
            else:
                q = t - 2
                v0 = X[j, 0] - spheres[q, 0]
                v1 = X[j, 1] - spheres[q, 1]
                v2 = X[j, 2] - spheres[q, 2]
                dist = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                if not (spheres[q, 3] - dist > 0.0 and dist > 0.0):
                    continue
                kk, f0, f1, f2 = kpen, v0 / dist, v1 / dist, v2 / dist
            if not kk > 0.0:
                continue
            sk = math.sqrt(kk)
            _unit_push(X, R, DH, AM, j, sk * f0, sk * f1, sk * f2, u)
            uf = u.reshape(n)
            for i in range(n):
                U[c, i] = uf[i]
            precond_apply(kdiag, l, cp, den, U[c], Z[c])
            ratio = 0.0  # k u^T M_chain^-1 u: the penalty's stiffness over the chain's
            for i in range(n):
                ratio += Z[c, i] * U[c, i]
            if ratio > STIFF_CONTACT:
                c += 1
    # S = I + Z U^T in the sqrt(k)-scaled rows (symmetric positive definite)
    for a in range(c):
        for b in range(a + 1):
            v = 0.0
            for i in range(n):
                v += Z[a, i] * U[b, i]
            L[a, b] = v + (1.0 if a == b else 0.0)
    # in-place Cholesky of the lower triangle
    for a in range(c):
        for b in range(a + 1):
            v = L[a, b]
            for k in range(b):
                v -= L[a, k] * L[b, k]
            if a == b:
                L[a, a] = math.sqrt(max(v, 1e-300))
            else:
                L[a, b] = v / L[b, b]
    return c


@njit(cache=True)
def precond_apply_contacts(kdiag, l, cp, den, c, Z, L, v, out, w):
    """out = M^-1 v with the contacts' Woodbury correction (``contact_precond``); ``w`` a
    scratch vector of at least c."""
    precond_apply(kdiag, l, cp, den, v, out)
    if c == 0:
        return
    n = v.shape[0]
    for a in range(c):
        s = 0.0
        for i in range(n):
            s += Z[a, i] * v[i]
        w[a] = s
    for a in range(c):  # L y = w
        s = w[a]
        for b in range(a):
            s -= L[a, b] * w[b]
        w[a] = s / L[a, a]
    for a in range(c - 1, -1, -1):  # L^T x = y
        s = w[a]
        for b in range(a + 1, c):
            s -= L[b, a] * w[b]
        w[a] = s / L[a, a]
    for a in range(c):
        for i in range(n):
            out[i] -= Z[a, i] * w[a]


@njit(cache=True)
def _lbfgs(om, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin, sdf_inv_h, hull, kpen,
           spheres, anchor, tension, gtol, max_iter, max_step, X, R, DH, AM, min_steps=0):
    """Minimise one strand's energy from ``om`` (modified in place) by L-BFGS whose initial
    inverse Hessian is the chain preconditioner (``precond_factor``) and a backtracking
    Armijo line search.  Converged when the preconditioned step M^-1 g, an estimate of the
    distance to the minimum in curvature units (1/m), is below ``gtol`` everywhere after at
    least ``min_steps`` accepted steps.  Returns (energy, accepted steps, converged)."""
    n_el = om.shape[0]
    n = n_el * 3
    mem = 24
    cp = np.zeros((3, n_el))
    den = np.zeros((3, n_el))
    contact = sdf.shape[0] > 1 or spheres.shape[0] > 0 or anchor[0] > 0
    cmax = (n_el + 1) * (1 + spheres.shape[0]) + 1 if contact else 0
    CU = np.empty((cmax, n))  # rows filled as contacts are found (untouched pages stay free)
    CZ = np.empty((cmax, n))
    CL = np.empty((cmax, cmax))
    cw = np.empty(cmax)
    ckeys = np.zeros(cmax + 1, dtype=np.int64)
    ckeys[0] = -1  # no contact set yet
    nc = 0
    S = np.zeros((mem, n))
    Y = np.zeros((mem, n))
    rho = np.zeros(mem)
    alpha = np.zeros(mem)
    q = om.reshape(n)
    g = np.zeros((n_el, 3))
    gf = g.reshape(n)
    g_new = np.zeros((n_el, 3))
    gnf = g_new.reshape(n)
    trial = np.zeros((n_el, 3))
    tf = trial.reshape(n)
    d = np.zeros(n)
    tmp = np.zeros(n)
    mg = np.zeros(n)
    f = strand_energy_grad(om, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin, sdf_inv_h,
                           hull, kpen, spheres, X, R, DH, AM, g, True, anchor)
    count = 0
    start = 0
    it = 0
    converged = False
    while it < max_iter:
        if it == 0:
            precond_factor(l, kdiag, tension, cp, den)
        if contact and it % PRECOND_REFRESH == 0:
            # refresh the preconditioner with the contacts of the current shape
            got = contact_precond(X, R, DH, AM, sdf, sdf_origin, sdf_inv_h, hull, kpen,
                                  spheres, anchor, l, kdiag, cp, den, CU, CZ, CL, ckeys)
            if got >= 0:
                nc = got
        precond_apply_contacts(kdiag, l, cp, den, nc, CZ, CL, gf, mg, cw)
        res = 0.0
        for i in range(n):
            if abs(mg[i]) > res:
                res = abs(mg[i])
        if res < gtol and it >= min_steps:
            converged = True
            break
        # two-loop recursion with H0 = gamma M^-1
        for i in range(n):
            d[i] = -gf[i]
        for jj in range(count):
            j = (start + count - 1 - jj) % mem
            a = 0.0
            for i in range(n):
                a += S[j, i] * d[i]
            a *= rho[j]
            alpha[j] = a
            for i in range(n):
                d[i] -= a * Y[j, i]
        precond_apply_contacts(kdiag, l, cp, den, nc, CZ, CL, d, tmp, cw)
        gam = 1.0
        if count > 0:
            j = (start + count - 1) % mem
            precond_apply_contacts(kdiag, l, cp, den, nc, CZ, CL, Y[j], mg, cw)
            yy = 0.0
            sy = 0.0
            for i in range(n):
                yy += Y[j, i] * mg[i]
                sy += S[j, i] * Y[j, i]
            gam = sy / yy
        for i in range(n):
            d[i] = gam * tmp[i]
        for jj in range(count):
            j = (start + jj) % mem
            b = 0.0
            for i in range(n):
                b += Y[j, i] * d[i]
            b *= rho[j]
            for i in range(n):
                d[i] += S[j, i] * (alpha[j] - b)
        gd = 0.0
        for i in range(n):
            gd += gf[i] * d[i]
        if gd >= 0.0:  # not a descent direction: restart from the preconditioned gradient
            count = 0
            precond_apply_contacts(kdiag, l, cp, den, nc, CZ, CL, gf, d, cw)
            gd = 0.0
            for i in range(n):
                d[i] = -d[i]
                gd += gf[i] * d[i]
        # limit the largest change of curvature so no element turns by more than max_step rad
        dmax = 0.0
        for i in range(n):
            if abs(d[i]) > dmax:
                dmax = abs(d[i])
        step = 1.0
        if dmax * l * step > max_step:
            step = max_step / (dmax * l)
        ok = False
        f_new = f
        for _ls in range(40):
            for i in range(n):
                tf[i] = q[i] + step * d[i]
            f_new = strand_energy_grad(trial, om0, kdiag, l, R0, x0, mass, gvec, sdf,
                                       sdf_origin, sdf_inv_h, hull, kpen, spheres, X,
                                       R, DH, AM, g_new, True, anchor)
            if f_new <= f + 1e-4 * step * gd:
                ok = True
                break
            # near the minimum energy differences drown in round-off: accept a step that
            # keeps the energy within round-off and reduces the slope (approximate Wolfe,
            # Hager & Zhang 2005)
            if f_new <= f + 1e-12 * abs(f):
                gdn = 0.0
                for i in range(n):
                    gdn += gnf[i] * d[i]
                if abs(gdn) <= 0.9 * abs(gd):
                    ok = True
                    break
            step *= 0.5
        it += 1
        if not ok:
            it -= 1  # iterations count accepted steps only
            # no decrease possible at double precision: accept if already nearly converged
            if res < 100.0 * gtol:
                converged = True
            break
        sy = 0.0
        for i in range(n):
            sy += (tf[i] - q[i]) * (gnf[i] - gf[i])
        if sy > 1e-300:
            j = (start + count) % mem
            if count == mem:
                start = (start + 1) % mem
            else:
                count += 1
            for i in range(n):
                S[j, i] = tf[i] - q[i]
                Y[j, i] = gnf[i] - gf[i]
            rho[j] = 1.0 / sy
        for i in range(n):
            q[i] = tf[i]
            gf[i] = gnf[i]
        f = f_new
    # leave X, R consistent with om
    f = strand_energy_grad(om, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin, sdf_inv_h,
                           hull, kpen, spheres, X, R, DH, AM, g, True, anchor)
    return f, it, converged


@njit(cache=True)
def contact_set(X, sdf, sdf_origin, sdf_inv_h, hull, spheres, anchor, out):
    """The penalties acting on nodes X (N+1, 3) into ``out`` (N+1, 2 + ns) bool: column 0 the
    hull, 1 the tie (at its node), 2 + q sphere q (``strand_energy_grad(contacts=)``)."""
    out[:] = False
    has_sdf = sdf.shape[0] > 1
    ja = int(anchor[0])
    for j in range(1, X.shape[0]):
        if has_sdf:
            phi = _sdf_lookup(sdf, sdf_origin, sdf_inv_h, X[j, 0], X[j, 1], X[j, 2], hull[j])[0]
            out[j, 0] = phi < hull[j] and \
                hull_at(sdf_origin, hull[j], hull[0], X[j, 1], X[j, 2])[0] - phi > 0.0
        for q in range(spheres.shape[0]):
            v0 = X[j, 0] - spheres[q, 0]
            v1 = X[j, 1] - spheres[q, 1]
            v2 = X[j, 2] - spheres[q, 2]
            out[j, 2 + q] = spheres[q, 3] - math.sqrt(v0 * v0 + v1 * v1 + v2 * v2) > 0.0
    if ja > 0:
        v0 = X[ja, 0] - anchor[1]
        v1 = X[ja, 1] - anchor[2]
        v2 = X[ja, 2] - anchor[3]
        out[ja, 1] = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2) - anchor[4] > 0.0


@njit(cache=True)
def _min_curvature(om, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin, sdf_inv_h, hull,
                   kpen, spheres, anchor, pdiag, n_lanczos, seed, X, R, DH, AM, vec_out):
    """Smallest eigenvalue of the preconditioned Hessian P^-1/2 H P^-1/2 at ``om`` by Lanczos
    with full re-orthogonalisation, Hessian-vector products from central differences of the
    exact gradient.  Writes the Ritz vector (in om units) to ``vec_out``; returns the value.

    The contact penalties are frozen to the set acting at ``om`` (``contact_set``): their
    second derivative jumps where a penetration crosses zero, and a difference step that
    carries a barely touching node across it (a stiff hull penalty holds nodes micrometres
    deep) gives each Lanczos vector another Hessian, and the tridiagonal reduction garbage
    (curvatures of -100 where the shape is a minimum).  Frozen, every product is the Hessian
    of the branch the shape is on."""
    n_el = om.shape[0]
    n = n_el * 3
    m = min(n_lanczos, n)
    V = np.zeros((m + 1, n))
    alpha = np.zeros(m)
    beta = np.zeros(m + 1)
    np.random.seed(seed)
    v = np.random.standard_normal(n)
    v /= math.sqrt((v * v).sum())
    V[0] = v
    base = om.reshape(n).copy()
    gp = np.zeros((n_el, 3))
    gm = np.zeros((n_el, 3))
    trial = np.zeros((n_el, 3))
    tf = trial.reshape(n)
    sq = np.sqrt(pdiag)
    # step: small rotation per element (1e-5 rad) in om units
    eps = 1e-5 / l
    touching = np.zeros((n_el + 1, 2 + spheres.shape[0]), dtype=np.bool_)
    strand_energy_grad(om, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin, sdf_inv_h,
                       hull, kpen, spheres, X, R, DH, AM, gp, False, anchor)
    contact_set(X, sdf, sdf_origin, sdf_inv_h, hull, spheres, anchor, touching)
    k_used = m
    for k in range(m):
        scale = 0.0
        for i in range(n):
            scale = max(scale, abs(V[k, i] / sq[i]))
        h = eps / scale
        for i in range(n):
            tf[i] = base[i] + h * V[k, i] / sq[i]
        strand_energy_grad(trial, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin,
                           sdf_inv_h, hull, kpen, spheres, X, R, DH, AM, gp, True, anchor,
                           touching)
        for i in range(n):
            tf[i] = base[i] - h * V[k, i] / sq[i]
        strand_energy_grad(trial, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin,
                           sdf_inv_h, hull, kpen, spheres, X, R, DH, AM, gm, True, anchor,
                           touching)
        w = (gp.reshape(n) - gm.reshape(n)) / (2.0 * h) / sq
        a = (w * V[k]).sum()
        alpha[k] = a
        for j in range(k + 1):  # full re-orthogonalisation
            c = (w * V[j]).sum()
            w -= c * V[j]
        b = math.sqrt((w * w).sum())
        beta[k + 1] = b
        if b < 1e-12 * (abs(a) + 1e-300):
            k_used = k + 1
            break
        V[k + 1] = w / b
        k_used = k + 1
    T = np.zeros((k_used, k_used))
    for i in range(k_used):
        T[i, i] = alpha[i]
        if i + 1 < k_used:
            T[i, i + 1] = beta[i + 1]
            T[i + 1, i] = beta[i + 1]
    vals, vecs = np.linalg.eigh(T)
    y = vecs[:, 0]
    out = vec_out.reshape(n)
    for i in range(n):
        s = 0.0
        for j in range(k_used):
            s += V[j, i] * y[j]
        out[i] = s / sq[i]
    # restore X, R at the base point
    strand_energy_grad(om, om0, kdiag, l, R0, x0, mass, gvec, sdf, sdf_origin, sdf_inv_h,
                       hull, kpen, spheres, X, R, DH, AM, gp, False, anchor)
    return vals[0]


def _solve_batch(om_init, om0, kdiag, lengths, R0, x0, mass, gvec, sdf, sdf_origin, sdf_inv_h,
                hull, kpen, spheres, anchors, ramp, gtol, max_iter, check_stability, n_lanczos,
                seeds, out_X, out_R, out_energy, out_iters, out_conv, out_mincurv, out_om):
    """Solve S strands in parallel.  Per strand s: ``om_init[s]`` (N, 3) start (the natural
    shape plus a tiny perturbation), ``om0[s]`` (N, 3) rest Darboux vector per element,
    ``kdiag[s]``
    stiffnesses (N m^2), ``lengths[s]`` element length l (m), ``R0[s]`` clamp frame,
    ``x0[s]`` root, ``mass[s]`` (N+1,) lumped node masses (kg), ``hull[s]`` (N+1,) offsets,
    ``kpen[s]`` penalty stiffness, ``anchors[s]`` (6,) the tie (see ``strand_energy_grad``).
    ``ramp`` gravity factors (last = 1).  Outputs are filled
    in place: nodes, frames, energy, iterations, converged flag, smallest preconditioned
    Hessian eigenvalue (nan when not checked)."""
    n_str = om_init.shape[0]
    n_el = om_init.shape[1]
    for s in prange(n_str):
        om = om_init[s].copy()
        l = lengths[s]
        X = np.zeros((n_el + 1, 3))
        R = np.zeros((n_el + 1, 3, 3))
        DH = np.zeros((n_el, 3, 3))
        AM = np.zeros((n_el, 3, 3))
        # diagonal scaling for the stability check: elastic l K plus the weight's moment
        pdiag = np.zeros((n_el, 3))
        tension = np.zeros(n_el)
        gnorm = math.sqrt(gvec[0] ** 2 + gvec[1] ** 2 + gvec[2] ** 2)
        total_len = l * n_el
        for k in range(n_el):
            beyond = 0.0
            for j in range(k + 1, n_el + 1):
                beyond += mass[s, j]
            tension[k] = beyond * gnorm
            grav = tension[k] * 0.5 * (total_len - k * l) * l * l
            for a in range(3):
                pdiag[k, a] = l * kdiag[s, a] + grav
        pflat = pdiag.reshape(n_el * 3)
        # tolerance in curvature units (1/m), relative to a scale that does not grow with the
        # load: the largest natural curvature or 1/L (a weight-induced scale let limp strands
        # pass with their start shape after 0 iterations, issue 14)
        k0max = 0.0
        for k in range(n_el):
            k0max = max(k0max, math.sqrt(om0[s, k, 0] ** 2 + om0[s, k, 1] ** 2
                                         + om0[s, k, 2] ** 2))
        kscale = max(k0max, 1.0 / total_len)
        # the intermediate stages of the gravity ramp only lead the way: they may stop at the
        # looser tolerance of the weight's own curvature scale
        ei_min = min(kdiag[s, 0], kdiag[s, 1])
        kscale_ramp = max(kscale, 0.5 * tension[0] * total_len / ei_min)
        its = 0
        conv = False
        energy = 0.0
        n_ramp = ramp.shape[0]
        for r in range(n_ramp):
            g_r = ramp[r] * gvec
            last = r == n_ramp - 1
            tol = gtol * kscale if last else 1e3 * gtol * kscale_ramp
            # converged means: at least one accepted step overall (never the start shape)
            min_steps = 1 if last and its == 0 else 0
            energy, it_r, conv_r = _lbfgs(om, om0[s], kdiag[s], l, R0[s], x0[s], mass[s], g_r,
                                          sdf, sdf_origin, sdf_inv_h, hull[s], kpen[s],
                                          spheres, anchors[s], ramp[r] * tension, tol,
                                          max_iter, 0.5, X, R, DH, AM, min_steps)
            its += it_r
            if last:
                conv = conv_r
        mincurv = np.nan
        if check_stability:
            vec = np.zeros((n_el, 3))
            for attempt in range(3):
                mincurv = _min_curvature(om, om0[s], kdiag[s], l, R0[s], x0[s], mass[s], gvec,
                                         sdf, sdf_origin, sdf_inv_h, hull[s], kpen[s], spheres,
                                         anchors[s], pflat, n_lanczos, seeds[s] + attempt, X,
                                         R, DH, AM, vec)
                if mincurv > -1e-6:
                    break
                # a saddle: step along the direction of negative curvature and minimise again
                vmax = 0.0
                for k in range(n_el):
                    for a in range(3):
                        vmax = max(vmax, abs(vec[k, a]))
                step = 0.05 / (l * vmax)
                for k in range(n_el):
                    for a in range(3):
                        om[k, a] += step * vec[k, a]
                energy, it_r, conv = _lbfgs(om, om0[s], kdiag[s], l, R0[s], x0[s], mass[s],
                                            gvec, sdf, sdf_origin, sdf_inv_h, hull[s], kpen[s],
                                            spheres, anchors[s], tension, gtol * kscale,
                                            max_iter, 0.5, X, R, DH, AM, 1)
                its += it_r
        out_X[s] = X
        out_R[s] = R
        out_energy[s] = energy
        out_iters[s] = its
        out_conv[s] = conv and its > 0  # never converged without an accepted step
        out_mincurv[s] = mincurv
        out_om[s] = om


def _named(fn, name: str):
    """``fn`` under another name.  Numba's on-disk cache is keyed by the function's name and
    signature, not by its compile options: two dispatchers of one function (parallel and
    serial) read each other's entries, and the parallel solver ran on one thread with the
    serial code."""
    out = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__,
                             fn.__closure__)
    out.__qualname__ = name
    out.__doc__ = fn.__doc__
    return out


#: The batch solver, compiled twice: threads for many strands, serial for few (the parallel
#: launch costs more than a small solve); each under its own name, so its own cache entries.
solve_batch_parallel = njit(cache=True, parallel=True)(_named(_solve_batch,
                                                              "_solve_batch_parallel"))
solve_batch_serial = njit(cache=True)(_named(_solve_batch, "_solve_batch_serial"))
