/**
 * The one and only change from OpenCV camera axes to three.js axes.
 *
 * API
 *   threeMatrixFromCamToWorld(camToWorld: Mat4Rows): THREE.Matrix4
 *   threePointFromOpenCvWorld(p: readonly [number, number, number]): THREE.Vector3
 *
 * Conventions
 *   OpenCV camera axes (used everywhere in src/): x right, y down, z forward (the viewing direction).
 *   three.js camera axes: x right, y up, the camera looks down its local -z.
 *   The world is the OpenCV frame of camera 1 (keyframe A); the three.js world shows that same frame with y up,
 *   so camera 1 sits at the origin looking down three.js -z, exactly like an untransformed THREE.PerspectiveCamera.
 *
 * Maths
 *   Both changes of axes, world and camera-local, are the same reflection pair
 *     F = diag(1, -1, -1, 1)        (flip y and z; F = F^-1 = F^T, det of its 3x3 block = +1, a 180 deg turn about x)
 *   A point in three.js world coordinates is  X_three = F X_cv.
 *   An object whose local frame uses three.js camera axes maps local -> world by
 *     M = F * camToWorld * F,    i.e.  R_three = F R F  and  t_three = F t.
 *   Read right to left: three.js camera-local -> OpenCV camera-local (F), OpenCV camera -> OpenCV world
 *   (camToWorld), OpenCV world -> three.js world (F). Because F is a proper rotation, M stays a rigid motion
 *   (det +1) and a THREE.PerspectiveCamera given M looks through the same camera the OpenCV pose describes.
 *   For camToWorld = I (camera 1) the result is the identity.
 */
import { Matrix4, Vector3 } from 'three';
import type { Mat4Rows } from '../geometry/mat4.ts';

/** The axis change F = diag(1, -1, -1, 1), applied on both sides. */
const FLIP_Y_Z = [1, -1, -1, 1] as const;

/**
 * The matrix (local -> three.js world) of an object built in three.js camera axes (looks down -z, y up)
 * and placed at an OpenCV camera-to-world pose. Row-major input, as at every API boundary.
 */
export function threeMatrixFromCamToWorld(camToWorld: Mat4Rows): Matrix4 {
  if (camToWorld.length !== 4 || camToWorld.some((row) => row.length !== 4)) {
    throw new Error('camToWorld must be a 4x4 row-major matrix');
  }
  if (camToWorld.some((row) => row.some((v) => !Number.isFinite(v)))) {
    throw new Error('camToWorld has a non-finite entry');
  }
  const m = new Matrix4();
  // (F A F)[r][c] = F[r] * A[r][c] * F[c] for diagonal F. Matrix4.set takes row-major arguments.
  const e: number[] = [];
  for (let r = 0; r < 4; r++) for (let c = 0; c < 4; c++) e.push(FLIP_Y_Z[r] * camToWorld[r][c] * FLIP_Y_Z[c]);
  m.set(e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8], e[9], e[10], e[11], e[12], e[13], e[14], e[15]);
  return m;
}

/** A point given in OpenCV world coordinates (camera 1's frame), in three.js world coordinates: F X. */
export function threePointFromOpenCvWorld(p: readonly [number, number, number]): Vector3 {
  return new Vector3(p[0] * FLIP_Y_Z[0], p[1] * FLIP_Y_Z[1], p[2] * FLIP_Y_Z[2]);
}
