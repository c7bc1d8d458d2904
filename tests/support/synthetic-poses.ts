/** Hand-made scenes for the motion-averaging tests: rotations about one axis and exact network heads. */
import { invertRigid, multiply4, type Mat4Rows } from '../../src/geometry/mat4.ts';

const rad = (deg: number): number => (deg * Math.PI) / 180;

/** Rotation about the OpenCV y axis (down) by `deg`. */
export const rotY = (deg: number): number[][] => [
  [Math.cos(rad(deg)), 0, Math.sin(rad(deg))],
  [0, 1, 0],
  [-Math.sin(rad(deg)), 0, Math.cos(rad(deg))],
];

/** Rotation about the OpenCV x axis (right) by `deg`. */
export const rotX = (deg: number): number[][] => [
  [1, 0, 0],
  [0, Math.cos(rad(deg)), -Math.sin(rad(deg))],
  [0, Math.sin(rad(deg)), Math.cos(rad(deg))],
];

/** The head an exact network would give, T_dbFromQuery = inv(db) · query, its translation scaled (up to scale). */
export function exactHead(dbCamToWorld: Mat4Rows, queryCamToWorld: Mat4Rows, scale: number): Mat4Rows {
  return multiply4(invertRigid(dbCamToWorld), queryCamToWorld).map((row, r) =>
    row.map((v, c) => (c === 3 && r < 3 ? v * scale : v)),
  );
}
