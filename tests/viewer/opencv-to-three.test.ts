import { Matrix3, Matrix4, PerspectiveCamera, Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import type { Mat4Rows } from '../../src/geometry/mat4.ts';
import { threeMatrixFromCamToWorld, threePointFromOpenCvWorld } from '../../src/viewer/opencv-to-three.ts';
import { yawPose } from '../support/synthetic-poses.ts';

type V3 = [number, number, number];

/** OpenCV-side maths, written here independently of the code under test: camToWorld applied to a camera-local point. */
function applyRows(T: Mat4Rows, p: V3): V3 {
  return [0, 1, 2].map((r) => T[r][0] * p[0] + T[r][1] * p[1] + T[r][2] * p[2] + T[r][3]) as V3;
}

function translation(t: V3): Mat4Rows {
  return yawPose(0, t);
}

/** A three.js camera placed with the converted matrix (what the viewer does for every frustum). */
function cameraAt(m: Matrix4): PerspectiveCamera {
  const cam = new PerspectiveCamera(60, 4 / 3, 0.01, 100);
  cam.matrixAutoUpdate = false;
  cam.matrix.copy(m);
  cam.matrixWorld.copy(m);
  cam.matrixWorldInverse.copy(m).invert();
  return cam;
}

/** Project an OpenCV world point into a three.js camera: NDC x/y, and whether it lies in front (view-space z < 0). */
function look(cam: PerspectiveCamera, pCv: V3): { x: number; y: number; inFront: boolean } {
  const world = threePointFromOpenCvWorld(pCv);
  const view = world.clone().applyMatrix4(cam.matrixWorldInverse);
  const ndc = world.clone().project(cam);
  return { x: ndc.x, y: ndc.y, inFront: view.z < 0 };
}

const identity: Mat4Rows = translation([0, 0, 0]);

describe('threeMatrixFromCamToWorld', () => {
  it('maps camera 1 (identity) to the identity: camera 1 looks down three.js -z with y up', () => {
    const m = threeMatrixFromCamToWorld(identity);
    // `x + 0` folds -0 into 0 (the axis flips leave signed zeros; they are the same transform).
    expect(Array.from(m.elements, (x) => x + 0)).toEqual(new Matrix4().elements);
  });

  it('a camera 1 m forward along OpenCV +z appears in front of camera 1 in its three.js view direction', () => {
    const cam1 = threeMatrixFromCamToWorld(identity);
    const viewDir1 = new Vector3(0, 0, -1).transformDirection(cam1);
    const centre2 = new Vector3().setFromMatrixPosition(threeMatrixFromCamToWorld(translation([0, 0, 1])));
    expect(centre2.dot(viewDir1)).toBeCloseTo(1, 12);
    const seen = look(cameraAt(cam1), [0, 0, 1]);
    expect(seen.inFront).toBe(true);
    expect(seen.x).toBeCloseTo(0, 12);
    expect(seen.y).toBeCloseTo(0, 12);
  });

  it('right stays right and down stays down on screen', () => {
    const cam1 = cameraAt(threeMatrixFromCamToWorld(identity));
    const right = look(cam1, [0.5, 0, 3]);
    expect(right.inFront).toBe(true);
    expect(right.x).toBeGreaterThan(0.1);
    expect(Math.abs(right.y)).toBeLessThan(1e-12);
    const down = look(cam1, [0, 0.5, 3]);
    expect(down.inFront).toBe(true);
    expect(down.y).toBeLessThan(-0.1);
    expect(Math.abs(down.x)).toBeLessThan(1e-12);
    // OpenCV +y (down) is three.js -y: below camera 1 in a y-up world.
    expect(threePointFromOpenCvWorld([0, 1, 0]).y).toBe(-1);
    expect(threePointFromOpenCvWorld([1, 0, 0]).x).toBe(1);
  });

  it('a turned and moved camera sees, in three.js, what its OpenCV pose says it sees', () => {
    // Camera 2 is turned 90 deg about OpenCV y: its forward axis (third column) is world +x (right of camera 1).
    const T = yawPose(90, [0.3, -0.2, 2]);
    const cam2 = cameraAt(threeMatrixFromCamToWorld(T));
    const viewDir2 = new Vector3(0, 0, -1).transformDirection(cam2.matrixWorld);
    expect(viewDir2.x).toBeCloseTo(1, 12); // looks to the right of camera 1, in the three.js world too
    const ahead = look(cam2, applyRows(T, [0, 0, 4]));
    expect(ahead.inFront).toBe(true);
    expect(ahead.x).toBeCloseTo(0, 12);
    expect(ahead.y).toBeCloseTo(0, 12);
    const right = look(cam2, applyRows(T, [0.6, 0, 4]));
    expect(right.x).toBeGreaterThan(0.1);
    const down = look(cam2, applyRows(T, [0, 0.6, 4]));
    expect(down.y).toBeLessThan(-0.1);
    const behind = look(cam2, applyRows(T, [0, 0, -4]));
    expect(behind.inFront).toBe(false);
  });

  it('keeps a rigid motion (det +1) whose centre is the converted OpenCV centre', () => {
    // A general rotation Rx(0.3) * Ry(-1.1) * Rz(2.0), built with three's rotation helpers on the OpenCV side.
    const rot = new Matrix4()
      .makeRotationX(0.3)
      .multiply(new Matrix4().makeRotationY(-1.1))
      .multiply(new Matrix4().makeRotationZ(2));
    const e = rot.elements; // column-major
    const t: V3 = [1.5, -0.25, 3];
    const rows: Mat4Rows = [
      [e[0], e[4], e[8], t[0]],
      [e[1], e[5], e[9], t[1]],
      [e[2], e[6], e[10], t[2]],
      [0, 0, 0, 1],
    ];
    const m = threeMatrixFromCamToWorld(rows);
    expect(new Matrix3().setFromMatrix4(m).determinant()).toBeCloseTo(1, 12);
    const centre = new Vector3().setFromMatrixPosition(m);
    expect(centre.toArray()).toEqual([1.5, 0.25, -3]);
    // Every OpenCV camera-local point lands where camToWorld then the world axis change puts it.
    const local: V3 = [0.2, -0.7, 1.3];
    const viaThree = new Vector3(local[0], -local[1], -local[2]).applyMatrix4(m);
    const viaCv = threePointFromOpenCvWorld(applyRows(rows, local));
    expect(viaThree.distanceTo(viaCv)).toBeLessThan(1e-12);
  });

  it('rejects malformed input', () => {
    expect(() => threeMatrixFromCamToWorld([[1, 0, 0]])).toThrow(/4x4/);
    const bad = translation([0, Number.NaN, 0]);
    expect(() => threeMatrixFromCamToWorld(bad)).toThrow(/non-finite/);
  });
});
