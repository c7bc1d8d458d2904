/**
 * SVD of small dense matrices in doubles: one-sided (Hestenes) Jacobi, written here on purpose.
 *
 * Why our own: gl-matrix has no SVD or eigen-decomposition at all, and the JS numeric libraries that have one
 * (numeric.js, svd-js, ml-matrix) are either unmaintained for years, or a large general package whose Golub–Kahan
 * path gives no guarantee on tiny singular values. What this layer needs is small and fixed: a 3x3 SVD for
 * the 9D rotation (reference `svd_orthogonalize`) and an (3n)x3 SVD for the ray-intersection pseudo-inverse
 * (reference `camera_center_triangulation`). One-sided Jacobi is short, has no convergence subtleties, and is
 * accurate to a few ulps even for small singular values (high relative accuracy), which the degeneracy measure
 * relies on.
 *
 * Method: orthogonalise the columns of G = A by plane rotations, accumulating V, until every pair of columns
 * is orthogonal to working precision. Then A V = G, the singular values are the column norms of G, and
 * U = G / sigma column-wise.
 */
import type { Mat3Rows } from './mat4.ts';

export interface Svd {
  /** m x n, orthonormal columns (columns for zero singular values are completed when m === n). */
  U: number[][];
  /** n singular values, descending, >= 0. */
  S: number[];
  /** n x n orthogonal: A = U diag(S) Vᵀ. */
  V: number[][];
}

/** Relative orthogonality at which a pair of columns counts as converged (a few ulps). */
const ORTHOGONALITY_TOL = 1e-15;
const MAX_SWEEPS = 64;

/**
 * Thin SVD of an m x n row-major matrix with m >= n: A = U diag(S) Vᵀ, S descending.
 * Throws on non-finite input (a NaN would otherwise spin the sweeps without converging).
 */
export function svdJacobi(A: number[][]): Svd {
  const m = A.length;
  const n = m > 0 ? A[0].length : 0;
  if (m === 0 || n === 0) throw new Error('svdJacobi: empty matrix');
  if (m < n) throw new Error(`svdJacobi: needs rows >= columns, got ${m}x${n}`);
  // cols[j] is column j of G (copied so the input is never modified).
  const cols: number[][] = [];
  for (let j = 0; j < n; j++) {
    const col = new Array<number>(m);
    for (let i = 0; i < m; i++) {
      const v = A[i][j];
      if (!Number.isFinite(v)) throw new Error('svdJacobi: matrix has a non-finite entry');
      col[i] = v;
    }
    cols.push(col);
  }
  // vcols[j] is column j of V.
  const vcols: number[][] = [];
  for (let j = 0; j < n; j++) vcols.push(Array.from({ length: n }, (_, i) => (i === j ? 1 : 0)));

  for (let sweep = 0; sweep < MAX_SWEEPS; sweep++) {
    let rotated = false;
    for (let p = 0; p < n - 1; p++) {
      for (let q = p + 1; q < n; q++) {
        const gp = cols[p];
        const gq = cols[q];
        let alpha = 0;
        let beta = 0;
        let gamma = 0;
        for (let i = 0; i < m; i++) {
          alpha += gp[i] * gp[i];
          beta += gq[i] * gq[i];
          gamma += gp[i] * gq[i];
        }
        if (gamma === 0 || Math.abs(gamma) <= ORTHOGONALITY_TOL * Math.sqrt(alpha * beta)) continue;
        rotated = true;
        // Rotation that zeroes the (p,q) entry of GᵀG; t is the smaller root, so |angle| <= pi/4.
        const zeta = (beta - alpha) / (2 * gamma);
        const t = (zeta >= 0 ? 1 : -1) / (Math.abs(zeta) + Math.sqrt(1 + zeta * zeta));
        const c = 1 / Math.sqrt(1 + t * t);
        const s = c * t;
        for (let i = 0; i < m; i++) {
          const a = gp[i];
          const b = gq[i];
          gp[i] = c * a - s * b;
          gq[i] = s * a + c * b;
        }
        const vp = vcols[p];
        const vq = vcols[q];
        for (let i = 0; i < n; i++) {
          const a = vp[i];
          const b = vq[i];
          vp[i] = c * a - s * b;
          vq[i] = s * a + c * b;
        }
      }
    }
    if (!rotated) break;
  }

  const sigma = cols.map((g) => Math.hypot(...g));
  const order = sigma.map((_, j) => j).sort((a, b) => sigma[b] - sigma[a]);
  const S = order.map((j) => sigma[j]);
  const ucols: (number[] | null)[] = order.map((j) => (sigma[j] > 0 ? cols[j].map((x) => x / sigma[j]) : null));
  if (m === n) completeBasis(ucols, m);
  const U: number[][] = [];
  for (let i = 0; i < m; i++) U.push(order.map((_, k) => ucols[k]?.[i] ?? 0));
  const V: number[][] = [];
  for (let i = 0; i < n; i++) V.push(order.map((j) => vcols[j][i]));
  return { U, S, V };
}

/** Fills null columns with unit vectors orthogonal to the others (Gram–Schmidt on the standard basis). */
function completeBasis(ucols: (number[] | null)[], m: number): void {
  for (let k = 0; k < ucols.length; k++) {
    if (ucols[k] !== null) continue;
    let best: number[] | null = null;
    let bestNorm = 0;
    for (let e = 0; e < m; e++) {
      const v = Array.from({ length: m }, (_, i) => (i === e ? 1 : 0));
      for (const u of ucols) {
        if (!u) continue;
        let d = 0;
        for (let i = 0; i < m; i++) d += u[i] * v[i];
        for (let i = 0; i < m; i++) v[i] -= d * u[i];
      }
      const nv = Math.hypot(...v);
      if (nv > bestNorm) {
        bestNorm = nv;
        best = v.map((x) => x / nv);
      }
    }
    ucols[k] = best;
  }
}

/** Full SVD of a 3x3 matrix: A = U diag(S) Vᵀ with U, V orthogonal (det ±1), S descending. */
export function svd3(A: Mat3Rows): Svd {
  if (A.length !== 3 || A.some((r) => r.length !== 3)) throw new Error('svd3: expected a 3x3 matrix');
  return svdJacobi(A);
}

export interface LeastSquares {
  /** The minimum-norm least-squares solution of A x = b (singular values below the cut-off count as 0). */
  x: number[];
  /** Singular values of A, descending. */
  S: number[];
  /** How many singular values were used (numerical rank). */
  rank: number;
}

/**
 * x = pinv(A) b = V diag(1/S) Uᵀ b through the SVD, with singular values <= rcond * S[0] treated as zero
 * (so the result is always finite; numpy's `pinv` does the same with its `rcond`). The reference inverts every
 * singular value, which gives inf/NaN when A is exactly rank-deficient.
 */
export function solveLeastSquares(A: number[][], b: ArrayLike<number>, rcond = 1e-12): LeastSquares {
  if (b.length !== A.length) throw new Error('solveLeastSquares: b has the wrong length');
  const { U, S, V } = svdJacobi(A);
  const n = S.length;
  const x = new Array<number>(n).fill(0);
  const cut = rcond * S[0];
  let rank = 0;
  for (let k = 0; k < n; k++) {
    if (!(S[k] > cut)) continue;
    rank++;
    let ub = 0;
    for (let i = 0; i < A.length; i++) ub += U[i][k] * b[i];
    const w = ub / S[k];
    for (let i = 0; i < n; i++) x[i] += V[i][k] * w;
  }
  return { x, S, rank };
}
