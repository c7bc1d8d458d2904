/**
 * Display scale for the pair view: Reloc3r's translation is up to scale, so the viewer shows camera 2 with its
 * centre at unit distance from camera 1. Pure function on plain rows; the raw transform stays untouched.
 *
 * API
 *   unitBaseline(T_1from2: Mat4Rows): Mat4Rows   same rotation, translation scaled to length 1
 *                                                 (left at zero when it is shorter than 1e-12: a pure rotation)
 */
import type { Mat4Rows } from '../geometry/mat4.ts';

export function unitBaseline(T_1from2: Mat4Rows): Mat4Rows {
  if (T_1from2.length !== 4 || T_1from2.some((row) => row.length !== 4)) throw new Error('T_1from2 must be 4x4');
  const t = [T_1from2[0][3], T_1from2[1][3], T_1from2[2][3]];
  const n = Math.hypot(t[0], t[1], t[2]);
  if (!Number.isFinite(n)) throw new Error('T_1from2 has a non-finite translation');
  const k = n > 1e-12 ? 1 / n : 0;
  return T_1from2.map((row, r) => (r < 3 ? [row[0], row[1], row[2], row[3] * k] : [...row]));
}
