"""numpy / scipy.sparse conversions behind ``Problem.from_jacobian``, ``from_delassus``,
``delassus`` and ``jacobian`` (the Rust methods call these): shapes are checked here or in Rust,
every error a one-line ValueError naming the argument."""

import numpy as _np

from . import _native


def _f64(name, x):
    """x as a C-contiguous float64 array; a ValueError naming the argument otherwise."""
    try:
        return _np.ascontiguousarray(x, dtype=_np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not an array of numbers ({e})") from None


def _per_contact(name, x, n):
    """A per-contact coefficient: a scalar broadcast to n contacts, or an array of n."""
    try:
        a = _np.asarray(x, dtype=_np.float64)  # (ascontiguousarray would make a scalar 1-D)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not an array of numbers ({e})") from None
    return _np.full(n, float(a)) if a.ndim == 0 else _np.ascontiguousarray(a)


def _is_sparse(x):
    try:
        import scipy.sparse as sp
    except ImportError:
        return False
    return sp.issparse(x)


def _csr(name, x):
    """x (scipy.sparse or dense 2-D) as a canonical CSR matrix (sorted, duplicates summed)."""
    import scipy.sparse as sp

    if _is_sparse(x):
        m = sp.csr_matrix(x, dtype=_np.float64)
    else:
        a = _f64(name, x)
        if a.ndim != 2:
            raise ValueError(f"{name}: expected a 2-D matrix, found shape {a.shape}")
        m = sp.csr_matrix(a)
    m.sum_duplicates()
    m.sort_indices()
    return m


def from_jacobian(H, M, v_free, b, mu, mu_r, cohesion, cap=None, rows=None, inv_mass=None):
    """Jacobian form ``W = H M⁻¹ Hᵀ``, ``q = H v_free + b``.

    H: (3n, 3m) scipy.sparse or dense, rows (n, t, r) of each contact, columns (x, y, θ) of
    each of the m bodies; a contact couples at most two bodies. M: masses per dof, (3m,) or a
    diagonal matrix (``inf`` for a kinematic body such as a wall), or pass ``inv_mass=`` (3m,)
    instead (0 for kinematic). v_free (3m,), b (n, 3) or (3n,); mu, mu_r, cohesion per contact
    (or scalars); cap optional per contact (normal-impulse bound); rows optional ("n", "nt",
    "nr", "ntr" per contact; default: what mu and mu_r need)."""
    Hc = _csr("H", H)
    if Hc.shape[0] % 3 or Hc.shape[1] % 3:
        raise ValueError(f"H: expected shape (3n, 3m), found {Hc.shape}")
    n, m = Hc.shape[0] // 3, Hc.shape[1] // 3
    if inv_mass is None:
        if M is None:
            raise ValueError("M: give the masses (M) or the inverse masses (inv_mass=)")
        if _is_sparse(M) or _np.ndim(M) == 2:
            import scipy.sparse as sp

            Md = _csr("M", M)
            if Md.shape != (3 * m, 3 * m) or (Md - sp.diags(Md.diagonal())).count_nonzero():
                raise ValueError(f"M: expected a diagonal ({3 * m}, {3 * m}) matrix")
            M = Md.diagonal()
        Mv = _f64("M", M)
        if Mv.shape != (3 * m,):
            raise ValueError(f"M: expected shape ({3 * m},), found {Mv.shape}")
        if _np.any(~(Mv > 0)):
            raise ValueError("M: masses must be > 0 (inf for a kinematic body)")
        with _np.errstate(divide="ignore"):
            inv = _np.where(_np.isinf(Mv), 0.0, 1.0 / Mv)
    else:
        inv = _f64("inv_mass", inv_mass)
    bodies = _np.zeros((n, 2), dtype=_np.int64)
    jac = _np.zeros((n, 3, 6))
    for a in range(n):
        blk = Hc[3 * a : 3 * a + 3].tocoo()
        touched = sorted(set((blk.col // 3).tolist()))
        if len(touched) > 2:
            raise ValueError(
                f"H: contact {a} couples {len(touched)} bodies {touched} (a contact couples at most two)"
            )
        # A contact with one body (or none) gets a second, untouched one: any other body
        # index, its Jacobian block zero.
        while len(touched) < 2:
            other = next(k for k in range(max(m, 2)) if k not in touched)
            touched.append(other)
        i, j = touched[0], touched[1]
        bodies[a] = (i, j)
        for r, c, v in zip(blk.row, blk.col, blk.data):
            side = 0 if c // 3 == i else 1
            jac[a, r, 3 * side + c % 3] += v
    return _native.Problem._from_jacobian_blocks(
        inv,
        _f64("v_free", v_free),
        bodies,
        jac,
        _f64("b", b),
        _per_contact("mu", mu, n),
        _per_contact("mu_r", mu_r, n),
        _per_contact("cohesion", cohesion, n),
        None if cap is None else _per_contact("cap", cap, n),
        rows,
    )


def from_delassus(W, q, mu, mu_r, cohesion, cap=None, rows=None):
    """Delassus form ``u = W r + q``: W (dn, dn) scipy.sparse or dense with d = 2 (rows n, t:
    Siconos fc2d) or 3 (n, t, r) rows per contact, q (n, d) or (dn,); mu, mu_r, cohesion per
    contact (cohesion is informational: already in q); cap, rows as in ``from_jacobian``."""
    Wc = _csr("W", W)
    qa = _f64("q", q)
    if Wc.shape[0] != Wc.shape[1]:
        raise ValueError(f"W: expected a square matrix, found shape {Wc.shape}")
    if qa.ndim == 2:
        n, d = qa.shape
    else:
        mu_a = _f64("mu", mu)
        if mu_a.ndim != 1 or len(mu_a) == 0 or Wc.shape[0] % len(mu_a):
            raise ValueError("q: give q as (n, d) or mu per contact to tell n")
        n = len(mu_a)
        d = Wc.shape[0] // n
    if Wc.shape[0] != d * n:
        raise ValueError(f"W: expected shape ({d * n}, {d * n}) for q of {n} contacts x {d}, found {Wc.shape}")
    return _native.Problem._from_delassus_csr(
        Wc.indptr.astype(_np.int64),
        Wc.indices.astype(_np.int64),
        _np.ascontiguousarray(Wc.data, dtype=_np.float64),
        d,
        qa,
        _per_contact("mu", mu, n),
        _per_contact("mu_r", mu_r, n),
        _per_contact("cohesion", cohesion, n),
        None if cap is None else _per_contact("cap", cap, n),
        rows,
    )


def delassus(self):
    """``(W, q)``: W as a (3n, 3n) scipy.sparse.csr_matrix (rows n, t, r per contact; absent
    rows and columns empty), q (n, 3)."""
    import scipy.sparse as sp

    ip, ix, data, q = self._delassus_csr()
    n = 3 * self.contacts
    return sp.csr_matrix((data, ix, ip), shape=(n, n)), q


def jacobian(self):
    """The Jacobian form as ``dict(H, inv_mass, v_free, b, bodies, jac)`` with H a (3n, 3m)
    scipy.sparse.csr_matrix; None for a Delassus-form problem."""
    import scipy.sparse as sp

    j = self._jacobian_arrays()
    if j is None:
        return None
    n, m = len(j["bodies"]), len(j["inv_mass"]) // 3
    rows, cols, vals = [], [], []
    for a in range(n):
        for side in range(2):
            body = j["bodies"][a, side]
            for r in range(3):
                for k in range(3):
                    rows.append(3 * a + r)
                    cols.append(3 * body + k)
                    vals.append(j["jac"][a, r, 3 * side + k])
    H = sp.csr_matrix((vals, (rows, cols)), shape=(3 * n, 3 * m))
    H.eliminate_zeros()
    j["H"] = H
    return j


