"""Gramians of extended observability matrices and the principal angles they give (numerics of subspace.py).

An *atom* is Γ(F, C) = [C; C F; C F²; ...] for a stable F (a model's A, or A - K C of its inverse
model). Everything here works on orthonormalised atoms Γ W, with W from the Cholesky factor of
the atom's own Gramian Γᵀ Γ (one Stein solve per atom). Cross Gramians between atoms of two
models solve X = Fᵀ X G + Cᵀ D; in the eigenbases F = V_F Λ V_F⁻¹, G = V_G M V_G⁻¹ the solution
is elementwise, (C V_F)ᴴ (D V_G) ⊘ (1 - λ̄ μᵀ), which is what lets a batch of pairs cost a few
small matrix products each. :func:`stein_blocks` is the direct joint Stein solve of one pair.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from gaitlab.errors import SubspaceError

if TYPE_CHECKING:
    from gaitlab.distances.subspace import SubspaceBasis

__all__ = [
    "BATCH_DOUBLES",
    "Atom",
    "ModalStack",
    "SubspaceError",
    "atom",
    "batch_size",
    "cross_grams",
    "modal_reduce",
    "reduce",
    "stein_blocks",
    "whitened_schur",
]


#: Relative jitter added to a numerically singular Gramian (a pole of one model on a zero of the other).
_JITTER = 1e-13


@dataclass(frozen=True)
class Atom:
    """Precomputed pieces of one atom Γ(F, C) with n columns."""

    eigenvalues: np.ndarray  # (n,) complex, the λ of F
    modal_outputs: np.ndarray  # (d, n) complex, C V
    modal_to_orthonormal: np.ndarray  # (n, n) complex, V⁻¹ W: Γ V R has orthonormal columns
    whitening: np.ndarray  # (n, n) real, W: Γ W has orthonormal columns
    eigvec_cond: float  # condition number of V


def atom(f: np.ndarray, c: np.ndarray) -> Atom:
    """Eigenbasis and orthonormalising matrices of Γ(f, c); ``f`` must be stable, Γ of full column rank.

    Raises:
        numpy.linalg.LinAlgError: Γ(f, c) does not have full column rank (unobservable pair).
    """
    lam, vec = np.linalg.eig(f)
    gram = scipy.linalg.solve_discrete_lyapunov(f.T, c.T @ c)  # Γᵀ Γ = fᵀ (Γᵀ Γ) f + cᵀ c
    gram = 0.5 * (gram + gram.T)
    whitening = np.linalg.inv(np.linalg.cholesky(gram)).T  # Wᵀ (Γᵀ Γ) W = I
    cond = float(np.linalg.cond(vec))
    modal_to_orthonormal = np.linalg.solve(vec, whitening) if np.isfinite(cond) else np.full_like(vec, np.nan)
    return Atom(lam, c @ vec, modal_to_orthonormal, whitening, cond)


@dataclass(frozen=True)
class ModalStack:
    """Modal data of N bases of one order n, stacked as contiguous real and imaginary parts.

    For each basis: λ = [λ(A), λ(A - K C)] (2n,), E = C V (d, 2n) and the block-diagonal
    R (2n, 2n) that maps modal coordinates onto orthonormalised atoms; ``self_grams`` are the
    (2n, 2n) Gramians of each basis's own [O Z], computed by :func:`cross_grams`.
    """

    lam_re: np.ndarray
    lam_im: np.ndarray
    e_re: np.ndarray  # (N, d, 2n)
    e_im: np.ndarray
    et_re: np.ndarray  # (N, 2n, d), transposes
    et_im: np.ndarray
    r_re: np.ndarray  # (N, 2n, 2n)
    r_im: np.ndarray
    rt_re: np.ndarray  # transposes
    rt_im: np.ndarray
    order: int
    self_grams: np.ndarray

    @classmethod
    def of(cls, bases: Sequence[SubspaceBasis]) -> ModalStack:
        orders = {b.order for b in bases}
        if len(orders) != 1:
            raise ValueError(f"a modal stack holds one order, got {sorted(orders)}")
        lam = np.stack([b.eigenvalues for b in bases])
        e = np.stack([b.modal_outputs for b in bases])
        r = np.stack([b.modal_to_orthonormal for b in bases])
        lam_re, lam_im, e_re, e_im, et_re, et_im, r_re, r_im, rt_re, rt_im = (
            np.ascontiguousarray(x) for m in (lam, e, _t(e), r, _t(r)) for x in (m.real, m.imag)
        )
        stack = cls(
            lam_re, lam_im, e_re, e_im, et_re, et_im, r_re, r_im, rt_re, rt_im, orders.pop(), np.empty(0)
        )
        idx = np.arange(len(bases))
        # the self-Gramians go through the same code as the pairs, so identical models give
        # bitwise identical blocks and exactly zero angles
        object.__setattr__(stack, "self_grams", cross_grams(stack, stack, idx, idx))
        return stack


def _t(a: np.ndarray) -> np.ndarray:
    return np.swapaxes(a, -1, -2)


def cross_grams(a: ModalStack, b: ModalStack, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """(P, 2n_a, 2n_b) inner products between the orthonormalised atoms [O Z] of a[i] and b[j].

    The modal Stein solution Y = (Eₐᴴ E_b) ⊘ (1 - λ̄ₐ λ_bᵀ) is mapped to the orthonormal bases,
    Re(Rₐᴴ Y R_b), all in real arithmetic on contiguous arrays.
    """
    ar, ai, br, bi = (
        a.lam_re[i][:, :, None],
        a.lam_im[i][:, :, None],
        b.lam_re[j][:, None, :],
        b.lam_im[j][:, None, :],
    )
    w_re = 1.0 - (ar * br + ai * bi)  # 1 - conj(λa) λb
    w_im = ai * br - ar * bi
    norm = w_re * w_re + w_im * w_im
    eta_re, eta_im, eb_re, eb_im = a.et_re[i], a.et_im[i], b.e_re[j], b.e_im[j]
    p_re = eta_re @ eb_re + eta_im @ eb_im  # Eaᴴ Eb
    p_im = eta_re @ eb_im - eta_im @ eb_re
    y_re = (p_re * w_re + p_im * w_im) / norm  # (Eaᴴ Eb) / w
    y_im = (p_im * w_re - p_re * w_im) / norm
    rb_re, rb_im, ra_re, ra_im = b.r_re[j], b.r_im[j], a.r_re[i], a.r_im[i]
    forward = a.rt_re[i] @ (y_re @ rb_re - y_im @ rb_im) + a.rt_im[i] @ (y_re @ rb_im + y_im @ rb_re)
    yt_re, yt_im = _t(y_re), _t(y_im)  # Yᴴ = yt_re - i yt_im
    backward = b.rt_re[j] @ (yt_re @ ra_re + yt_im @ ra_im) + b.rt_im[j] @ (yt_re @ ra_im - yt_im @ ra_re)
    # averaging with the transposed mirror image makes cross_grams(b, a) == cross_grams(a, b)ᵀ exactly
    return 0.5 * (forward + _t(backward))


#: Doubles per working array of a batch (96 KiB): below glibc's default mmap threshold, so the
#: ~50 temporaries of a batch reuse heap memory instead of faulting in fresh pages, and stay in cache.
BATCH_DOUBLES = 12288


def batch_size(n_a: int, n_b: int) -> int:
    """Pairs per batch for orders n_a, n_b (48 for two order-8 models)."""
    return max(8, BATCH_DOUBLES // (4 * max(n_a, n_b) ** 2))


def modal_reduce(a: ModalStack, b: ModalStack, i: np.ndarray, j: np.ndarray, what: str) -> np.ndarray:
    """:func:`reduce` of the pairs (a[i], b[j]), in batches of :func:`batch_size` pairs."""
    out = []
    size = batch_size(a.order, b.order)
    for start in range(0, len(i), size):
        ic, jc = i[start : start + size], j[start : start + size]
        h = whitened_schur(a.self_grams[ic], b.self_grams[jc], cross_grams(a, b, ic, jc), a.order, b.order)
        out.append(reduce(h, what))
    return np.concatenate(out) if out else np.empty((0, a.order + b.order) if what == "sines2" else 0)


def stein_blocks(b1: SubspaceBasis, b2: SubspaceBasis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S₁, S₂, X) of one pair from the joint Stein equation of [O₁ Z₁ O₂ Z₂], each with a batch axis of 1."""
    f = scipy.linalg.block_diag(b1.A, b1.A - b1.K @ b1.C, b2.A, b2.A - b2.K @ b2.C)
    c = np.hstack([b1.C, b1.C, b2.C, b2.C])
    joint = scipy.linalg.solve_discrete_lyapunov(f.T, c.T @ c)
    w = scipy.linalg.block_diag(b1.state_to_orthonormal, b2.state_to_orthonormal)
    joint = w.T @ (0.5 * (joint + joint.T)) @ w
    k1 = 2 * b1.order
    return joint[None, :k1, :k1], joint[None, k1:, k1:], joint[None, :k1, k1:]


def whitened_schur(s_a: np.ndarray, s_b: np.ndarray, x: np.ndarray, n_a: int, n_b: int) -> np.ndarray:
    """H = G_QQ^-½ (G_QQ - G_QP G_PP⁻¹ G_PQ) G_QQ^-½ for P = [O_a Z_b], Q = [O_b Z_a]; eig(H) = sin²θ.

    Args:
        s_a: (P, 2n_a, 2n_a) Gramians of [O_a Z_a]; s_b likewise; x: (P, 2n_a, 2n_b) cross
            Gramians [O_a Z_a]ᵀ [O_b Z_b]. (G_QQ^-½ stands for the Cholesky factor's inverse.)
    """
    oa, za, ob, zb = slice(0, n_a), slice(n_a, 2 * n_a), slice(0, n_b), slice(n_b, 2 * n_b)
    g_pp = _blocks(s_a[:, oa, oa], x[:, oa, zb], _t(x[:, oa, zb]), s_b[:, zb, zb])
    g_qq = _blocks(s_b[:, ob, ob], _t(x[:, za, ob]), x[:, za, ob], s_a[:, za, za])
    g_pq = _blocks(x[:, oa, ob], s_a[:, oa, za], s_b[:, zb, ob], _t(x[:, za, zb]))
    d1, d2 = g_pq - g_pp, g_qq - g_pp
    y1 = _tril_inverse(_cholesky(g_pp)) @ d1
    schur = d2 - d1 - _t(d1) - _t(y1) @ y1
    l_q_inv = _tril_inverse(_cholesky(g_qq))
    h = l_q_inv @ schur @ _t(l_q_inv)
    return 0.5 * (h + _t(h))


def reduce(h: np.ndarray, what: str) -> np.ndarray:
    """From a stack of H: ``"sines2"`` (P, k) ascending, or the ``"gap"``, ``"frobenius"``, ``"martin"`` distance (P,)."""
    if what == "frobenius":  # Σ sin² is the trace: no eigenvalues needed
        return np.sqrt(2.0 * np.clip(np.trace(h, axis1=-2, axis2=-1), 0.0, None))
    if what == "martin":  # -Σ ln cos² = -ln det(I - H)
        sign, logdet = np.linalg.slogdet(np.eye(h.shape[-1]) - h)
        return np.where(sign > 0, np.sqrt(np.clip(0.0 - logdet, 0.0, None)), np.inf)
    sines2 = np.clip(np.linalg.eigvalsh(h), 0.0, 1.0)
    return np.sqrt(sines2[:, -1]) if what == "gap" else sines2


def _blocks(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    top = np.concatenate([a, b], axis=-1)
    return np.concatenate([top, np.concatenate([c, d], axis=-1)], axis=-2)


def _cholesky(g: np.ndarray) -> np.ndarray:
    """Batched lower Cholesky factors; a numerically singular Gramian gets a tiny diagonal jitter."""
    try:
        return np.linalg.cholesky(g)
    except np.linalg.LinAlgError:
        out = np.empty_like(g)
        eye = np.eye(g.shape[-1])
        for p, m in enumerate(g):
            scale = float(np.max(np.diag(m)))
            for jitter in _JITTER * 10.0 ** np.arange(8):
                try:
                    out[p] = np.linalg.cholesky(m + jitter * scale * eye)
                    break
                except np.linalg.LinAlgError:
                    continue
            else:
                raise SubspaceError(
                    f"a Gramian of a pair of models is not positive semi-definite (smallest eigenvalue "
                    f"{np.linalg.eigvalsh(m)[0]:.3g}); the models are too ill-conditioned to compare"
                ) from None
        return out


def _tril_inverse(lower: np.ndarray) -> np.ndarray:
    """Inverses of a batch of lower-triangular matrices, by recursive 2 x 2 blocking.

    [[A, 0], [C, D]]⁻¹ = [[A⁻¹, 0], [-D⁻¹ C A⁻¹, D⁻¹]]; equal halves are inverted as one batch,
    so a 16 x 16 batch takes four levels of small matrix products.
    """
    k = lower.shape[-1]
    if k == 1:
        return 1.0 / lower
    h = (k + 1) // 2
    a, c, d = lower[:, :h, :h], lower[:, h:, :h], lower[:, h:, h:]
    if k == 2 * h:
        both = _tril_inverse(np.concatenate([a, d]))
        a_inv, d_inv = both[: len(lower)], both[len(lower) :]
    else:
        a_inv, d_inv = _tril_inverse(a), _tril_inverse(d)
    out = np.zeros_like(lower)
    out[:, :h, :h] = a_inv
    out[:, h:, h:] = d_inv
    out[:, h:, :h] = -(d_inv @ c @ a_inv)
    return out
