import { glMatrix, mat4 } from 'gl-matrix';

// gl-matrix defaults to Float32Array; this layer needs doubles (motion averaging is checked to 1e-9).
glMatrix.setMatrixArrayType(Array);

/** A 4x4 transform as row-major nested arrays: the form used at every API and file boundary. */
export type Mat4Rows = number[][];

/** Row-major nested 4x4 -> gl-matrix (column-major) mat4. */
export function mat4FromRows(rows: Mat4Rows): mat4 {
  if (rows.length !== 4 || rows.some((r) => r.length !== 4)) throw new Error('expected a 4x4 matrix');
  const m = mat4.create();
  for (let r = 0; r < 4; r++) for (let c = 0; c < 4; c++) m[c * 4 + r] = rows[r][c];
  return m;
}

/** gl-matrix (column-major) mat4 -> row-major nested 4x4. */
export function rowsFromMat4(m: mat4): Mat4Rows {
  return [0, 1, 2, 3].map((r) => [0, 1, 2, 3].map((c) => m[c * 4 + r]));
}
