/** Hand-made poses and scenes (motion averaging, viewer, API): rotations about one axis and exact network heads. */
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

/** A pose in rows: rotation about the OpenCV y axis by `deg`, then translation `t`. */
export function yawPose(deg: number, t: readonly [number, number, number]): Mat4Rows {
  const R = rotY(deg);
  return [
    [...R[0], t[0]],
    [...R[1], t[1]],
    [...R[2], t[2]],
    [0, 0, 0, 1],
  ];
}

/** The head an exact network would give, T_dbFromQuery = inv(db) · query, its translation scaled (up to scale). */
export function exactHead(dbCamToWorld: Mat4Rows, queryCamToWorld: Mat4Rows, scale: number): Mat4Rows {
  return multiply4(invertRigid(dbCamToWorld), queryCamToWorld).map((row, r) =>
    row.map((v, c) => (c === 3 && r < 3 ? v * scale : v)),
  );
}
