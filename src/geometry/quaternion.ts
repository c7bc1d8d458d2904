/**
 * Rotation matrix <-> unit quaternion, reproducing scipy's `Rotation.from_matrix(...).as_quat()` and
 * `Rotation.from_quat(...).as_matrix()` (scipy 1.17, the version the golden data came from).
 *
 * Quaternions are (x, y, z, w), scalar last, as scipy and the TUM format order them.
 *
 * Sign rule (this matters: the reference's rotation "median" is element-wise over these quaternions with no
 * hemisphere alignment, spec §4): scipy uses Shepperd's method with choice = argmax([m00, m11, m22, trace])
 * (first index on ties); the chosen component is computed as a positive number. Since
 * 4x² = 1 - tr + 2 m00 (and so on) and 4w² = 1 + tr, that is the component of largest magnitude, so the result is
 * "largest |component| positive, ties to x, y, z, w in that order". gl-matrix's `quat.fromMat3` picks signs
 * differently, hence this module.
 */
import { det3, multiply3, transpose3 } from './mat3.ts';
import type { Mat3Rows } from './mat4.ts';
import { svd3 } from './svd3.ts';

export type QuatXYZW = [number, number, number, number];

/** scipy 1.17 projects a matrix onto SO(3) first when its Gram matrix is off by more than this. */
const ORTHOGONALITY_TOL = 1e-12;

/** The nearest proper rotation to M (polar factor with reflection correction), through the SVD. */
export function nearestRotation(M: Mat3Rows): Mat3Rows {
  const { U, V } = svd3(M);
  const d = det3(multiply3(U, transpose3(V))) < 0 ? -1 : 1;
  const Ud = U.map((row) => [row[0], row[1], d * row[2]]);
  return multiply3(Ud, transpose3(V));
}

function isOrthogonal(M: Mat3Rows): boolean {
  const G = multiply3(transpose3(M), M);
  for (let r = 0; r < 3; r++) {
    for (let c = 0; c < 3; c++) if (Math.abs(G[r][c] - (r === c ? 1 : 0)) > ORTHOGONALITY_TOL) return false;
  }
  return det3(M) > 0;
}

/** scipy `Rotation.from_matrix(R).as_quat()`: (x, y, z, w), unit norm, scipy's sign. Accepts 3x3 or 4x4. */
export function quatFromMatrix(R: number[][]): QuatXYZW {
  let m: Mat3Rows = [0, 1, 2].map((r) => [R[r][0], R[r][1], R[r][2]]);
  if (m.some((row) => row.some((x) => !Number.isFinite(x)))) throw new Error('quatFromMatrix: non-finite entry');
  if (!isOrthogonal(m)) m = nearestRotation(m);
  const trace = m[0][0] + m[1][1] + m[2][2];
  const decision = [m[0][0], m[1][1], m[2][2], trace];
  let choice = 0;
  for (let k = 1; k < 4; k++) if (decision[k] > decision[choice]) choice = k;
  const q: QuatXYZW = [0, 0, 0, 0];
  if (choice !== 3) {
    const i = choice;
    const j = (i + 1) % 3;
    const k = (j + 1) % 3;
    q[i] = 1 - trace + 2 * m[i][i];
    q[j] = m[j][i] + m[i][j];
    q[k] = m[k][i] + m[i][k];
    q[3] = m[k][j] - m[j][k];
  } else {
    q[0] = m[2][1] - m[1][2];
    q[1] = m[0][2] - m[2][0];
    q[2] = m[1][0] - m[0][1];
    q[3] = 1 + trace;
  }
  const n = Math.hypot(q[0], q[1], q[2], q[3]);
  return [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
}

/** scipy `Rotation.from_quat(q).as_matrix()`: normalises q (x, y, z, w) first. Throws on a zero quaternion. */
export function matrixFromQuat(qIn: ArrayLike<number>): Mat3Rows {
  const n = Math.hypot(qIn[0], qIn[1], qIn[2], qIn[3]);
  if (!(n > 0) || !Number.isFinite(n)) throw new Error('matrixFromQuat: zero or non-finite quaternion');
  const x = qIn[0] / n;
  const y = qIn[1] / n;
  const z = qIn[2] / n;
  const w = qIn[3] / n;
  const x2 = x * x;
  const y2 = y * y;
  const z2 = z * z;
  const w2 = w * w;
  const xy = x * y;
  const zw = z * w;
  const xz = x * z;
  const yw = y * w;
  const yz = y * z;
  const xw = x * w;
  return [
    [x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)],
    [2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)],
    [2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2],
  ];
}

/**
 * Applies scipy's sign rule to any quaternion (e.g. one from gl-matrix): returns ±q such that the component of
 * largest magnitude is positive, ties going to the first of x, y, z, w.
 */
export function canonicalSign(q: ArrayLike<number>): QuatXYZW {
  let k = 0;
  for (let i = 1; i < 4; i++) if (Math.abs(q[i]) > Math.abs(q[k])) k = i;
  const s = q[k] < 0 ? -1 : 1;
  return [s * q[0], s * q[1], s * q[2], s * q[3]];
}
