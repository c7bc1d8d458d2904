/**
 * 9D -> SO(3), exactly as the reference `PoseHead.svd_orthogonalize` (spec §1.8):
 * reshape row-major (M[i][j] = r[3i+j]), L2-normalise each row (F.normalize, eps 1e-12), take the SVD of Mᵀ,
 * Mᵀ = U S Vᵀ, and return R = V · diag(1, 1, det(V Uᵀ)) · Uᵀ: the nearest proper rotation to the row-normalised M.
 */
import { det3, multiply3, transpose3 } from './mat3.ts';
import type { Mat3Rows } from './mat4.ts';
import { svd3 } from './svd3.ts';

/** F.normalize's eps: a row is divided by max(|row|, eps). */
const NORMALIZE_EPS = 1e-12;

/** Raw 9D head output -> 3x3 rotation (rows). Computed in doubles. */
export function rotationFrom9D(r9: ArrayLike<number>): Mat3Rows {
  if (r9.length !== 9) throw new Error(`rotationFrom9D: expected 9 values, got ${r9.length}`);
  const M: Mat3Rows = [0, 1, 2].map((i) => {
    const row = [r9[3 * i], r9[3 * i + 1], r9[3 * i + 2]];
    const n = Math.max(Math.hypot(row[0], row[1], row[2]), NORMALIZE_EPS);
    return row.map((x) => x / n);
  });
  const { U, V } = svd3(transpose3(M));
  const d = det3(multiply3(V, transpose3(U))) < 0 ? -1 : 1;
  // V · diag(1, 1, d): negate V's last column when the correction applies.
  const Vd = V.map((row) => [row[0], row[1], d * row[2]]);
  return multiply3(Vd, transpose3(U));
}
