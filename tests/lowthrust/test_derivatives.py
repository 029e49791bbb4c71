"""The paper's closed-form derivatives (Psi, R, D_y R) against hy.diff of H, and Psi against FD.

Tolerance 1e-12 relative (the closed forms and the symbolic derivatives are both exact).
"""

import numpy as np
import pytest

from lawden.lowthrust import elements as E
from lawden.lowthrust.derivatives import ElementKernel, SymbolicReference, paper_terms
from lawden.lowthrust.perturbations import J2
from lawden.lowthrust.system import PMPSystem

R = np.array([1.0, 0.2, 0.1])
V = np.array([-0.1, 0.9, 0.2])
T, C = 0.1, 0.5

# (element set, objective, eps, lam_m, J2?) -- lam_m chosen to land in each regime of f*
CASES = [
    ("cartesian", "time", 1.0, 0.1, True),
    ("cartesian", "energy", 1.0, 0.1, True),     # interior, eps = 1 (minimum energy)
    ("cartesian", "energy", 0.5, 0.9, True),     # interior
    ("cartesian", "fuel", 0.3, 0.99, True),     # saturated
    ("mee", "time", 1.0, 0.1, False),
    ("mee", "energy", 1.0, 0.1, False),
    ("keplerian", "energy", 1.0, 0.1, False),
    pytest.param("equinoctial", "energy", 1.0, 0.1, False, marks=pytest.mark.slow),
]


def _point(name, lam_m, seed=3):
    es = E.get(name)
    s = es.from_cartesian(R, V, 1.0)
    lam = np.random.default_rng(seed).normal(size=6)
    return np.r_[s, 0.9, lam, lam_m]


@pytest.mark.parametrize("name,objective,eps,lam_m,j2", CASES)
def test_paper_rhs_and_jacobian_equal_symbolic(name, objective, eps, lam_m, j2):
    system = PMPSystem.make(name, objective, (J2(1e-3, 0.5),) if j2 else ())
    ker = ElementKernel(system)
    ref = SymbolicReference(system)
    y = _point(name, lam_m)
    pars = [1.0, T, C, eps, 0.0]
    if objective == "energy":
        # put S = -0.3 eps (interior regime of f*, where the f* derivatives matter)
        psi = paper_terms(ker, y, T, C, eps, objective, pars).psi
        y[-1] = 1.0 - C / y[6] * psi + 0.3 * eps
    pt = paper_terms(ker, y, T, C, eps, objective, pars)
    R_sym, J_sym, H_sym = ref(y, pars)
    assert np.max(np.abs(pt.rhs - R_sym)) <= 1e-12 * np.max(np.abs(R_sym))
    assert np.max(np.abs(pt.jac - J_sym)) <= 1e-12 * np.max(np.abs(J_sym))
    assert abs(pt.H - H_sym) <= 1e-12 * max(1.0, abs(H_sym))
    if objective == "energy":
        assert abs(pt.f - 0.65) < 1e-9  # interior: f = (eps - S) / (2 eps) = 0.65


@pytest.mark.parametrize("name", ["cartesian", "mee"])
def test_psi_derivatives_symbolic_and_fd(name):
    system = PMPSystem.make(name, "energy")
    ker = ElementKernel(system)
    ref = SymbolicReference(system)
    y = _point(name, 0.1)
    pars = [1.0, T, C, 1.0, 0.0]
    pt = paper_terms(ker, y, T, C, 1.0, "energy", pars)
    n = 6
    psi, g, Hs = ref.psi_derivatives(y, pars)
    assert abs(pt.psi - psi) <= 1e-13 * psi
    grad = np.r_[pt.psi_s, pt.psi_l]
    hess = np.block([[pt.psi_ss, pt.psi_sl], [pt.psi_sl.T, pt.psi_ll]])
    assert np.allclose(grad, g, rtol=1e-12, atol=1e-12 * np.abs(g).max())
    assert np.allclose(hess, Hs, rtol=1e-12, atol=1e-12 * np.abs(Hs).max())
    # finite differences of Psi (1e-6 relative)
    idx = list(range(n)) + list(range(n + 1, 2 * n + 1))

    def psi_at(yy):
        return paper_terms(ker, yy, T, C, 1.0, "energy", pars).psi

    fd = []
    for i in idx:
        h = 1e-6
        e = np.zeros_like(y)
        e[i] = h
        fd.append((psi_at(y + e) - psi_at(y - e)) / (2 * h))
    assert np.allclose(grad, fd, rtol=1e-6, atol=1e-8)
