/**
 * Pure framing maths for the orbit camera (no DOM, no renderer): where to put the eye so that a bounding
 * sphere fits the view, and how to lay a ground grid under the content. Everything is in three.js world axes.
 *
 * API
 *   DEFAULT_VIEW_DIRECTION: Vector3                  from the target towards the eye: behind, above and right of camera 1
 *   frameSphere(center, radius, fovYDeg, aspect, fromDirection?, margin?): ViewFraming
 *   gridLayout(box: Box3): GridLayout
 *
 * Maths (frameSphere): a sphere of radius r seen from distance d subtends a half-angle asin(r / d). It fits when that
 * half-angle is at most the smaller half field of view, so d = r * margin / sin(min(fovY, fovX) / 2), with
 * fovX = 2 atan(aspect * tan(fovY / 2)). near/far leave room for orbit zoom between minDistance and maxDistance.
 */
import { Box3, MathUtils, Vector3 } from 'three';

export interface ViewFraming {
  /** Orbit target (the sphere centre). */
  target: Vector3;
  /** Eye position. */
  position: Vector3;
  distance: number;
  near: number;
  far: number;
  /** Orbit zoom limits matching near/far. */
  minDistance: number;
  maxDistance: number;
}

export interface GridLayout {
  /** Total edge length of the square grid. */
  size: number;
  divisions: number;
  /** Centre of the grid (its y is just under the content). */
  center: Vector3;
}

/** Eye direction for reset views: behind (+z), above (+y) and to the right (+x) of camera 1, which looks down -z. */
export const DEFAULT_VIEW_DIRECTION: Readonly<Vector3> = new Vector3(0.45, 0.5, 1).normalize();

const MIN_RADIUS = 1e-6;

export function frameSphere(
  center: Vector3,
  radius: number,
  fovYDeg: number,
  aspect: number,
  fromDirection: Readonly<Vector3> = DEFAULT_VIEW_DIRECTION,
  margin = 1.1,
): ViewFraming {
  if (!(fovYDeg > 0 && fovYDeg < 180)) throw new Error('fovYDeg must be in (0, 180)');
  if (!(aspect > 0)) throw new Error('aspect must be > 0');
  const r = Math.max(Number.isFinite(radius) ? radius : 0, MIN_RADIUS);
  const halfY = MathUtils.degToRad(fovYDeg) / 2;
  const halfX = Math.atan(aspect * Math.tan(halfY));
  const distance = (r * margin) / Math.sin(Math.min(halfX, halfY));
  const dir = new Vector3().copy(fromDirection);
  if (dir.lengthSq() === 0) dir.copy(DEFAULT_VIEW_DIRECTION);
  dir.normalize();
  const maxDistance = distance * 20;
  const minDistance = r * 0.05;
  return {
    target: center.clone(),
    position: center.clone().addScaledVector(dir, distance),
    distance,
    near: minDistance * 0.1,
    far: maxDistance + r * 2,
    minDistance,
    maxDistance,
  };
}

/** The 1-2-5 series step just at or above x (x > 0). */
function niceStep(x: number): number {
  const p = 10 ** Math.floor(Math.log10(x));
  for (const m of [1, 2, 5, 10]) if (m * p >= x) return m * p;
  return 10 * p;
}

/** A square grid just under the content's box, at least twice its largest extent, with 1-2-5 cell sizes. */
export function gridLayout(box: Box3): GridLayout {
  const b = box.isEmpty() ? new Box3(new Vector3(-0.5, -0.5, -0.5), new Vector3(0.5, 0.5, 0.5)) : box;
  const size = b.getSize(new Vector3());
  const extent = Math.max(size.x, size.z, size.y, MIN_RADIUS);
  const divisions = 10;
  const step = niceStep((extent * 2) / divisions);
  const c = b.getCenter(new Vector3());
  return { size: step * divisions, divisions, center: new Vector3(c.x, b.min.y - extent * 0.1, c.z) };
}
