/**
 * What motion averaging did for one localized frame, drawn into a trajectory scene: each database camera's ray
 * (from its centre along its predicted direction, as a full line through and past the least-squares centre), the
 * centre itself, the perpendicular from the centre to each ray, and each rotation candidate as a small OpenCV axes
 * triad at the centre (x red, y green, z blue, each candidate's own shade). A ray the averaging left out (robust
 * inlier selection) is dashed. Input is plain data in OpenCV world coordinates (the scene's world: keyframe A's
 * camera, or a database's frame); opencv-to-three.ts converts.
 */
import {
  BufferGeometry,
  Float32BufferAttribute,
  Group,
  LineBasicMaterial,
  LineDashedMaterial,
  LineSegments,
  Mesh,
  MeshBasicMaterial,
  SphereGeometry,
  type Vector3,
} from 'three';
import type { Mat3Rows } from '../geometry/mat4.ts';
import { threePointFromOpenCvWorld } from './opencv-to-three.ts';

export interface MotionOverlayRay {
  /** Database camera centre (OpenCV world). */
  origin: number[];
  /** Unit direction (OpenCV world). */
  direction: number[];
  color: number;
  /** Left out of the averaging (drawn dashed). */
  outlier?: boolean;
}

export interface MotionOverlayData {
  rays: MotionOverlayRay[];
  /** The least-squares centre (OpenCV world). */
  centre: number[];
  /** The query's rotation as each database view predicts it (camera-to-world rotation). */
  rotationCandidates: { rotation: Mat3Rows; color: number }[];
  /** Length of each candidate's axes, world units. */
  axesLength: number;
}

export const MOTION_OVERLAY_COLORS = { centre: 0xffffff, perpendicular: 0xffd60a } as const;

const v3 = (p: readonly number[]): Vector3 => threePointFromOpenCvWorld([p[0], p[1], p[2]]);

function segments(points: Vector3[], color: number | number[][]): LineSegments<BufferGeometry, LineBasicMaterial> {
  const geometry = new BufferGeometry().setFromPoints(points);
  if (Array.isArray(color)) {
    geometry.setAttribute('color', new Float32BufferAttribute(color.flat(), 3));
    return new LineSegments(geometry, new LineBasicMaterial({ vertexColors: true }));
  }
  return new LineSegments(geometry, new LineBasicMaterial({ color }));
}

function dashed(points: Vector3[], color: number, dash: number): LineSegments<BufferGeometry, LineDashedMaterial> {
  const line = new LineSegments(
    new BufferGeometry().setFromPoints(points),
    new LineDashedMaterial({ color, dashSize: dash, gapSize: dash }),
  );
  line.computeLineDistances();
  return line;
}

/** Axis colour (x red, y green, z blue) for candidate k, darker for later candidates so triads can be told apart. */
function axisRgb(axis: 0 | 1 | 2, k: number): number[] {
  const bright = Math.max(0.4, 1 - 0.25 * k);
  return [0, 1, 2].map((c) => (c === axis ? bright : 0.15));
}

export class MotionOverlay {
  readonly object = new Group();
  /** Ray lines as drawn: [start, end] per ray, OpenCV world coordinates (for tests and picking). */
  readonly drawnRays: { start: number[]; end: number[] }[] = [];

  constructor(data: MotionOverlayData) {
    this.object.name = 'motion-overlay';
    const centre = data.centre;
    const reach =
      2 *
      Math.max(
        1e-6,
        ...data.rays.map((r) => Math.hypot(centre[0] - r.origin[0], centre[1] - r.origin[1], centre[2] - r.origin[2])),
      );
    for (const r of data.rays) {
      const end = r.origin.map((x, k) => x + reach * r.direction[k]);
      this.drawnRays.push({ start: [...r.origin], end });
      const line = r.outlier
        ? dashed([v3(r.origin), v3(end)], r.color, reach / 40)
        : segments([v3(r.origin), v3(end)], r.color);
      line.name = r.outlier ? 'outlier-ray' : 'ray';
      this.object.add(line);
      // Perpendicular from the centre to the ray's closest point.
      const w = centre.map((x, k) => x - r.origin[k]);
      const along = w.reduce((s, x, k) => s + x * r.direction[k], 0);
      const foot = r.origin.map((x, k) => x + along * r.direction[k]);
      const perp = segments([v3(centre), v3(foot)], MOTION_OVERLAY_COLORS.perpendicular);
      perp.name = 'perpendicular';
      this.object.add(perp);
    }
    const marker = new Mesh(
      new SphereGeometry(data.axesLength * 0.12, 12, 8),
      new MeshBasicMaterial({ color: MOTION_OVERLAY_COLORS.centre }),
    );
    marker.name = 'centre';
    marker.position.copy(v3(centre));
    this.object.add(marker);
    data.rotationCandidates.forEach(({ rotation }, k) => {
      const points: Vector3[] = [];
      const colors: number[][] = [];
      for (const axis of [0, 1, 2] as const) {
        const tip = centre.map((x, row) => x + data.axesLength * rotation[row][axis]);
        points.push(v3(centre), v3(tip));
        colors.push(axisRgb(axis, k), axisRgb(axis, k));
      }
      const triad = segments(points, colors);
      triad.name = 'rotation-candidate';
      this.object.add(triad);
    });
  }

  dispose(): void {
    this.object.removeFromParent();
    this.object.traverse((o) => {
      if (o instanceof LineSegments || o instanceof Mesh) {
        o.geometry.dispose();
        (o.material as LineBasicMaterial | LineDashedMaterial | MeshBasicMaterial).dispose();
      }
    });
  }
}

/** The one overlay a scene shows at a time, inside `parent` (a scene's content group). */
export class MotionOverlaySlot {
  current: MotionOverlay | null = null;

  constructor(private readonly parent: Group) {}

  /** Replaces what is drawn (null: nothing). */
  set(data: MotionOverlayData | null): void {
    this.current?.dispose();
    this.current = data ? new MotionOverlay(data) : null;
    if (this.current) this.parent.add(this.current.object);
  }
}
